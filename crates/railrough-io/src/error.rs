//! The one error type of this crate.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where an error happened: the file, when the input came from a file.
///
/// Displays as `"<path>: "` or as nothing, so that messages read the same whether the input
/// was a file or a string handed over by a caller.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Origin(pub Option<PathBuf>);

impl Origin {
    /// An origin naming a file.
    pub fn file(path: &Path) -> Origin {
        Origin(Some(path.to_path_buf()))
    }

    /// The file, if there is one.
    pub fn path(&self) -> Option<&Path> {
        self.0.as_deref()
    }
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            Some(p) => write!(f, "{}: ", p.display()),
            None => Ok(()),
        }
    }
}

/// Most characters of one piece of input (a key, a column name, a field) quoted in a
/// message: enough to recognise it, and a 50 MB string in a file is not echoed back.
pub const QUOTE_CHARS: usize = 40;

/// `text` as quoted in a message: cut to [`QUOTE_CHARS`] characters with its full length.
pub fn quote(text: &str) -> String {
    let n = text.chars().count();
    if n <= QUOTE_CHARS {
        text.to_string()
    } else {
        let head: String = text.chars().take(QUOTE_CHARS).collect();
        format!("{head}... ({n} characters)")
    }
}

/// A list of names as quoted in a message: each [`quote`]d, at most 12 of them.
fn quote_list(names: &[String]) -> String {
    const SHOWN: usize = 12;
    let mut parts: Vec<String> = names.iter().take(SHOWN).map(|s| quote(s)).collect();
    if names.len() > SHOWN {
        parts.push(format!("and {} more", names.len() - SHOWN));
    }
    parts.join(", ")
}

/// A number for a message: 6 significant digits, so that derived values (intervals,
/// tolerances) do not show rounding noise. Values read from a file are shown in full instead.
pub(crate) fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor();
    if (-4.0..15.0).contains(&magnitude) {
        let decimals = (5.0 - magnitude).max(0.0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.5e}")
    }
}

/// Formats a TOML table name for messages; the empty name is the top level of the file.
fn table_name(table: &str) -> String {
    if table.is_empty() {
        "the top level".to_string()
    } else {
        format!("[{}]", quote(table))
    }
}

/// Everything that can go wrong reading or writing railrough's files.
///
/// Every variant carries the values involved and its message says what is allowed or what to
/// do. Line numbers are 1-based lines of the file (the CSV header is line 1).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// A file could not be opened or read.
    #[error("{origin}cannot read the file")]
    Read {
        origin: Origin,
        #[source]
        source: std::io::Error,
    },

    /// A file could not be created or written.
    #[error("{origin}cannot write the file")]
    Write {
        origin: Origin,
        #[source]
        source: std::io::Error,
    },

    /// The text is not valid TOML.
    #[error("{origin}line {line}, column {column}: invalid TOML: {}", quote(.message))]
    TomlSyntax {
        origin: Origin,
        line: usize,
        column: usize,
        message: String,
    },

    /// A required table (`[vehicle]` or `[track]`) is absent.
    #[error("{origin}missing table [{}]", quote(.table))]
    MissingTable { origin: Origin, table: String },

    /// A top-level table that the file type does not define.
    #[error("{origin}unknown table [{}]; allowed tables: {}", quote(.table), .allowed.join(", "))]
    UnknownTable {
        origin: Origin,
        table: String,
        allowed: Vec<String>,
    },

    /// A key that the table does not define (also a misspelt key).
    #[error("{origin}unknown key `{}` in {}; allowed keys: {}", quote(.key), table_name(.table), .allowed.join(", "))]
    UnknownKey {
        origin: Origin,
        /// The table holding the key; empty for the top level.
        table: String,
        key: String,
        allowed: Vec<String>,
    },

    /// A required key is absent.
    #[error("{origin}missing key `{}` in {}", quote(.key), table_name(.table))]
    MissingKey {
        origin: Origin,
        table: String,
        key: String,
    },

    /// A key holds a value of the wrong type.
    #[error("{origin}key `{}` in {} must be {expected}, found {found}", quote(.key), table_name(.table))]
    WrongType {
        origin: Origin,
        table: String,
        key: String,
        expected: &'static str,
        found: &'static str,
    },

    /// A number outside its allowed range.
    #[error("{origin}key `{}` in {} = {value:?} is out of range: it must be {allowed}{reason}", quote(.key), table_name(.table))]
    OutOfRange {
        origin: Origin,
        table: String,
        key: String,
        value: f64,
        /// The allowed range, for example `"> 0 and finite"`.
        allowed: &'static str,
        /// Why the range is what it is, starting with `"; "`, or empty.
        reason: &'static str,
    },

    /// The `model` key of `[track]` names no known rail model.
    #[error("{origin}unknown rail model \"{}\" in [track]; allowed models: {}", quote(.name), .allowed.join(", "))]
    UnknownRailModel {
        origin: Origin,
        name: String,
        allowed: Vec<String>,
    },

    /// The CSV file holds no header line.
    #[error("{origin}the file is empty; expected a header line naming the columns")]
    Empty { origin: Origin },

    /// A required column is absent from the header.
    #[error("{origin}no column `{column}` in the header line (found: {}); the first line must name the columns", quote_list(.found))]
    MissingColumn {
        origin: Origin,
        column: &'static str,
        found: Vec<String>,
    },

    /// A column name that the reader uses appears twice in the header.
    #[error("{origin}column `{}` appears more than once in the header line", quote(.column))]
    DuplicateColumn { origin: Origin, column: String },

    /// A recording with neither `position_m` nor `speed_mps` and no constant speed given.
    #[error("{origin}the recording has neither a `position_m` nor a `speed_mps` column (found: {}); pass --speed <m/s> to give a constant speed", quote_list(.found))]
    NoPositionOrSpeed { origin: Origin, found: Vec<String> },

    /// A reading option outside its allowed range.
    #[error("option {option} = {value} is invalid: it must be {allowed}")]
    InvalidOption {
        option: &'static str,
        value: f64,
        allowed: &'static str,
    },

    /// A line longer than any recording or profile line can be (a binary file, or a file
    /// without line breaks).
    #[error("{origin}line {line} is longer than {max_bytes} bytes; is this a CSV file?")]
    LineTooLong {
        origin: Origin,
        line: u64,
        max_bytes: usize,
    },

    /// A data row has too few fields to hold a required column.
    #[error(
        "{origin}line {line}: the row has {fields} field(s), too few to hold column `{column}`"
    )]
    ShortRow {
        origin: Origin,
        line: u64,
        column: &'static str,
        fields: usize,
    },

    /// A field that is not a number.
    #[error("{origin}line {line}, column `{column}`: cannot read \"{}\" as a number", quote(.text))]
    InvalidNumber {
        origin: Origin,
        line: u64,
        column: &'static str,
        text: String,
    },

    /// NaN or infinity in a column that must be finite (time, position, speed, roughness).
    #[error("{origin}line {line}, column `{column}`: {value} is not a finite number; only `accel_mps2` may hold NaN (reported as a fault)")]
    NonFinite {
        origin: Origin,
        line: u64,
        column: &'static str,
        value: f64,
    },

    /// `time_s` does not increase strictly.
    #[error("{origin}line {line}: time_s = {time_s:?} s does not increase (previous row: {previous_s:?} s); time must be strictly increasing")]
    TimeNotIncreasing {
        origin: Origin,
        line: u64,
        previous_s: f64,
        time_s: f64,
    },

    /// A sample interval that is neither the recording's interval (within the tolerance) nor
    /// a gap.
    #[error("{origin}line {line}: sample interval {} s differs from the recording's interval {} s by more than {} s and is too short to be a dropout (gaps are intervals above {} s); the sample rate must be uniform", short(*.interval_s), short(*.expected_s), short(*.tolerance_s), short(*.gap_threshold_s))]
    NonUniformSampleRate {
        origin: Origin,
        line: u64,
        interval_s: f64,
        expected_s: f64,
        tolerance_s: f64,
        gap_threshold_s: f64,
    },

    /// Positions in a roughness profile that do not increase strictly.
    #[error("{origin}line {line}: position_m = {position_m:?} m does not increase (previous row: {previous_m:?} m); profile positions must be strictly increasing")]
    PositionNotIncreasing {
        origin: Origin,
        line: u64,
        previous_m: f64,
        position_m: f64,
    },

    /// Too few data rows to make a recording or profile.
    #[error("{origin}{rows} data row(s); at least {needed} are needed")]
    TooFewRows {
        origin: Origin,
        rows: usize,
        needed: usize,
    },

    /// The vehicle never reaches the stop-speed threshold anywhere in the recording.
    #[error("{origin}the train never moves: it travels {} m in {} s and its speed never reaches {stop_speed_mps} m/s", short(*.travel_m), short(*.duration_s))]
    NeverMoves {
        origin: Origin,
        travel_m: f64,
        duration_s: f64,
        stop_speed_mps: f64,
    },

    /// Positions that only decrease: the train moves, but towards lower positions.
    #[error("{origin}the positions decrease, from {} m to {} m over {} s: position_m must increase in the direction of travel (count it the other way, or give speed_mps instead)", short(*.first_m), short(*.last_m), short(*.duration_s))]
    PositionsDecrease {
        origin: Origin,
        first_m: f64,
        last_m: f64,
        duration_s: f64,
    },

    /// A Parquet file that arrow-rs cannot read (not Parquet, corrupt, an unsupported
    /// encoding or compression).
    #[error("{origin}cannot read the Parquet file: {}", quote(.message))]
    Parquet { origin: Origin, message: String },

    /// A recording column of a type other than a floating-point number.
    #[error("{origin}column `{column}` has type {found}; recording columns must be float64 (double) or float32 (float)")]
    ColumnType {
        origin: Origin,
        column: &'static str,
        found: String,
    },

    /// A Parquet recording given to a build without Parquet support.
    #[error("{origin}this build reads no Parquet files; rebuild with `--features parquet` (cargo build --release --features parquet) or convert the recording to CSV")]
    ParquetUnsupported { origin: Origin },

    /// The columns of a recording held in memory have different lengths.
    #[error("the recording's columns have different lengths ({}); every column needs one value per sample", lengths.iter().map(|(c, n)| format!("{c}: {n}")).collect::<Vec<_>>().join(", "))]
    ColumnLengths {
        lengths: Vec<(&'static str, usize)>,
    },

    /// Columns handed to a writer have different lengths.
    #[error("cannot write {what}: the columns have different lengths ({lengths:?})")]
    LengthMismatch {
        what: &'static str,
        lengths: Vec<usize>,
    },
}

impl IoError {
    /// The file the error is about, if known.
    pub fn path(&self) -> Option<&Path> {
        self.origin().and_then(Origin::path)
    }

    fn origin(&self) -> Option<&Origin> {
        use IoError::*;
        match self {
            Read { origin, .. }
            | Write { origin, .. }
            | TomlSyntax { origin, .. }
            | MissingTable { origin, .. }
            | UnknownTable { origin, .. }
            | UnknownKey { origin, .. }
            | MissingKey { origin, .. }
            | WrongType { origin, .. }
            | OutOfRange { origin, .. }
            | UnknownRailModel { origin, .. }
            | Empty { origin }
            | MissingColumn { origin, .. }
            | DuplicateColumn { origin, .. }
            | NoPositionOrSpeed { origin, .. }
            | LineTooLong { origin, .. }
            | ShortRow { origin, .. }
            | InvalidNumber { origin, .. }
            | NonFinite { origin, .. }
            | TimeNotIncreasing { origin, .. }
            | NonUniformSampleRate { origin, .. }
            | PositionNotIncreasing { origin, .. }
            | TooFewRows { origin, .. }
            | NeverMoves { origin, .. }
            | PositionsDecrease { origin, .. }
            | Parquet { origin, .. }
            | ColumnType { origin, .. }
            | ParquetUnsupported { origin } => Some(origin),
            InvalidOption { .. } | ColumnLengths { .. } | LengthMismatch { .. } => None,
        }
    }

    fn origin_mut(&mut self) -> Option<&mut Origin> {
        use IoError::*;
        match self {
            Read { origin, .. }
            | Write { origin, .. }
            | TomlSyntax { origin, .. }
            | MissingTable { origin, .. }
            | UnknownTable { origin, .. }
            | UnknownKey { origin, .. }
            | MissingKey { origin, .. }
            | WrongType { origin, .. }
            | OutOfRange { origin, .. }
            | UnknownRailModel { origin, .. }
            | Empty { origin }
            | MissingColumn { origin, .. }
            | DuplicateColumn { origin, .. }
            | NoPositionOrSpeed { origin, .. }
            | LineTooLong { origin, .. }
            | ShortRow { origin, .. }
            | InvalidNumber { origin, .. }
            | NonFinite { origin, .. }
            | TimeNotIncreasing { origin, .. }
            | NonUniformSampleRate { origin, .. }
            | PositionNotIncreasing { origin, .. }
            | TooFewRows { origin, .. }
            | NeverMoves { origin, .. }
            | PositionsDecrease { origin, .. }
            | Parquet { origin, .. }
            | ColumnType { origin, .. }
            | ParquetUnsupported { origin } => Some(origin),
            InvalidOption { .. } | ColumnLengths { .. } | LengthMismatch { .. } => None,
        }
    }

    /// Names the file in an error that came from parsing text without one (for example
    /// [`crate::parse_model_from_table`] on a table the caller read); an error that already
    /// names a file keeps it.
    pub fn with_path(mut self, path: &Path) -> IoError {
        if let Some(origin) = self.origin_mut() {
            if origin.0.is_none() {
                origin.0 = Some(path.to_path_buf());
            }
        }
        self
    }
}
