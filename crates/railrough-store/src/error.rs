//! Errors of the store crate.

use thiserror::Error;

/// What can go wrong placing, storing or querying runs.
#[derive(Debug, Error)]
pub enum StoreError {
    /// Bad input: a value, a file's content or a combination of options.
    #[error("{0}")]
    Invalid(String),
    /// Reading the recording failed.
    #[error(transparent)]
    Recording(#[from] railrough_io::IoError),
    /// The derivation failed (no section fits, none usable).
    #[error(transparent)]
    Derive(#[from] railrough_derive::DeriveError),
    /// A file of the store could not be read or written.
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// A Parquet file could not be read or written.
    #[error("{what}: {source}")]
    Parquet {
        what: String,
        #[source]
        source: parquet::errors::ParquetError,
    },
    /// A CSV input (a limit curve) could not be read.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// An error in the context of what was being done (`cannot ingest rec.csv`).
    #[error("{what}")]
    Context {
        what: String,
        #[source]
        source: Box<StoreError>,
    },
    /// An Arrow batch could not be built or read.
    #[error("{what}: {source}")]
    Arrow {
        what: String,
        #[source]
        source: arrow_schema::ArrowError,
    },
}

impl StoreError {
    /// An I/O error with what was being done.
    pub fn io(what: impl Into<String>, source: std::io::Error) -> StoreError {
        StoreError::Io {
            what: what.into(),
            source,
        }
    }
}
