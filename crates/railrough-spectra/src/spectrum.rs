//! A one-third-octave band spectrum: bands with levels in dB re 1 um.

use serde::Serialize;

use crate::band::{band_range, Band};
use crate::error::SpectraError;
use crate::levels::{band_levels, db_to_mean_square, mean_square_to_db};

/// Band levels in dB re 1 um on a list of bands ordered from long to short wavelength.
///
/// The fields are public so that a spectrum can be written as a literal; [`BandSpectrum::new`]
/// checks the invariants the methods rely on (equal lengths, bands strictly increasing in
/// index, levels not NaN or `+inf`). A level of `f64::NEG_INFINITY` means no energy.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BandSpectrum {
    /// The bands, long to short wavelength (strictly increasing index, gaps allowed).
    pub bands: Vec<Band>,
    /// The level of each band, dB re 1 um.
    pub levels_db: Vec<f64>,
}

impl BandSpectrum {
    /// A checked band spectrum.
    ///
    /// # Errors
    /// [`SpectraError::LengthMismatch`], [`SpectraError::BandsNotOrdered`] (bands must run
    /// strictly from long to short wavelength), [`SpectraError::InvalidValue`] (a level NaN or
    /// `+inf`).
    pub fn new(bands: Vec<Band>, levels_db: Vec<f64>) -> Result<BandSpectrum, SpectraError> {
        let s = BandSpectrum { bands, levels_db };
        s.check()?;
        Ok(s)
    }

    /// A spectrum from nominal wavelength labels in m (long to short) and levels, each label
    /// mapped by [`Band::from_nominal_wavelength`] (so 0.0063, 0.0063096 and the CNOSSOS 3.2
    /// mm all work).
    ///
    /// # Errors
    /// [`SpectraError::UnknownBand`] for a label between bands, otherwise as
    /// [`BandSpectrum::new`].
    pub fn from_nominal(
        wavelengths_m: &[f64],
        levels_db: &[f64],
    ) -> Result<BandSpectrum, SpectraError> {
        if wavelengths_m.len() != levels_db.len() {
            return Err(SpectraError::LengthMismatch {
                what: "wavelengths_m and levels_db",
                left: wavelengths_m.len(),
                right: levels_db.len(),
            });
        }
        let bands = wavelengths_m
            .iter()
            .map(|&w| {
                Band::from_nominal_wavelength(w)
                    .ok_or(SpectraError::UnknownBand { wavelength_m: w })
            })
            .collect::<Result<Vec<_>, _>>()?;
        BandSpectrum::new(bands, levels_db.to_vec())
    }

    /// Band levels of a one-sided PSD (m^2/(cycle/m)) on a uniform grid, bins as in
    /// [`crate::band_mean_square`].
    ///
    /// # Errors
    /// As [`crate::band_levels`].
    pub fn from_psd(psd: &[f64], dk: f64, bands: &[Band]) -> Result<BandSpectrum, SpectraError> {
        let levels_db = band_levels(psd, dk, bands)?;
        BandSpectrum::new(bands.to_vec(), levels_db)
    }

    pub(crate) fn check(&self) -> Result<(), SpectraError> {
        if self.bands.len() != self.levels_db.len() {
            return Err(SpectraError::LengthMismatch {
                what: "bands and levels_db",
                left: self.bands.len(),
                right: self.levels_db.len(),
            });
        }
        if let Some(i) = self.bands.windows(2).position(|w| w[1].index <= w[0].index) {
            return Err(SpectraError::BandsNotOrdered {
                index: i + 1,
                band_index: self.bands[i + 1].index,
            });
        }
        if let Some((index, &value)) = self
            .levels_db
            .iter()
            .enumerate()
            .find(|(_, l)| l.is_nan() || **l == f64::INFINITY)
        {
            return Err(SpectraError::InvalidValue {
                what: "levels_db",
                index,
                value,
                allowed: "finite dB re 1 um, or -inf for no energy",
            });
        }
        Ok(())
    }

    /// Number of bands.
    pub fn len(&self) -> usize {
        self.bands.len()
    }

    /// True if the spectrum has no bands.
    pub fn is_empty(&self) -> bool {
        self.bands.is_empty()
    }

    /// `(band, level in dB re 1 um)` pairs, long to short wavelength.
    pub fn iter(&self) -> impl Iterator<Item = (Band, f64)> + '_ {
        self.bands
            .iter()
            .copied()
            .zip(self.levels_db.iter().copied())
    }

    /// The level of a band in dB re 1 um, or `None` if the spectrum does not hold that band.
    pub fn level_at(&self, band: Band) -> Option<f64> {
        self.bands
            .iter()
            .position(|&b| b == band)
            .map(|i| self.levels_db[i])
    }

    /// The band with the longest wavelength, if any.
    pub fn longest_band(&self) -> Option<Band> {
        self.bands.first().copied()
    }

    /// The band with the shortest wavelength, if any.
    pub fn shortest_band(&self) -> Option<Band> {
        self.bands.last().copied()
    }

    /// The same spectrum with every level raised by `offset_db` dB.
    pub fn offset(&self, offset_db: f64) -> BandSpectrum {
        BandSpectrum {
            bands: self.bands.clone(),
            levels_db: self.levels_db.iter().map(|l| l + offset_db).collect(),
        }
    }

    /// Band mean squares in m^2 (`r0^2 10^(L/10)`).
    pub fn mean_squares(&self) -> Vec<f64> {
        self.levels_db
            .iter()
            .map(|&l| db_to_mean_square(l))
            .collect()
    }

    /// The overall level, dB re 1 um, of the energy sum over all bands.
    pub fn total_level_db(&self) -> f64 {
        mean_square_to_db(self.mean_squares().iter().sum())
    }

    /// The levels on other bands, linear in dB against log wavelength (equivalently against
    /// band index) between the spectrum's bands, and flat beyond its ends: a band longer than
    /// the longest takes the longest band's level, one shorter than the shortest the shortest
    /// band's level. Bands the spectrum holds keep their levels exactly. An interpolation
    /// towards a `-inf` level gives `-inf`.
    ///
    /// # Errors
    /// [`SpectraError::Empty`] if this spectrum has no bands; otherwise as
    /// [`BandSpectrum::new`] (the requested bands must run from long to short wavelength).
    pub fn interpolated_to(&self, bands: &[Band]) -> Result<BandSpectrum, SpectraError> {
        self.check()?;
        if self.is_empty() {
            return Err(SpectraError::Empty {
                what: "spectrum to interpolate",
            });
        }
        let levels = bands.iter().map(|&b| self.interpolate_one(b)).collect();
        BandSpectrum::new(bands.to_vec(), levels)
    }

    fn interpolate_one(&self, band: Band) -> f64 {
        let k = band.index;
        let i = self.bands.partition_point(|b| b.index < k);
        if i < self.bands.len() && self.bands[i].index == k {
            return self.levels_db[i];
        }
        if i == 0 {
            return self.levels_db[0];
        }
        if i == self.bands.len() {
            return self.levels_db[i - 1];
        }
        let (k0, k1) = (self.bands[i - 1].index, self.bands[i].index);
        let (l0, l1) = (self.levels_db[i - 1], self.levels_db[i]);
        if l0.is_infinite() || l1.is_infinite() {
            return f64::NEG_INFINITY;
        }
        let t = f64::from(k - k0) / f64::from(k1 - k0);
        l0 + t * (l1 - l0)
    }

    /// The bands from `longest` to `shortest` (inclusive) filled by
    /// [`BandSpectrum::interpolated_to`].
    ///
    /// # Errors
    /// As [`BandSpectrum::interpolated_to`].
    pub fn over_range(&self, longest: Band, shortest: Band) -> Result<BandSpectrum, SpectraError> {
        self.interpolated_to(&band_range(longest, shortest))
    }

    /// Energy average of like spectra (same bands): `10 lg((1/N) Σ 10^(L_n/10))` per band.
    ///
    /// # Errors
    /// [`SpectraError::Empty`] for no spectra, [`SpectraError::BandsDiffer`] when the bands
    /// differ.
    pub fn energy_average(spectra: &[BandSpectrum]) -> Result<BandSpectrum, SpectraError> {
        let first = spectra
            .first()
            .ok_or(SpectraError::Empty { what: "spectra" })?;
        if let Some(index) = spectra.iter().position(|s| s.bands != first.bands) {
            return Err(SpectraError::BandsDiffer { index });
        }
        let levels: Vec<&[f64]> = spectra.iter().map(|s| s.levels_db.as_slice()).collect();
        let levels_db = crate::levels::energy_average_db(&levels)?;
        BandSpectrum::new(first.bands.clone(), levels_db)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample() -> BandSpectrum {
        BandSpectrum::new(
            vec![Band::new(4), Band::new(6), Band::new(7)],
            vec![10.0, 4.0, -2.0],
        )
        .unwrap()
    }

    #[test]
    fn interpolation_is_linear_in_db_and_flat_outside() {
        let s = sample();
        let out = s.over_range(Band::new(0), Band::new(10)).unwrap();
        let expect = [
            10.0, 10.0, 10.0, 10.0, 10.0, 7.0, 4.0, -2.0, -2.0, -2.0, -2.0,
        ];
        for (l, e) in out.levels_db.iter().zip(expect) {
            // Linear interpolation of round numbers: rounding only.
            assert_relative_eq!(*l, e, epsilon = 1e-12);
        }
        assert_eq!(
            out.level_at(Band::new(4)).map(f64::to_bits),
            Some(10f64.to_bits())
        );
        assert_eq!(out.level_at(Band::new(20)), None);
        let silent = BandSpectrum::new(
            vec![Band::new(1), Band::new(3)],
            vec![f64::NEG_INFINITY, 0.0],
        )
        .unwrap();
        let l = silent.interpolated_to(&[Band::new(2)]).unwrap().levels_db[0];
        assert!(l.is_infinite() && l.is_sign_negative());
        let empty = BandSpectrum {
            bands: vec![],
            levels_db: vec![],
        };
        assert!(empty.interpolated_to(&[Band::new(2)]).is_err());
    }

    #[test]
    fn invariants_are_checked() {
        assert!(matches!(
            BandSpectrum::new(vec![Band::new(4), Band::new(4)], vec![0.0, 0.0]),
            Err(SpectraError::BandsNotOrdered { index: 1, .. })
        ));
        assert!(BandSpectrum::new(vec![Band::new(4)], vec![]).is_err());
        assert!(BandSpectrum::new(vec![Band::new(4)], vec![f64::NAN]).is_err());
        assert!(BandSpectrum::new(vec![Band::new(4)], vec![f64::INFINITY]).is_err());
        assert!(matches!(
            BandSpectrum::from_nominal(&[0.0056], &[1.0]),
            Err(SpectraError::UnknownBand { .. })
        ));
    }

    #[test]
    fn offset_total_and_average() {
        let s = sample();
        let up = s.offset(3.0);
        assert_relative_eq!(up.levels_db[2], 1.0, epsilon = 1e-12);
        // Raising every band by 3 dB raises the total by 3 dB: rounding only.
        assert_relative_eq!(
            up.total_level_db() - s.total_level_db(),
            3.0,
            epsilon = 1e-12
        );
        let avg = BandSpectrum::energy_average(&[s.clone(), up]).unwrap();
        // 10 lg((1 + 10^0.3)/2) = 1.7643 dB above s.
        let expect = 10.0 * ((1.0 + 10f64.powf(0.3)) / 2.0).log10();
        assert_relative_eq!(avg.levels_db[0] - s.levels_db[0], expect, epsilon = 1e-12);
        let other = BandSpectrum::new(vec![Band::new(5)], vec![0.0]).unwrap();
        assert!(matches!(
            BandSpectrum::energy_average(&[s, other]),
            Err(SpectraError::BandsDiffer { index: 1 })
        ));
    }
}
