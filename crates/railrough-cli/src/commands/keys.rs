//! `railrough keys`: every key of a model file (and of the `[vehicle]` and `[track]` tables
//! of a simulation file) with its unit, allowed range, the track models that take it and
//! what it means, from the reader's own key table ([`railrough_io::MODEL_KEYS`]).

use crate::commands::{print_json, print_stdout, Context};
use railrough_io::MODEL_KEYS;
use serde::Serialize;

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

#[derive(Debug, Serialize)]
struct KeyReport {
    table: &'static str,
    key: &'static str,
    unit: &'static str,
    range: String,
    models: &'static str,
    presence: &'static str,
    meaning: &'static str,
}

#[derive(Debug, Serialize)]
struct Report {
    keys: Vec<KeyReport>,
}

fn report() -> Report {
    Report {
        keys: MODEL_KEYS
            .iter()
            .map(|k| {
                let (unit, range) = k.unit_and_range();
                KeyReport {
                    table: k.table,
                    key: k.key,
                    unit,
                    range,
                    models: k.models,
                    presence: k.presence,
                    meaning: k.meaning,
                }
            })
            .collect(),
    }
}

/// The key list as text: one block per table, a line per key.
fn text(report: &Report) -> String {
    let width = |f: &dyn Fn(&KeyReport) -> usize| report.keys.iter().map(f).max().unwrap_or(0);
    let key_w = width(&|k| k.key.len()).max("key".len());
    let unit_w = width(&|k| k.unit.len()).max("unit".len());
    let range_w = width(&|k| k.range.len()).max("range".len());
    let models_w = width(&|k| k.models.len()).max("track models".len());
    let mut out = String::from(
        "Model file keys (TOML, SI units). Track models: euler-winkler (default), discrete, \
         two-layer.\n",
    );
    let mut table = "";
    for k in &report.keys {
        if k.table != table {
            table = k.table;
            out.push_str(&format!(
                "\n[{table}]\n  {:key_w$}  {:unit_w$}  {:range_w$}  {:models_w$}  presence; meaning\n",
                "key", "unit", "range", "track models"
            ));
        }
        out.push_str(&format!(
            "  {:key_w$}  {:unit_w$}  {:range_w$}  {:models_w$}  {}; {}\n",
            k.key, k.unit, k.range, k.models, k.presence, k.meaning
        ));
    }
    out
}

pub fn run(args: Args, _ctx: &Context) -> anyhow::Result<()> {
    let report = report();
    if args.json {
        print_json(&report)
    } else {
        print_stdout(&text(&report))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_lists_every_key_once_with_its_unit() {
        let r = report();
        let t = text(&r);
        for k in &r.keys {
            let lines: Vec<&str> = t
                .lines()
                .filter(|l| l.split_whitespace().next() == Some(k.key))
                .collect();
            assert_eq!(lines.len(), 1, "{}", k.key);
            assert!(lines[0].contains(k.unit), "{}", lines[0]);
            assert!(lines[0].contains(&k.range), "{}", lines[0]);
        }
    }
}
