//! The one error type of the facade.
//!
//! Messages are built to read the same from the command line and from a library call: an
//! option is named as the library spells it (`segment_length`), and
//! [`Error::cli_message`] spells it as the command-line flag (`--segment-length`).

use railrough_derive::DeriveError;
use railrough_dynamics::DynamicsError;
use railrough_io::IoError;
use railrough_spectra::SpectraError;
use std::fmt;

/// One piece of a message: text, or the name of an option (snake_case, as in
/// [`crate::DeriveOptions`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Piece {
    /// Plain text.
    Text(String),
    /// An option name, `segment_length`; on the command line `--segment-length`.
    Option(&'static str),
}

/// A message whose option names can be spelled for the library or for the command line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Message(pub Vec<Piece>);

impl Message {
    /// A message of plain text.
    pub fn text(text: impl Into<String>) -> Message {
        Message(vec![Piece::Text(text.into())])
    }

    /// Appends plain text.
    pub fn and(mut self, text: impl Into<String>) -> Message {
        self.0.push(Piece::Text(text.into()));
        self
    }

    /// Appends an option name.
    pub fn option(mut self, name: &'static str) -> Message {
        self.0.push(Piece::Option(name));
        self
    }

    /// Whether the message holds nothing.
    pub fn is_empty(&self) -> bool {
        self.0
            .iter()
            .all(|p| matches!(p, Piece::Text(t) if t.is_empty()))
    }

    /// The message with option names as command-line flags (`--segment-length`).
    pub fn cli(&self) -> String {
        self.render(true)
    }

    fn render(&self, cli: bool) -> String {
        let mut s = String::new();
        for p in &self.0 {
            match p {
                Piece::Text(t) => s.push_str(t),
                Piece::Option(name) if cli => {
                    s.push_str("--");
                    s.push_str(&name.replace('_', "-"));
                }
                Piece::Option(name) => s.push_str(name),
            }
        }
        s
    }
}

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(false))
    }
}

/// Why a job produced no result.
///
/// Every message says what was wrong and what is allowed; causes from the library crates
/// are part of the message (`context: cause: cause of the cause`), so the error has no
/// separate [`std::error::Error::source`]. Per-section problems are not errors: they are
/// reported as skipped sections or excluded segments inside a result.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// A file or in-memory recording, model or profile that cannot be read or used.
    Io {
        /// What was being read (may be empty).
        context: Message,
        /// The reader's error.
        cause: IoError,
    },
    /// A recording that was read but gives no result (too short, no usable section, a
    /// setting out of range).
    Derive {
        /// What was being done (`cannot derive rec.csv`).
        context: Message,
        /// The pipeline's error.
        cause: DeriveError,
    },
    /// A model (or a model with identified foundation values) out of its physical range,
    /// or a simulation that could not run.
    Dynamics {
        /// What the model was for (may be empty).
        context: Message,
        /// The model check's or the simulator's error.
        cause: DynamicsError,
    },
    /// A roughness profile or spectrum that cannot be built (a profile file with bad
    /// values, a synthesis out of range).
    Spectra {
        /// What was being built.
        context: Message,
        /// The spectra crate's error.
        cause: SpectraError,
    },
    /// An option out of range, options that contradict each other, or input (arrays,
    /// file contents) that cannot be used.
    Invalid {
        /// What is wrong and what is allowed.
        message: Message,
    },
    /// The operating system could not read or write a file.
    System {
        /// What was being read or written.
        context: Message,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// The computation failed on input that passed every check (the simulator diverged,
    /// a signal-processing step failed).
    Computation {
        /// What failed and what to check.
        message: Message,
    },
}

impl Error {
    /// An [`Error::Invalid`] with this message.
    pub fn invalid(message: Message) -> Error {
        Error::Invalid { message }
    }

    /// An [`Error::Invalid`] of plain text.
    pub fn invalid_text(text: impl Into<String>) -> Error {
        Error::Invalid {
            message: Message::text(text),
        }
    }

    /// A pipeline error in `context`; a start beyond the recording names the option.
    pub(crate) fn derive(context: Message, cause: DeriveError) -> Error {
        match cause {
            DeriveError::StartBeyondEnd {
                start_m,
                first_m,
                end_m,
            } => Error::Invalid {
                message: Message(context.0).and(": ").option("start").and(format!(
                    " {start_m} m lies beyond the recording, which covers \
                         {first_m:.2}-{end_m:.2} m of track"
                )),
            },
            cause => Error::Derive { context, cause },
        }
    }

    /// The error with `what` (what was being done) put in front of its message.
    pub(crate) fn in_context(self, what: &str) -> Error {
        let front = |m: Message| {
            let mut pieces = vec![Piece::Text(what.to_string())];
            if !m.is_empty() {
                pieces.push(Piece::Text(": ".to_string()));
                pieces.extend(m.0);
            }
            Message(pieces)
        };
        match self {
            Error::Io { context, cause } => Error::Io {
                context: front(context),
                cause,
            },
            Error::Derive { context, cause } => Error::Derive {
                context: front(context),
                cause,
            },
            Error::Dynamics { context, cause } => Error::Dynamics {
                context: front(context),
                cause,
            },
            Error::System { context, cause } => Error::System {
                context: front(context),
                cause,
            },
            Error::Spectra { context, cause } => Error::Spectra {
                context: front(context),
                cause,
            },
            Error::Invalid { message } => Error::Invalid {
                message: front(message),
            },
            Error::Computation { message } => Error::Computation {
                message: front(message),
            },
        }
    }

    /// Whether the error is about the input (file contents, arrays, options, model) rather
    /// than the machine (a file the system cannot read) or a failed computation. Bindings
    /// map these to their "bad value" error (Python: `railrough.InputError`, a
    /// `ValueError`).
    pub fn is_input(&self) -> bool {
        match self {
            Error::Io { cause, .. } => {
                !matches!(cause, IoError::Read { .. } | IoError::Write { .. })
            }
            Error::Derive { cause, .. } => !matches!(cause, DeriveError::Signal(_)),
            Error::Dynamics { cause, .. } => !matches!(
                cause,
                DynamicsError::NonFiniteResponse { .. } | DynamicsError::SingularMatrix { .. }
            ),
            Error::Spectra { .. } | Error::Invalid { .. } => true,
            Error::System { .. } | Error::Computation { .. } => false,
        }
    }

    /// The message with options spelled as the command-line flags (`--start` for
    /// `start`); otherwise the same as [`fmt::Display`].
    pub fn cli_message(&self) -> String {
        self.render(true)
    }

    fn render(&self, cli: bool) -> String {
        let pick = |m: &Message| m.render(cli);
        let with = |context: &Message, cause: &dyn std::error::Error| {
            let c = pick(context);
            let chain = if cli {
                options_as_flags(&chain(cause))
            } else {
                chain(cause)
            };
            if c.is_empty() {
                chain
            } else {
                format!("{c}: {chain}")
            }
        };
        match self {
            Error::Io { context, cause } => with(context, cause),
            Error::Derive { context, cause } => with(context, cause),
            Error::Dynamics { context, cause } => with(context, cause),
            Error::Spectra { context, cause } => with(context, cause),
            Error::System { context, cause } => with(context, cause),
            Error::Invalid { message } | Error::Computation { message } => pick(message),
        }
    }
}

/// The library crates name an option as "the `name` option"; on the command line it is
/// `--name` (underscores as dashes).
pub fn options_as_flags(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("the `") {
        let after = &rest[at + 5..];
        match after.find("` option") {
            Some(end)
                if end > 0
                    && after[..end]
                        .bytes()
                        .all(|b| b.is_ascii_lowercase() || b == b'_') =>
            {
                out.push_str(&rest[..at]);
                out.push_str("--");
                out.push_str(&after[..end].replace('_', "-"));
                rest = &after[end + 8..];
            }
            _ => {
                out.push_str(&rest[..at + 5]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(false))
    }
}

impl std::error::Error for Error {}

/// An input error of plain text from format arguments.
macro_rules! anyhow {
    ($($t:tt)*) => {
        $crate::error::Error::invalid_text(format!($($t)*))
    };
}
pub(crate) use anyhow;

/// Returns an input error of plain text from format arguments.
macro_rules! bail {
    ($($t:tt)*) => {
        return Err($crate::error::anyhow!($($t)*))
    };
}
pub(crate) use bail;

/// Puts what was being done in front of an error's message.
pub(crate) trait Context<T> {
    fn context(self, what: impl std::fmt::Display) -> Result<T, Error>;
    fn with_context(self, what: impl FnOnce() -> String) -> Result<T, Error>;
}

impl<T, E: Into<Error>> Context<T> for Result<T, E> {
    fn context(self, what: impl std::fmt::Display) -> Result<T, Error> {
        self.map_err(|e| e.into().in_context(&what.to_string()))
    }

    fn with_context(self, what: impl FnOnce() -> String) -> Result<T, Error> {
        self.map_err(|e| e.into().in_context(&what()))
    }
}

/// `e` and its sources, joined by ": " (as `anyhow` prints a chain with `{:#}`).
pub(crate) fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut next = e.source();
    while let Some(cause) = next {
        s.push_str(": ");
        s.push_str(&cause.to_string());
        next = cause.source();
    }
    s
}

impl From<IoError> for Error {
    fn from(cause: IoError) -> Error {
        Error::Io {
            context: Message::default(),
            cause,
        }
    }
}

impl From<DeriveError> for Error {
    fn from(cause: DeriveError) -> Error {
        Error::derive(Message::default(), cause)
    }
}

impl From<railrough_dynamics::P2Error> for Error {
    fn from(cause: railrough_dynamics::P2Error) -> Error {
        let message = Message::text(cause.to_string());
        match cause {
            railrough_dynamics::P2Error::InvalidParameter { .. } => Error::Invalid { message },
            _ => Error::Computation { message },
        }
    }
}

impl From<std::fmt::Error> for Error {
    fn from(_: std::fmt::Error) -> Error {
        Error::Computation {
            message: Message::text("cannot format the text"),
        }
    }
}

impl From<serde_json::Error> for Error {
    fn from(cause: serde_json::Error) -> Error {
        Error::Computation {
            message: Message::text(format!("cannot write JSON: {cause}")),
        }
    }
}

impl From<std::io::Error> for Error {
    fn from(cause: std::io::Error) -> Error {
        Error::System {
            context: Message::default(),
            cause,
        }
    }
}

impl From<SpectraError> for Error {
    fn from(cause: SpectraError) -> Error {
        Error::Spectra {
            context: Message::default(),
            cause,
        }
    }
}

impl From<DynamicsError> for Error {
    fn from(cause: DynamicsError) -> Error {
        Error::Dynamics {
            context: Message::default(),
            cause,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_spelled_for_the_library_or_the_command_line() {
        let e = Error::invalid(
            Message::text("")
                .option("fmin")
                .and(" 5 Hz must be below ")
                .option("fmax")
                .and(" 4 Hz"),
        );
        assert_eq!(e.to_string(), "fmin 5 Hz must be below fmax 4 Hz");
        assert_eq!(e.cli_message(), "--fmin 5 Hz must be below --fmax 4 Hz");
        let e = Error::invalid(Message::text("").option("segment_length").and(" = 0"));
        assert_eq!(e.cli_message(), "--segment-length = 0");
        assert!(e.is_input());
    }

    #[test]
    fn reader_messages_name_the_flag_on_the_command_line() {
        assert_eq!(
            options_as_flags("give a constant speed (the `speed` option, m/s)"),
            "give a constant speed (--speed, m/s)"
        );
        assert_eq!(
            options_as_flags("the `time_column` option or the `x` file"),
            "--time-column or the `x` file"
        );
        // Not an option name: left as written.
        assert_eq!(options_as_flags("the `Speed` option"), "the `Speed` option");
    }

    #[test]
    fn a_cause_chain_is_part_of_the_message() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = Error::Io {
            context: Message::text("cannot use recording r.csv"),
            cause: IoError::Read {
                origin: railrough_io::Origin::default(),
                source: io,
            },
        };
        assert_eq!(
            e.to_string(),
            "cannot use recording r.csv: cannot read the file: no such file"
        );
        assert!(!e.is_input());
        fn send_sync<T: Send + Sync + 'static>(_: &T) {}
        send_sync(&e);
    }
}
