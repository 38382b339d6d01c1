//! The words and files a simulation's profiles are shown as: a one-line description of
//! each profile and the profile CSVs beside the recording.

use super::roughness::{Built, ProfileReport};
use crate::error::Error;
use std::path::{Path, PathBuf};

impl ProfileReport {
    /// One line on the profile: its source and band range or file, corrugation and RMS
    /// (`iso3095-2013 +0 dB, 2 m to 0.002 m bands at 0.2500 mm, rms 1.234 um`).
    pub fn describe(&self) -> String {
        let mut s = match (self.source, self.shortest_band_m) {
            ("none", _) => "none".to_string(),
            ("file", _) => format!(
                "{} ({} samples at {:.4} mm)",
                self.file.as_deref().unwrap_or("file"),
                self.samples,
                self.dx_m * 1e3
            ),
            (name, Some(short)) => format!(
                "{name} {:+} dB, {} m to {} m bands at {:.4} mm",
                self.offset_db.unwrap_or(0.0),
                self.longest_band_m.unwrap_or(f64::NAN),
                short,
                self.dx_m * 1e3
            ),
            (name, None) => name.to_string(),
        };
        if !self.corrugation.is_empty() {
            s.push_str(&format!(
                " + {} corrugation component(s)",
                self.corrugation.len()
            ));
        }
        if self.rms_m > 0.0 {
            s.push_str(&format!(", rms {:.3} um", self.rms_m * 1e6));
        }
        s
    }
}

/// The rail and wheel profile files of `PREFIX`: `PREFIX-rail.csv` and `PREFIX-wheel.csv`,
/// in the prefix's folder.
pub fn profile_paths(prefix: &Path) -> (PathBuf, PathBuf) {
    let with_suffix = |suffix: &str| {
        let mut s = prefix.as_os_str().to_os_string();
        s.push(suffix);
        PathBuf::from(s)
    };
    (with_suffix("-rail.csv"), with_suffix("-wheel.csv"))
}

impl Built {
    /// Writes the profile as CSV (`position_m`, `roughness_m`, both in m; a wheel over one
    /// circumference) to `w`.
    ///
    /// # Errors
    /// A write that fails.
    pub fn write_csv<W: std::io::Write>(&self, w: &mut W) -> Result<(), Error> {
        let p = &self.profile;
        let positions: Vec<f64> = (0..p.len())
            .map(|i| self.start_m + p.position_m(i))
            .collect();
        railrough_io::write_profile_to(w, &positions, &p.values_m)?;
        Ok(())
    }
}
