//! The options every analysis command (derive, identify, separate) takes for its input: the
//! recording, the model file, a constant speed and the start of the first section.

use crate::commands::{finite_f64, positive_f64};
use railrough_io::Delimiter;
use std::path::PathBuf;

/// Input options shared by `derive`, `identify` and `separate` (flattened into their `Args`;
/// a command whose input help says more replaces it with `mut_arg`).
#[derive(Debug, clap::Args)]
pub struct RecordingArgs {
    /// Recording (CSV or Parquet) with columns time_s (s), accel_mps2 (m/s^2) and
    /// position_m (m) or speed_mps (m/s), or the names given by the column options below;
    /// extra columns are ignored; empty cells, NA and NaN in acceleration are missing
    /// samples.
    #[arg(value_name = "RECORDING.CSV")]
    pub recording: PathBuf,

    /// Model file (TOML) with [vehicle] and [track] tables, SI units, or a simulation file
    /// (its other tables are ignored); `railrough keys` lists every key.
    #[arg(long, value_name = "PATH")]
    pub model: PathBuf,

    /// Constant train speed in m/s, for a recording with neither position_m nor speed_mps.
    #[arg(long, value_name = "M/S", value_parser = positive_f64, allow_negative_numbers = true)]
    pub speed: Option<f64>,

    /// Start of the first section, m of track position (default: the first sample's
    /// position).
    #[arg(long, value_name = "M", value_parser = finite_f64, allow_negative_numbers = true)]
    pub start: Option<f64>,

    #[command(flatten)]
    pub columns: ColumnArgs,
}

/// Which columns of a recording hold what, and how its fields are separated, for files
/// that do not use railrough's column names.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ColumnArgs {
    /// Name of the time column (s) in the recording's header [default: time_s].
    #[arg(long, value_name = "NAME", help_heading = "Recording columns")]
    pub time_column: Option<String>,

    /// Name of the acceleration column (m/s^2) [default: accel_mps2], or LABEL=NAME.
    /// Repeat it for several channels (--accel-column left=acc_l --accel-column
    /// right=acc_r): each is analysed as a file holding only that column would be, and
    /// every section, table row and figure carries its label.
    #[arg(long, value_name = "[LABEL=]NAME", help_heading = "Recording columns")]
    pub accel_column: Vec<String>,

    /// Name of the position column (m) [default: position_m, used when present].
    #[arg(long, value_name = "NAME", help_heading = "Recording columns")]
    pub position_column: Option<String>,

    /// Name of the speed column (m/s) [default: speed_mps, used when present and there is
    /// no position column].
    #[arg(long, value_name = "NAME", help_heading = "Recording columns")]
    pub speed_column: Option<String>,

    /// Field delimiter of a CSV recording: comma, semicolon, tab or pipe [default: the one
    /// the header line uses]. With a delimiter other than the comma, decimal commas
    /// (0,25) are read as points.
    #[arg(long, value_name = "DELIMITER", value_parser = parse_delimiter, help_heading = "Recording columns")]
    pub delimiter: Option<Delimiter>,

    /// TOML file with a [columns] table (keys time, accel = "NAME" or a list of
    /// "LABEL=NAME", position, speed, delimiter; a model file may hold it): the same as
    /// the column options, which win over it.
    #[arg(
        long = "columns",
        value_name = "FILE.TOML",
        help_heading = "Recording columns"
    )]
    pub columns_file: Option<PathBuf>,
}

fn parse_delimiter(s: &str) -> Result<Delimiter, String> {
    Delimiter::parse(s)
        .ok_or_else(|| format!("'{s}' is not a delimiter: use comma, semicolon, tab or pipe"))
}

impl RecordingArgs {
    /// The column options with a `--columns` table filled in where no option was given.
    ///
    /// # Errors
    /// An unreadable `--columns` file, or a delimiter in it that is not one of the four.
    pub fn columns(&self) -> anyhow::Result<ColumnArgs> {
        let mut c = self.columns.clone();
        let Some(path) = &c.columns_file else {
            return Ok(c);
        };
        let table = railrough::ColumnsTable::from_file(path)
            .map_err(|e| anyhow::anyhow!("--columns: {}", e.cli_message()))?;
        c.time_column = c.time_column.or(table.time);
        c.position_column = c.position_column.or(table.position);
        c.speed_column = c.speed_column.or(table.speed);
        if c.accel_column.is_empty() {
            c.accel_column = table.accel;
        }
        if c.delimiter.is_none() {
            c.delimiter = match &table.delimiter {
                Some(d) => Some(
                    parse_delimiter(d)
                        .map_err(|e| anyhow::anyhow!("--columns {}: {e}", path.display()))?,
                ),
                None => None,
            };
        }
        Ok(c)
    }
}

impl ColumnArgs {
    /// Derive options that read the recording as `input` and these columns say, the
    /// acceleration from `accel_column`; every other option at its default.
    pub fn derive_options(
        &self,
        input: &RecordingArgs,
        accel_column: Option<String>,
    ) -> railrough::DeriveOptions {
        railrough::DeriveOptions {
            speed: input.speed,
            time_column: self.time_column.clone(),
            accel_column,
            position_column: self.position_column.clone(),
            speed_column: self.speed_column.clone(),
            delimiter: self.delimiter.map(|d| d.name().to_string()),
            start: input.start,
            ..railrough::DeriveOptions::default()
        }
    }

    /// The one acceleration column asked for, for the commands that take one channel.
    ///
    /// # Errors
    /// More than one `--accel-column`.
    pub fn single_accel_column(&self) -> anyhow::Result<Option<String>> {
        if self.accel_column.len() > 1 {
            anyhow::bail!(
                "{} --accel-column options given; this command processes one acceleration \
                 channel per run: run it once per channel",
                self.accel_column.len()
            );
        }
        Ok(self.accel_column.first().cloned())
    }
}
