//! One module per subcommand, plus what they share: the run context, number parsers for
//! clap and standard-output helpers.
//!
//! Each command module exposes `Args` (clap `Args` derive; every option's help states its
//! unit) and `pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()>`.

pub mod calibrate;
pub mod common_args;
pub mod compare;
pub mod derive;
pub mod identify;
pub mod keys;
pub mod model;
pub mod network;
pub mod paper;
pub mod profile;
pub mod report;
pub mod separate;
pub mod simulate;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use railrough::{Event, Progress, StreamStats};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Settings shared by all commands (from the global flags).
#[derive(Debug, Clone, Copy)]
pub struct Context {
    /// `-q/--quiet`: no progress output on standard error.
    pub quiet: bool,
}

impl Context {
    /// A progress message on standard error, unless quiet. Standard output is reserved for
    /// results (and for the JSON document with `--json`).
    pub fn progress(&self, message: impl std::fmt::Display) {
        if !self.quiet {
            eprintln!("{message}");
        }
    }

    /// A progress bar on standard error for `len` steps, hidden when quiet or when standard
    /// error is not a terminal (logs and CI should not fill with redraws).
    #[allow(dead_code)] // For the long-running commands (simulate, derive, reproduce).
    pub fn progress_bar(&self, len: u64, what: &str) -> ProgressBar {
        if self.quiet || !std::io::stderr().is_terminal() {
            return ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
        }
        let bar = ProgressBar::new(len);
        if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
        bar
    }
}

/// A library error as the command line prints it: options spelled as flags.
pub fn lib(e: railrough::Error) -> anyhow::Error {
    anyhow::anyhow!(e.cli_message())
}

/// A progress callback that prints a line on standard error at most every `every`
/// (nothing when quiet): rows, recording time and track read, sections done.
pub fn stderr_progress(ctx: &Context, every: Duration) -> impl FnMut(&Progress) + '_ {
    let mut last = Instant::now();
    move |p: &Progress| {
        if last.elapsed() >= every {
            last = Instant::now();
            ctx.progress(format_args!(
                "  read {:.1} M rows ({:.0} s of recording, {:.0} m of track), {} section(s) done",
                p.rows as f64 / 1e6,
                p.elapsed_recording_s,
                p.position_m,
                p.sections
            ));
        }
    }
}

/// The events of a library job as the analysis commands show them: progress every 2 s and
/// warnings on standard error; what was read (and the fault count) into `read`, printed
/// once the job has succeeded.
pub fn events<'a>(
    ctx: &'a Context,
    read: &'a mut Option<(StreamStats, usize)>,
) -> impl FnMut(Event<'_>) + 'a {
    let mut progress = stderr_progress(ctx, Duration::from_secs(2));
    move |e: Event<'_>| match e {
        Event::Progress(p) => progress(p),
        Event::Warning(w) => ctx.progress(format_args!("warning: {w}")),
        Event::Read { stats, faults } => *read = Some((stats.clone(), faults)),
        _ => {}
    }
}

/// Writes `text` to standard output. A closed pipe surfaces as
/// [`crate::stdout::StdoutClosed`], so `railrough ... | head` ends quietly.
pub fn print_stdout(text: &str) -> anyhow::Result<()> {
    crate::stdout::print_stdout(text)
}

/// Prints `value` as one pretty JSON document on standard output.
/// Prints the reports of every channel: the one JSON document with `json`, else each
/// channel's text from `text(index, report)`, under a "channel LABEL (column NAME)" heading
/// when there are several.
pub fn print_channels<R: serde::Serialize>(
    d: &railrough::Channels<R>,
    json: bool,
    mut text: impl FnMut(usize, &R) -> anyhow::Result<String>,
) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    if json {
        let mut out = d.to_json();
        out.push('\n');
        return print_stdout(&out);
    }
    let mut out = String::new();
    for (i, c) in d.channels.iter().enumerate() {
        if d.is_multi() {
            writeln!(out, "channel {} (column {})", c.label, c.column)?;
        }
        out.push_str(&text(i, &c.report)?);
        if d.is_multi() {
            out.push('\n');
        }
    }
    print_stdout(&out)
}

pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    print_stdout(&text)
}

/// clap value parser: a finite number greater than zero.
pub fn positive_f64(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "{v} is not allowed: the value must be finite and greater than 0"
        ))
    }
}

/// clap value parser: any finite number.
pub fn finite_f64(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{v} is not allowed: the value must be finite"))
    }
}

/// clap value parser: a segment overlap fraction in [0, 0.95).
pub fn overlap_fraction(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if (0.0..0.95).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{v} is not allowed: the overlap is a fraction in [0, 0.95), e.g. 0.5 for 50 %"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positive_f64_accepts_only_finite_positive_numbers() {
        assert_eq!(positive_f64("20"), Ok(20.0));
        assert_eq!(positive_f64(" 1e-3 "), Ok(1e-3));
        for bad in ["0", "-1", "inf", "NaN", "abc", ""] {
            assert!(positive_f64(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn only_a_closed_standard_output_is_quiet() {
        let e = anyhow::anyhow!(crate::stdout::StdoutClosed).context("writing the table");
        assert!(crate::stdout::is_stdout_closed(&e));
        // A broken pipe on a file output is an error like any other.
        let file = anyhow::Error::from(std::io::Error::from(std::io::ErrorKind::BrokenPipe))
            .context("cannot write --csv out.csv");
        assert!(!crate::stdout::is_stdout_closed(&file));
    }
}
