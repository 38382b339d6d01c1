//! `railrough plan`: the grinding plan from the store.

use super::{read_alignment, PlanArgs, StoreArgs};
use crate::commands::{print_json, print_stdout, Context};
use anyhow::Context as _;
use railrough_store::PlanReport;

/// Options of `railrough plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub store: StoreArgs,

    #[command(flatten)]
    pub plan: PlanArgs,

    /// Print one JSON document on standard output instead of the table.
    #[arg(long)]
    pub json: bool,

    /// Write the stretches as GeoJSON LineStrings (for QGIS or ArcGIS) along --alignment.
    #[arg(long, value_name = "OUT.GEOJSON", requires = "alignment")]
    pub geojson: Option<std::path::PathBuf>,

    /// The line's centreline (GeoJSON LineString, [lon, lat] degrees; its first point at
    /// --chainage-start or its property chainage_start_m, else 0 m), for --geojson.
    #[arg(long, value_name = "LINE.GEOJSON")]
    pub alignment: Option<std::path::PathBuf>,

    /// Chainage of the alignment's first point, m.
    #[arg(long, value_name = "M", value_parser = crate::commands::finite_f64,
          allow_negative_numbers = true)]
    pub chainage_start: Option<f64>,
}

/// Runs `railrough plan`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let data = args.store.load()?;
    let settings = args.plan.settings()?;
    let report = PlanReport::new(&args.store.line, &data, &settings, args.plan.limit_name())?;
    ctx.progress(format_args!(
        "{} run(s), {} section(s): {} stretch(es) above the limit by more than {} dB",
        data.runs.len(),
        data.sections.len(),
        report.stretches.len(),
        settings.threshold_db
    ));
    if let (Some(out), Some(al)) = (&args.geojson, &args.alignment) {
        let alignment = read_alignment(al, args.chainage_start)?;
        // Vertices every 5 m follow a curved alignment closely enough for a map.
        let doc = railrough_store::analysis::stretches_geojson(&alignment, &report.stretches, 5.0);
        std::fs::write(out, serde_json::to_string_pretty(&doc)?)
            .with_context(|| format!("cannot write --geojson {}", out.display()))?;
        ctx.progress(format_args!("wrote {}", out.display()));
    }
    if args.json {
        return print_json(&report);
    }
    print_stdout(&report.summary_text())
}
