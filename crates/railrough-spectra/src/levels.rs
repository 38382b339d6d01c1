//! Band levels from narrowband PSDs, dB conversions, energy averaging, and band levels back
//! to an equivalent PSD.

use crate::band::{Band, R0_M};
use crate::error::SpectraError;
use crate::spectrum::BandSpectrum;

/// Band level in dB re 1 um to mean square in m^2: `r0^2 10^(L/10)`.
/// `-inf` dB gives 0.
pub fn db_to_mean_square(level_db: f64) -> f64 {
    R0_M * R0_M * 10f64.powf(level_db / 10.0)
}

/// Mean square in m^2 to band level in dB re 1 um: `10 lg(ms / r0^2)`.
/// A mean square of 0 gives `f64::NEG_INFINITY`; a negative one gives NaN.
pub fn mean_square_to_db(mean_square_m2: f64) -> f64 {
    10.0 * (mean_square_m2 / (R0_M * R0_M)).log10()
}

/// The constant one-sided PSD, m^2/(cycle/m), that carries a band level over the band:
/// `S = r0^2 10^(L/10) / Δκ` with Δκ the bandwidth in cycles/m (domain.md 7).
pub fn band_psd_from_level(band: Band, level_db: f64) -> f64 {
    db_to_mean_square(level_db) / band.bandwidth()
}

/// Energy average of several band spectra of equal length: `10 lg((1/N) Σ 10^(L_n/10))` per
/// band (EN 15610:2009 7.6; ISO 3095:2013 C.2.1 "quadratically averaged").
///
/// `-inf` entries contribute zero energy; NaN propagates.
///
/// # Errors
/// [`SpectraError::Empty`] for no spectra, [`SpectraError::LengthMismatch`] when the spectra
/// differ in length.
pub fn energy_average_db(levels: &[&[f64]]) -> Result<Vec<f64>, SpectraError> {
    let first = levels
        .first()
        .ok_or(SpectraError::Empty { what: "levels" })?;
    if let Some(other) = levels.iter().find(|l| l.len() != first.len()) {
        return Err(SpectraError::LengthMismatch {
            what: "levels[0] and a later spectrum",
            left: first.len(),
            right: other.len(),
        });
    }
    let n = levels.len() as f64;
    Ok((0..first.len())
        .map(|i| {
            let energy: f64 = levels.iter().map(|l| 10f64.powf(l[i] / 10.0)).sum();
            10.0 * (energy / n).log10()
        })
        .collect())
}

/// A narrowband grid: the wavenumber interval each bin covers.
trait BinGrid {
    fn len(&self) -> usize;
    /// Lower and upper edge of bin j, cycles/m.
    fn edges(&self, j: usize) -> (f64, f64);
    /// Index range of the bins that may overlap `[lo, hi]`.
    fn candidates(&self, lo: f64, hi: f64) -> std::ops::RangeInclusive<usize>;
    fn lower(&self) -> f64 {
        self.edges(0).0
    }
    fn upper(&self) -> f64 {
        self.edges(self.len() - 1).1
    }
}

/// Bin j centred at `j dk`, covering `[j dk - dk/2, j dk + dk/2]`; bin 0 covers `[0, dk/2]`.
struct Uniform {
    n: usize,
    dk: f64,
}

impl BinGrid for Uniform {
    fn len(&self) -> usize {
        self.n
    }
    fn edges(&self, j: usize) -> (f64, f64) {
        let c = j as f64 * self.dk;
        ((c - 0.5 * self.dk).max(0.0), c + 0.5 * self.dk)
    }
    fn candidates(&self, lo: f64, hi: f64) -> std::ops::RangeInclusive<usize> {
        let first = (lo / self.dk + 0.5).floor().max(0.0) as usize;
        let last = ((hi / self.dk + 0.5).floor() as usize).min(self.n - 1);
        // One bin of slack each side guards against rounding in the divisions; the overlap
        // of a bin that does not touch the band is zero anyway.
        first.saturating_sub(1)..=(last + 1).min(self.n - 1)
    }
}

/// Bins with explicit centres: edges half-way between neighbouring centres; the outer edges
/// mirror the neighbouring half-widths (the first clamped at 0).
struct Explicit<'a> {
    centres: &'a [f64],
}

impl BinGrid for Explicit<'_> {
    fn len(&self) -> usize {
        self.centres.len()
    }
    fn edges(&self, j: usize) -> (f64, f64) {
        let c = self.centres;
        let n = c.len();
        if n == 1 {
            // A lone bin has no width information; it covers only its own centre.
            return (c[0], c[0]);
        }
        let lo = if j == 0 {
            (c[0] - 0.5 * (c[1] - c[0])).max(0.0)
        } else {
            0.5 * (c[j - 1] + c[j])
        };
        let hi = if j == n - 1 {
            c[n - 1] + 0.5 * (c[n - 1] - c[n - 2])
        } else {
            0.5 * (c[j] + c[j + 1])
        };
        (lo, hi)
    }
    fn candidates(&self, lo: f64, hi: f64) -> std::ops::RangeInclusive<usize> {
        let c = self.centres;
        let first = c.partition_point(|&x| x < lo).saturating_sub(1);
        let last = c.partition_point(|&x| x <= hi).min(c.len() - 1);
        first..=last
    }
}

fn overlap((a, b): (f64, f64), lo: f64, hi: f64) -> f64 {
    (b.min(hi) - a.max(lo)).max(0.0)
}

fn check_psd(psd: &[f64]) -> Result<(), SpectraError> {
    if psd.is_empty() {
        return Err(SpectraError::Empty { what: "psd" });
    }
    if let Some((index, &value)) = psd
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
    {
        return Err(SpectraError::InvalidValue {
            what: "psd",
            index,
            value,
            allowed: "finite and >= 0",
        });
    }
    Ok(())
}

fn check_dk(dk: f64) -> Result<(), SpectraError> {
    if dk.is_finite() && dk > 0.0 {
        Ok(())
    } else {
        Err(SpectraError::InvalidParameter {
            what: "dk",
            value: dk,
            allowed: "finite and > 0 cycles/m",
        })
    }
}

/// Slack on the grid ends when deciding whether a band lies inside: rounding in `n dk`.
const GRID_END_SLACK: f64 = 1e-12;

fn check_inside(grid: &impl BinGrid, band: Band) -> Result<(), SpectraError> {
    let (lo, hi) = (band.lower_wavenumber(), band.upper_wavenumber());
    let (g_lo, g_hi) = (grid.lower(), grid.upper());
    if lo < g_lo * (1.0 - GRID_END_SLACK) || hi > g_hi * (1.0 + GRID_END_SLACK) {
        return Err(SpectraError::BandOutsideGrid {
            nominal_wavelength_m: band.nominal_wavelength_m(),
            lower_cpm: lo,
            upper_cpm: hi,
            grid_lower_cpm: g_lo,
            grid_upper_cpm: g_hi,
        });
    }
    Ok(())
}

fn mean_squares_on(
    grid: &impl BinGrid,
    psd: &[f64],
    bands: &[Band],
) -> Result<Vec<f64>, SpectraError> {
    bands
        .iter()
        .map(|&band| {
            check_inside(grid, band)?;
            let (lo, hi) = (band.lower_wavenumber(), band.upper_wavenumber());
            Ok(grid
                .candidates(lo, hi)
                .map(|j| psd[j] * overlap(grid.edges(j), lo, hi))
                .sum())
        })
        .collect()
}

/// Band mean squares, m^2, from a one-sided PSD in m^2/(cycle/m) on a uniform wavenumber grid.
///
/// Bin j is centred at `j dk` cycles/m and covers `[j dk - dk/2, j dk + dk/2]` (bin 0 covers
/// `[0, dk/2]`). Each band sums `S_j` times the width of bin j that lies inside the band, so
/// the bins straddling an edge count with the fraction inside (EN 15610:2009 Annex C, Formula
/// C.1). A PSD that is constant over a band therefore returns exactly `S Δκ` wherever the bins
/// fall. The result for contiguous bands is the integral of the piecewise-constant PSD over
/// their union.
///
/// A band with no energy returns 0.
///
/// # Errors
/// - [`SpectraError::BandOutsideGrid`] if a band is not entirely inside `[0, (n - 1/2) dk]`:
///   a partly covered band would read low without warning.
/// - [`SpectraError::Empty`], [`SpectraError::InvalidParameter`] (dk not finite and > 0),
///   [`SpectraError::InvalidValue`] (a PSD value negative or not finite).
pub fn band_mean_square(psd: &[f64], dk: f64, bands: &[Band]) -> Result<Vec<f64>, SpectraError> {
    check_psd(psd)?;
    check_dk(dk)?;
    mean_squares_on(&Uniform { n: psd.len(), dk }, psd, bands)
}

/// Band levels in dB re 1 um from a one-sided PSD on a uniform grid: [`band_mean_square`]
/// through [`mean_square_to_db`]. A band with zero energy returns `f64::NEG_INFINITY`.
///
/// # Errors
/// As [`band_mean_square`].
pub fn band_levels(psd: &[f64], dk: f64, bands: &[Band]) -> Result<Vec<f64>, SpectraError> {
    Ok(band_mean_square(psd, dk, bands)?
        .into_iter()
        .map(mean_square_to_db)
        .collect())
}

/// Band mean squares, m^2, from a one-sided PSD on bins with explicit, strictly increasing
/// centre wavenumbers in cycles/m (a non-uniform grid).
///
/// Bin edges lie half-way between neighbouring centres; the first bin extends below its
/// centre by half the first spacing (clamped at 0) and the last above its centre by half the
/// last spacing. On a uniform grid starting at 0 this equals [`band_mean_square`].
///
/// # Errors
/// As [`band_mean_square`], plus [`SpectraError::LengthMismatch`] and
/// [`SpectraError::NotIncreasing`] for the centres; a single bin is rejected because it has no
/// width ([`SpectraError::Empty`] needs two).
pub fn band_mean_square_at(
    centres_cpm: &[f64],
    psd: &[f64],
    bands: &[Band],
) -> Result<Vec<f64>, SpectraError> {
    check_psd(psd)?;
    if centres_cpm.len() != psd.len() {
        return Err(SpectraError::LengthMismatch {
            what: "centres_cpm and psd",
            left: centres_cpm.len(),
            right: psd.len(),
        });
    }
    if psd.len() < 2 {
        return Err(SpectraError::Empty {
            what: "psd beyond its first bin (two bins are needed)",
        });
    }
    if let Some((index, &value)) = centres_cpm
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
    {
        return Err(SpectraError::InvalidValue {
            what: "centres_cpm",
            index,
            value,
            allowed: "finite and >= 0",
        });
    }
    if let Some(i) = centres_cpm.windows(2).position(|w| w[1] <= w[0]) {
        return Err(SpectraError::NotIncreasing {
            what: "centres_cpm",
            index: i + 1,
        });
    }
    mean_squares_on(
        &Explicit {
            centres: centres_cpm,
        },
        psd,
        bands,
    )
}

/// Band levels in dB re 1 um from a one-sided PSD on explicit bin centres
/// ([`band_mean_square_at`]). Zero energy gives `f64::NEG_INFINITY`.
///
/// # Errors
/// As [`band_mean_square_at`].
pub fn band_levels_at(
    centres_cpm: &[f64],
    psd: &[f64],
    bands: &[Band],
) -> Result<Vec<f64>, SpectraError> {
    Ok(band_mean_square_at(centres_cpm, psd, bands)?
        .into_iter()
        .map(mean_square_to_db)
        .collect())
}

/// A one-sided PSD, m^2/(cycle/m), on the uniform grid `κ_j = j dk` (j = 0..n, bins as in
/// [`band_mean_square`]) that reproduces a band spectrum.
///
/// The PSD is piecewise constant per band, `S_b = r0^2 10^(L_b/10) / Δκ_b`, zero outside the
/// spectrum's bands; a bin straddling a band edge gets the width-weighted mean of the bands
/// it overlaps, so the integral of the PSD over every bin is the integral of the
/// piecewise-constant band PSD. Then, in each band that contains at least one bin entirely
/// inside it, the interior bins are rescaled (by a factor near 1, `O(dk/Δκ)` away from it) so
/// that [`band_mean_square`] of the result returns the band's mean square exactly: the round
/// trip table -> PSD -> band levels is exact to rounding.
///
/// A band with no bin entirely inside (bands narrower than about two bins) keeps the
/// width-weighted values and its round-trip level is off by up to about `dk / (4 Δκ)` times
/// the relative step to its neighbours; the same happens if the rescaling would need a
/// negative PSD (a neighbour tens of dB higher).
///
/// # Errors
/// [`SpectraError::InvalidParameter`] for dk not finite and > 0 or n = 0,
/// [`SpectraError::InvalidValue`] for a level that is NaN or `+inf`,
/// [`SpectraError::BandOutsideGrid`] if a band does not fit inside `[0, (n - 1/2) dk]`.
pub fn psd_on_grid_from_band_levels(
    spectrum: &BandSpectrum,
    dk: f64,
    n: usize,
) -> Result<Vec<f64>, SpectraError> {
    check_dk(dk)?;
    if n == 0 {
        return Err(SpectraError::InvalidParameter {
            what: "n",
            value: 0.0,
            allowed: ">= 1 bins",
        });
    }
    spectrum.check()?;
    let grid = Uniform { n, dk };
    let mut psd = vec![0.0; n];
    let mut band_psd = Vec::with_capacity(spectrum.bands.len());
    for (&band, &level) in spectrum.bands.iter().zip(&spectrum.levels_db) {
        check_inside(&grid, band)?;
        band_psd.push(band_psd_from_level(band, level));
    }
    // Width-weighted mean of the piecewise-constant band PSD over each bin.
    for (&band, &s) in spectrum.bands.iter().zip(&band_psd) {
        let (lo, hi) = (band.lower_wavenumber(), band.upper_wavenumber());
        for j in grid.candidates(lo, hi) {
            let e = grid.edges(j);
            let width = e.1 - e.0;
            if width > 0.0 {
                psd[j] += s * overlap(e, lo, hi) / width;
            }
        }
    }
    // Interior bins belong to one band only, so each band can be corrected on its own.
    for (&band, &s) in spectrum.bands.iter().zip(&band_psd) {
        let (lo, hi) = (band.lower_wavenumber(), band.upper_wavenumber());
        let target = s * (hi - lo);
        let mut edge_energy = 0.0;
        let mut interior_width = 0.0;
        let mut interior = Vec::new();
        for j in grid.candidates(lo, hi) {
            let e = grid.edges(j);
            let o = overlap(e, lo, hi);
            if o <= 0.0 {
                continue;
            }
            if e.0 >= lo && e.1 <= hi {
                interior.push(j);
                interior_width += o;
            } else {
                edge_energy += psd[j] * o;
            }
        }
        let remaining = target - edge_energy;
        if interior_width > 0.0 && remaining >= 0.0 {
            let value = remaining / interior_width;
            for j in interior {
                psd[j] = value;
            }
        }
    }
    Ok(psd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::band::bands_from_to;
    use approx::assert_relative_eq;

    fn is_minus_inf(x: f64) -> bool {
        x.is_infinite() && x.is_sign_negative()
    }

    #[test]
    fn db_conversions_round_trip_and_anchor() {
        // 0 dB re 1 um is a mean square of 1e-12 m^2; rounding only.
        assert_relative_eq!(db_to_mean_square(0.0), 1e-12, max_relative = 1e-15);
        assert_relative_eq!(db_to_mean_square(20.0), 1e-10, max_relative = 1e-14);
        for l in [-30.0, -11.0, 0.9, 17.1, 35.0] {
            assert_relative_eq!(mean_square_to_db(db_to_mean_square(l)), l, epsilon = 1e-12);
        }
        assert!(is_minus_inf(mean_square_to_db(0.0)));
        assert_eq!(
            db_to_mean_square(f64::NEG_INFINITY).to_bits(),
            0f64.to_bits()
        );
        assert!(mean_square_to_db(-1.0).is_nan());
    }

    #[test]
    fn energy_average_closed_forms() {
        let a = [0.0, 10.0, f64::NEG_INFINITY];
        let b = [10.0, 10.0, f64::NEG_INFINITY];
        let avg = energy_average_db(&[&a, &b]).unwrap();
        // 10 lg((1 + 10) / 2) = 7.4036 dB; rounding only.
        assert_relative_eq!(avg[0], 10.0 * (5.5f64).log10(), epsilon = 1e-12);
        assert_relative_eq!(avg[1], 10.0, epsilon = 1e-12);
        assert!(is_minus_inf(avg[2]));
        // A silent spectrum halves the energy: -3.0103 dB.
        let c = [f64::NEG_INFINITY];
        let avg = energy_average_db(&[&[5.0][..], &c]).unwrap();
        assert_relative_eq!(avg[0], 5.0 - 10.0 * 2f64.log10(), epsilon = 1e-12);
        assert!(matches!(
            energy_average_db(&[]),
            Err(SpectraError::Empty { .. })
        ));
        assert!(matches!(
            energy_average_db(&[&a, &c]),
            Err(SpectraError::LengthMismatch { .. })
        ));
    }

    #[test]
    fn constant_psd_gives_exact_band_energy_for_any_grid_offset() {
        // A white PSD: without fractional weighting at the edges the band sum would be
        // quantised to whole bins (errors up to dk/Δκ); with it the result is S Δκ exactly.
        let s = 3.0e-13;
        for dk in [0.25, 0.1, 0.0371, 0.0149253731, 1.3] {
            let n = (2000.0 / dk) as usize;
            let psd = vec![s; n];
            let bands = bands_from_to(0.4, 0.00315);
            let ms = band_mean_square(&psd, dk, &bands).unwrap();
            for (b, m) in bands.iter().zip(ms) {
                // Sum of ~Δκ/dk terms: rounding error below 1e-12 relative.
                assert_relative_eq!(m, s * b.bandwidth(), max_relative = 1e-12);
            }
        }
    }

    #[test]
    fn band_outside_grid_is_an_error_and_silence_is_minus_infinity() {
        let psd = vec![0.0; 100];
        // Grid covers [0, 99.5 * 0.25 = 24.875] cycles/m: the 0.04 m band (22.4..28.2) is not
        // inside, the 0.05 m band (17.8..22.4) is.
        let err = band_levels(&psd, 0.25, &[Band::new(14)]).unwrap_err();
        assert!(matches!(err, SpectraError::BandOutsideGrid { .. }), "{err}");
        let l = band_levels(&psd, 0.25, &[Band::new(13)]).unwrap();
        assert!(is_minus_inf(l[0]));
        let mut bad = psd.clone();
        bad[3] = -1e-20;
        assert!(matches!(
            band_levels(&bad, 0.25, &[Band::new(4)]),
            Err(SpectraError::InvalidValue { index: 3, .. })
        ));
        bad[3] = f64::NAN;
        assert!(band_levels(&bad, 0.25, &[Band::new(4)]).is_err());
        assert!(band_levels(&psd, 0.0, &[Band::new(4)]).is_err());
        assert!(band_levels(&[], 0.25, &[Band::new(4)]).is_err());
    }

    #[test]
    fn explicit_centres_agree_with_uniform_grid() {
        let dk = 0.0625;
        let n = 6000;
        let psd: Vec<f64> = (0..n)
            .map(|j| 1e-12 / (1.0 + (j as f64 * dk).powi(2)))
            .collect();
        let centres: Vec<f64> = (0..n).map(|j| j as f64 * dk).collect();
        let bands = bands_from_to(2.0, 0.004);
        let a = band_mean_square(&psd, dk, &bands).unwrap();
        let b = band_mean_square_at(&centres, &psd, &bands).unwrap();
        for (x, y) in a.iter().zip(&b) {
            // Same edges computed two ways (j dk ± dk/2 vs midpoints): rounding only.
            assert_relative_eq!(*x, *y, max_relative = 1e-12);
        }
        assert!(matches!(
            band_mean_square_at(&[0.0, 1.0, 1.0], &[1.0, 1.0, 1.0], &bands),
            Err(SpectraError::NotIncreasing { index: 2, .. })
        ));
    }

    #[test]
    fn psd_round_trip_exact_even_on_coarse_grids() {
        let spectrum = crate::tables::iso3095_2013_limit();
        // dk from 67 m records down to 4 m segments (0.25 cycles/m, where the 0.4 m band has a
        // single interior bin).
        for dk in [1.0 / 67.0, 0.05, 0.1, 0.25] {
            let n = (400.0 / dk) as usize;
            let psd = psd_on_grid_from_band_levels(&spectrum, dk, n).unwrap();
            let back = band_levels(&psd, dk, &spectrum.bands).unwrap();
            for (l, t) in back.iter().zip(&spectrum.levels_db) {
                // Exact by construction; 1e-9 dB allows for rounding in the sums.
                assert!((l - t).abs() < 1e-9, "dk {dk}: {l} vs {t}");
            }
        }
    }
}
