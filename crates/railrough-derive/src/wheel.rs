//! A stored wheel roughness spectrum (written by `railrough separate`), and its energy
//! subtraction from later sections' derived spectra (the paper's practical scheme, end of
//! Section 5.1).

use crate::section::BandLevel;
use serde::{Deserialize, Serialize};

/// File-format tag of a stored wheel spectrum.
pub const WHEEL_SPECTRUM_KIND: &str = "railrough-wheel-spectrum";

/// One band of a stored wheel spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WheelBand {
    /// Nominal centre wavelength, m.
    pub wavelength_m: f64,
    /// Wheel roughness level, dB re 1 um.
    pub level_db: f64,
}

/// A wheel roughness spectrum as stored on disk (JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelSpectrum {
    /// Always [`WHEEL_SPECTRUM_KIND`].
    pub kind: String,
    /// Format version (1).
    pub version: u32,
    /// Wheel circumference used for the synchronous average, m.
    pub circumference_m: f64,
    /// Where it was measured: start and end of the averaged track, m.
    pub start_m: f64,
    pub end_m: f64,
    /// Mean speed, m/s.
    pub speed_mps: f64,
    /// One-third-octave band levels, long to short wavelength.
    pub bands: Vec<WheelBand>,
}

/// A band whose wheel energy is at least the combined energy gets this many dB below the
/// combined level instead of minus infinity, and is flagged.
pub const SUBTRACTION_FLOOR_DB: f64 = 40.0;

/// Result of subtracting a wheel spectrum from one band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Subtracted {
    pub wavelength_m: f64,
    /// The wheel level that was subtracted, dB re 1 um (None: the stored spectrum has no
    /// such band and nothing was subtracted).
    pub wheel_db: Option<f64>,
    /// Whether the wheel dominated (combined - wheel <= floor) and the level is a floor.
    pub floored: bool,
}

/// Energy-subtracts `wheel` from `bands` in place:
/// L_rail = 10 lg(10^(L/10) - 10^(L_wheel/10)), floored at L - [`SUBTRACTION_FLOOR_DB`].
/// Recomputes the ISO exceedance.
pub fn subtract_wheel(bands: &mut [BandLevel], wheel: &WheelSpectrum) -> Vec<Subtracted> {
    bands
        .iter_mut()
        .map(|b| {
            let w = wheel
                .bands
                .iter()
                .find(|w| (w.wavelength_m / b.wavelength_m - 1.0).abs() < 1e-6)
                .map(|w| w.level_db);
            let mut floored = false;
            if let Some(lw) = w {
                let comb = 10f64.powf(b.level_db / 10.0);
                let rail = comb - 10f64.powf(lw / 10.0);
                let floor = comb * 10f64.powf(-SUBTRACTION_FLOOR_DB / 10.0);
                if rail <= floor {
                    floored = true;
                }
                b.level_db = 10.0 * rail.max(floor).log10();
                b.exceedance_db = b.limit_db.map(|l| b.level_db - l);
            }
            Subtracted {
                wavelength_m: b.wavelength_m,
                wheel_db: w,
                floored,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn band(l: f64) -> BandLevel {
        BandLevel {
            wavelength_m: 0.04,
            level_db: l,
            limit_db: Some(-3.2),
            exceedance_db: Some(l + 3.2),
        }
    }

    fn wheel(l: f64) -> WheelSpectrum {
        WheelSpectrum {
            kind: WHEEL_SPECTRUM_KIND.into(),
            version: 1,
            circumference_m: 3.4558,
            start_m: 0.0,
            end_m: 62.2,
            speed_mps: 20.0,
            bands: vec![WheelBand {
                wavelength_m: 0.04,
                level_db: l,
            }],
        }
    }

    #[test]
    fn equal_energies_halve() {
        // 10 lg(2 x - x) with x = 10^(0.3): a rail as rough as the wheel comes out 3.01 dB
        // below the combined level; 1e-9 dB is rounding.
        let comb = 10.0 * (2.0f64).log10();
        let mut b = [band(comb)];
        let r = subtract_wheel(&mut b, &wheel(0.0));
        assert!((b[0].level_db - 0.0).abs() < 1e-9, "{}", b[0].level_db);
        assert!(!r[0].floored);
        assert!((b[0].exceedance_db.unwrap() - 3.2).abs() < 1e-9);
    }

    #[test]
    fn a_dominant_wheel_is_floored_and_flagged() {
        let mut b = [band(0.0)];
        let r = subtract_wheel(&mut b, &wheel(1.0));
        assert!(r[0].floored);
        assert!((b[0].level_db + SUBTRACTION_FLOOR_DB).abs() < 1e-9);
    }

    #[test]
    fn a_missing_band_is_left_alone() {
        let mut b = [BandLevel {
            wavelength_m: 0.5,
            ..band(3.0)
        }];
        let r = subtract_wheel(&mut b, &wheel(1.0));
        assert_eq!(r[0].wheel_db, None);
        assert!((b[0].level_db - 3.0).abs() < 1e-12);
    }
}
