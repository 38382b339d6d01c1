//! Faults as the reports list them, and the whole-file loader.
//!
//! The jobs stream their recordings ([`crate::stream`]); the whole-file loader (read
//! everything, turn faults into excluded runs, clamp reversing positions) is kept as the
//! independent reference the streamed path is tested against.

#[cfg(test)]
use crate::error::{Error, Message};
#[cfg(test)]
use railrough_derive::{BadRange, Samples};
#[cfg(test)]
use railrough_io::{read_recording, Fault, FaultKind, ReadOptions, Recording};
use serde::{Deserialize, Serialize};
#[cfg(test)]
use std::path::Path;

/// A recording ready for the pipeline.
#[cfg(test)]
pub struct Loaded {
    pub rec: Recording,
    /// Positions with reversing runs held at the furthest point reached, so they are
    /// non-decreasing (the held samples are also in `bad`).
    pub position_m: Vec<f64>,
    pub bad: Vec<BadRange>,
}

/// One fault of a recording as the reports list it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultReport {
    /// The fault kind (`gap`, `nonfinite`, `clipped`, `stopped`, `reversing`, `jump`), or
    /// `unlisted` for the entry that counts the faults past the listed ones.
    pub kind: String,
    /// First sample of the fault and one past its last (0-based data rows).
    pub start_index: usize,
    pub end_index: usize,
    /// Positions of the first and last sample, m.
    pub start_m: f64,
    pub end_m: f64,
    /// What was found, with the values involved.
    pub detail: String,
}

#[cfg(test)]
impl Loaded {
    pub fn samples(&self) -> Samples<'_> {
        Samples {
            time_s: &self.rec.time_s,
            accel_mps2: &self.rec.accel_mps2,
            position_m: &self.position_m,
            sample_rate_hz: self.rec.sample_rate_hz,
        }
    }

    pub fn fault_reports(&self) -> Vec<FaultReport> {
        self.rec.faults.iter().map(report).collect()
    }
}

#[cfg(test)]
fn report(f: &Fault) -> FaultReport {
    FaultReport {
        kind: f.kind.name().to_string(),
        start_index: f.start_index,
        end_index: f.end_index,
        start_m: f.start_m,
        end_m: f.end_m,
        detail: f.detail.clone(),
    }
}

/// Reads `path` (with `--speed` when the file has neither positions nor speeds).
#[cfg(test)]
pub fn load(path: &Path, speed_mps: Option<f64>) -> Result<Loaded, Error> {
    let opts = match speed_mps {
        Some(v) => ReadOptions::with_speed(v),
        None => ReadOptions::default(),
    };
    let rec = read_recording(path, &opts).map_err(|cause| Error::Io {
        context: Message::text(format!("cannot use recording {}", path.display())),
        cause,
    })?;
    let mut position_m = rec.position_m.clone();
    let mut furthest = f64::NEG_INFINITY;
    for x in position_m.iter_mut() {
        if *x < furthest {
            *x = furthest;
        } else {
            furthest = *x;
        }
    }
    let bad = rec
        .faults
        .iter()
        .map(|f| BadRange {
            // A gap's two neighbouring samples are kept, but no segment may span the gap:
            // marking both makes every segment that holds the gap excluded.
            range: match f.kind {
                FaultKind::Gap | FaultKind::Jump => {
                    f.start_index..(f.end_index.max(f.start_index + 2))
                }
                _ => f.start_index..f.end_index,
            },
            reason: format!("{}: {}", f.kind.name(), f.detail),
        })
        .collect();
    Ok(Loaded {
        rec,
        position_m,
        bad,
    })
}
