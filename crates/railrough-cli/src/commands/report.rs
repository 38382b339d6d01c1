//! Report pieces the analysis commands (derive, identify, separate) share: the recording
//! summary of their JSON documents and the text lines for skipped stretches and faults.

use crate::commands::recording::FaultReport;
use railrough_derive::SkippedSection;
use railrough_io::PositionSource;
use serde::Serialize;
use std::fmt::Write as _;

/// The recording as summarised in the JSON documents.
#[derive(Debug, Serialize)]
pub struct RecordingJson {
    pub path: String,
    pub samples: usize,
    /// Hz
    pub sample_rate_hz: f64,
    /// s
    pub duration_s: f64,
    /// "position_m column", "integrated speed_mps", or "constant --speed".
    pub position_source: String,
    /// m
    pub first_position_m: f64,
    /// End of the covered track (last position plus one sample interval), m.
    pub covered_end_m: f64,
}

/// Where the positions came from, as the reports name it (speed in m/s).
pub fn position_source(p: PositionSource) -> String {
    match p {
        PositionSource::Column => "position_m column".into(),
        PositionSource::IntegratedSpeed => "integrated speed_mps".into(),
        PositionSource::ConstantSpeed(v) => format!("constant --speed {v} m/s"),
    }
}

/// The closing block of a text report: a blank line, `summary:` with one line per section
/// and per skipped stretch (positions and length in m), then the recording's faults under
/// `fault_heading` (which says what became of them), one line each with sample indices and
/// positions in m; no fault block when there are none.
pub fn write_summary(
    s: &mut String,
    section_lines: &[String],
    skipped: &[SkippedSection],
    fault_heading: &str,
    faults: &[FaultReport],
) -> std::fmt::Result {
    writeln!(s)?;
    writeln!(s, "summary:")?;
    for line in section_lines {
        writeln!(s, "  {line}")?;
    }
    for k in skipped {
        writeln!(
            s,
            "  skipped {:.2}-{:.2} m ({:.2} m): {}",
            k.start_m, k.end_m, k.length_m, k.reason
        )?;
    }
    if !faults.is_empty() {
        writeln!(s, "{fault_heading}")?;
        for f in faults {
            writeln!(
                s,
                "  {} samples {}-{} ({:.2}-{:.2} m): {}",
                f.kind, f.start_index, f.end_index, f.start_m, f.end_m, f.detail
            )?;
        }
    }
    Ok(())
}
