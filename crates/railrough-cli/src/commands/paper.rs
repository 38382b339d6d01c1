//! `railrough reproduce`: the paper's experiments end to end on built-in defaults (the
//! library's [`railrough::reproduce`]), with progress on standard error.

use super::{print_json, print_stdout, Context};
use railrough::reproduce::{reproduce, ReproduceEvent, DEFAULT_SEED};
use std::path::PathBuf;

/// Arguments of `railrough reproduce`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Writes to DIR: summary.json (the figures the README lists), \
    fig1b, fig2a, fig2b, fig3 and hf (SVG and PNG), and the data behind every figure as \
    CSV. Runs in well under a minute on two cores."
)]
pub struct Args {
    /// Output directory for figures, tables and summary.json (created if missing).
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub out: PathBuf,

    /// Seed of the synthesised roughness profiles (each experiment derives its own from it).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,

    /// Print summary.json on standard output as well.
    #[arg(long)]
    pub json: bool,
}

/// Runs the whole reproduction.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let mut bar = None;
    let result = reproduce(&args.out, "--out", args.seed, &mut |e| match e {
        ReproduceEvent::Step(text) => ctx.progress(text),
        ReproduceEvent::Simulating(f) => bar
            .get_or_insert_with(|| ctx.progress_bar(1000, "simulating"))
            .set_position((f * 1000.0) as u64),
        ReproduceEvent::Simulated => {
            if let Some(b) = bar.take() {
                b.finish_and_clear();
            }
        }
        _ => {}
    })?;
    if args.json {
        let summary: serde_json::Value = serde_json::from_str(&result.summary_json)?;
        print_json(&summary)?;
        ctx.progress(&result.table);
    } else {
        print_stdout(&result.table)?;
    }
    ctx.progress(format!(
        "wrote {} in {:.1} s",
        args.out.display(),
        result.runtime_s
    ));
    Ok(())
}
