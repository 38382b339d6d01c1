//! Report pieces the analysis commands (derive, identify, separate) share: the line on what
//! was read, and the text lines for skipped stretches and faults.

use crate::commands::Context;
use railrough::{FaultReport, SkippedSection, StreamStats};
use std::fmt::Write as _;

/// Prints what was read (the recording's samples, rate, track and faults) on standard
/// error, with `more` after it.
pub fn print_read_summary(
    ctx: &Context,
    path: &std::path::Path,
    read: Option<(StreamStats, usize)>,
    more: &str,
) {
    if let Some((stats, faults)) = read {
        ctx.progress(format_args!(
            "read {}: {} samples at {} Hz, {:.2} m of track from {:.2} m, {} fault(s){more}",
            path.display(),
            stats.rows,
            stats.sample_rate_hz,
            stats.covered_end_m - stats.first_position_m,
            stats.first_position_m,
            faults
        ));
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
