//! The options every analysis command (derive, identify, separate) takes for its input: the
//! recording, the model file, a constant speed and the start of the first section.

use crate::commands::{finite_f64, positive_f64};
use std::path::PathBuf;

/// Input options shared by `derive`, `identify` and `separate` (flattened into their `Args`;
/// a command whose input help says more replaces it with `mut_arg`).
#[derive(Debug, clap::Args)]
pub struct RecordingArgs {
    /// Recording (CSV) with columns time_s (s), accel_mps2 (m/s^2) and position_m (m) or
    /// speed_mps (m/s); extra columns are ignored.
    #[arg(value_name = "RECORDING.CSV")]
    pub recording: PathBuf,

    /// Model file (TOML) with [vehicle] and [track] tables, SI units.
    #[arg(long, value_name = "PATH")]
    pub model: PathBuf,

    /// Constant train speed in m/s, for a recording with neither position_m nor speed_mps.
    #[arg(long, value_name = "M/S", value_parser = positive_f64, allow_negative_numbers = true)]
    pub speed: Option<f64>,

    /// Start of the first section, m of track position (default: the first sample's
    /// position).
    #[arg(long, value_name = "M", value_parser = finite_f64, allow_negative_numbers = true)]
    pub start: Option<f64>,
}
