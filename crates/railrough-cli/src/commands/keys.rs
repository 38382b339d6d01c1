//! `railrough keys`: every key of a model file (and of the `[vehicle]` and `[track]` tables
//! of a simulation file) with its unit, allowed range, the track models that take it and
//! what it means, from the reader's own key table ([`railrough_io::MODEL_KEYS`]).

use crate::commands::{print_json, print_stdout, Context};
use railrough::KeysReport;

#[derive(Debug, clap::Args)]
#[command(
    after_help = "The ranges are the ones the model reader enforces; a value outside them is \
                  an error naming the table and key. A simulation file (railrough simulate \
                  --help) holds the same [vehicle] and [track] tables and is accepted as \
                  --model wherever a model file is."
)]
pub struct Args {
    /// Print the keys as one JSON document: {"keys": [{"table", "key", "unit", "range",
    /// "models", "presence", "meaning"}, ...]}.
    #[arg(long)]
    pub json: bool,
}

/// Runs `railrough keys`.
pub fn run(args: Args, _ctx: &Context) -> anyhow::Result<()> {
    let report = KeysReport::new();
    if args.json {
        print_json(&report)
    } else {
        print_stdout(&report.summary_text())
    }
}
