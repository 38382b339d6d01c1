//! Standard output: a reader that goes away (`railrough model | head`) ends the run
//! quietly; [`print_stdout`] marks that error with [`StdoutClosed`], so a broken pipe on a
//! *file* output stays an error.

use anyhow::anyhow;
use std::io::Write;

/// The error of writing to a standard output whose reader has gone away.
#[derive(Debug)]
pub struct StdoutClosed;

impl std::fmt::Display for StdoutClosed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output was closed")
    }
}

impl std::error::Error for StdoutClosed {}

/// Writes `text` to standard output; a closed pipe becomes [`StdoutClosed`].
pub fn print_stdout(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(anyhow!(StdoutClosed)),
        Err(e) => Err(anyhow::Error::from(e).context("cannot write to standard output")),
    }
}

/// Whether an error chain is [`StdoutClosed`] (standard output's reader went away).
pub fn is_stdout_closed(e: &anyhow::Error) -> bool {
    e.chain()
        .any(|c| c.downcast_ref::<StdoutClosed>().is_some())
}
