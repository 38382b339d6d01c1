//! `railrough trend`: latest level and trend per section and band from the store.

use super::StoreArgs;
use crate::commands::{print_json, print_stdout, Context};
use railrough_store::TrendReport;

/// Options of `railrough trend`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub store: StoreArgs,

    /// Print one JSON document on standard output instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `railrough trend`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let data = args.store.load()?;
    let report = TrendReport::new(&args.store.line, &data);
    ctx.progress(format_args!(
        "{} run(s), {} section(s)",
        report.runs,
        report.sections.len()
    ));
    if args.json {
        return print_json(&report);
    }
    print_stdout(&report.summary_text())
}
