//! `railrough`: rail roughness spectra from axle-box acceleration.
//!
//! A thin layer over the library crates: clap parses the command line, each command in
//! [`commands`] validates its inputs, calls the libraries and writes results. Errors are
//! printed once, as `error: <message>: <cause>: ...`, and the process exits with status 1.
//!
//! To add a command: write `src/commands/<name>.rs` with an `Args` struct (clap `Args`
//! derive) and `pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()>`, declare the
//! module in `src/commands/mod.rs`, and add one variant and one match arm to [`Commands`].

mod commands;
mod stdout;

use clap::{Parser, Subcommand};
use commands::Context;
use std::process::ExitCode;

/// Rail roughness spectra from axle-box acceleration (Carrigan & Talbot).
#[derive(Debug, Parser)]
#[command(name = "railrough", version, about, long_about = None)]
struct Cli {
    /// Hide progress messages on standard error (errors are still printed).
    #[arg(short, long, global = true)]
    quiet: bool,

    #[command(subcommand)]
    command: Commands,
}

#[derive(Debug, Subcommand)]
enum Commands {
    /// Rail roughness spectra for consecutive sections of track from a recording (paper
    /// Section 2.1): band levels against the ISO 3095:2013 limit, a roughness map and plots.
    Derive(commands::derive::Args),
    /// Fit the contact stiffness and/or wheel mass on a reference stretch measured both by
    /// ABA and directly, and write a calibrated model file.
    Calibrate(commands::calibrate::Args),
    /// Compare an ABA-derived and a direct roughness spectrum of the same stretch, band by
    /// band, with the mean and largest difference per wavelength range.
    Compare(commands::compare::Args),
    /// Track foundation stiffness and damping per section from the P2 resonance in the
    /// axle-box acceleration spectrum (paper Section 4), with the Cano et al. baseline.
    Identify(commands::identify::Args),
    /// Derive a run on its line's section grid (chainage from a column, from positions with
    /// a start and direction, or from lat/lon on an alignment) and store it in the Parquet
    /// results store; the same run id again replaces it.
    Ingest(commands::network::ingest::Args),
    /// Every model-file key with its unit, allowed range, the track models that take it and
    /// what it means.
    Keys(commands::keys::Args),
    /// The vehicle-track model: P2 resonance, static track stiffness and the
    /// roughness-to-acceleration transfer function |H(f)|.
    Model(commands::model::Args),
    /// EN 15610 processing of a direct roughness measurement (trolley, laser): spike
    /// removal, optional curvature processing, Method A band spectra per section.
    Profile(commands::profile::Args),
    /// The grinding plan from the store: contiguous stretches above the limit in the latest
    /// runs, ranked by worst exceedance x length.
    Plan(commands::network::plan::Args),
    /// A self-contained HTML report of a line from the store: sections coloured by
    /// exceedance, a heat map, each section's spectrum and history, the plan.
    Report(commands::network::report::Args),
    /// Run the paper's experiments end to end on built-in defaults (Table 1, ISO 3095:2013
    /// roughness, seeded) and write figures, tables and summary.json.
    Reproduce(commands::paper::Args),
    /// Wheel and rail roughness separated by synchronous averaging over whole wheel
    /// revolutions (paper Section 5), with the circumference estimated from the recording.
    Separate(commands::separate::Args),
    /// Simulate an axle-box acceleration recording (moving-element vehicle-track model) from
    /// a simulation file, with synthesised, measured or zero rail and wheel roughness.
    Simulate(commands::simulate::Args),
    /// Latest level and trend (dB per year with its standard error) per section and band
    /// from all runs of a line in the store.
    Trend(commands::network::trend::Args),
}

impl Commands {
    fn run(self, ctx: &Context) -> anyhow::Result<()> {
        match self {
            Commands::Calibrate(args) => commands::calibrate::run(args, ctx),
            Commands::Compare(args) => commands::compare::run(args, ctx),
            Commands::Derive(args) => commands::derive::run(args, ctx),
            Commands::Identify(args) => commands::identify::run(args, ctx),
            Commands::Ingest(args) => commands::network::ingest::run(args, ctx),
            Commands::Keys(args) => commands::keys::run(args, ctx),
            Commands::Model(args) => commands::model::run(args, ctx),
            Commands::Profile(args) => commands::profile::run(args, ctx),
            Commands::Plan(args) => commands::network::plan::run(args, ctx),
            Commands::Report(args) => commands::network::report::run(args, ctx),
            Commands::Reproduce(args) => commands::paper::run(args, ctx),
            Commands::Separate(args) => commands::separate::run(args, ctx),
            Commands::Simulate(args) => commands::simulate::run(args, ctx),
            Commands::Trend(args) => commands::network::trend::run(args, ctx),
        }
    }
}

fn main() -> ExitCode {
    // On SIGINT or SIGTERM, remove the temporary outputs (destructors do not run then) and
    // exit with status 130 (interrupted); final outputs are only ever complete.
    // Failing to install the handler leaves the default behaviour, which is still safe for
    // the outputs (temporaries then stay behind under their hidden names).
    let _ = ctrlc::set_handler(|| {
        railrough::output::remove_temporaries();
        std::process::exit(130);
    });
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    let ctx = Context { quiet: cli.quiet };
    match cli.command.run(&ctx) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if stdout::is_stdout_closed(&e) {
                // The reader of standard output went away (`railrough model ... | head`):
                // not an error of ours. A broken pipe on a file output is an error.
                return ExitCode::SUCCESS;
            }
            // Library messages name options (the `min_wavelength` option); on the command
            // line they are flags (--min-wavelength).
            let message = railrough::error::options_as_flags(&format!("{e:#}"));
            eprintln!("error: {}", one_line(&message));
            ExitCode::FAILURE
        }
    }
}

/// Most characters of an error message printed: the messages quote little of their input,
/// and this bounds whatever a library's message holds.
const MAX_ERROR_CHARS: usize = 2000;

/// `message` on one line (line breaks become "; ") and at most [`MAX_ERROR_CHARS`] long.
fn one_line(message: &str) -> String {
    let flat = message.trim_end().replace('\n', "; ");
    if flat.chars().count() <= MAX_ERROR_CHARS {
        flat
    } else {
        let head: String = flat.chars().take(MAX_ERROR_CHARS).collect();
        format!("{head}... (message cut)")
    }
}

/// Prints a command-line error in at most two lines (help and version print as usual):
/// clap's message with its usage section left out, then where to find more.
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    let text = e.render().to_string();
    let mut message: Vec<&str> = Vec::new();
    for line in text.lines().map(str::trim) {
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        if !line.is_empty() {
            message.push(line);
        }
    }
    let message = message.join(" ");
    let message = message.strip_prefix("error: ").unwrap_or(&message);
    eprintln!("error: {}", one_line(message));
    eprintln!("For more information, try '--help'.");
    ExitCode::from(2)
}
