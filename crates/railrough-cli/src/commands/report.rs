//! What the analysis commands (derive, identify, separate) print on standard error once a
//! recording has been read.

use crate::commands::Context;
use railrough::StreamStats;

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
