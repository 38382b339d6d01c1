//! The network map commands: `ingest` a run into the store, and the questions answered from
//! it (`plan`, `trend`, `report`). The work is in the `railrough-store` crate.

pub mod ingest;
pub mod plan;
pub mod report;
pub mod trend;

use crate::commands::finite_f64;
use anyhow::Context as _;
use railrough_store::{analysis::LineData, Alignment, Store, DEFAULT_STORE};
use std::path::{Path, PathBuf};

/// Options every query command takes: the store and the line.
#[derive(Debug, clap::Args)]
pub struct StoreArgs {
    /// The results store (a Parquet dataset folder).
    #[arg(long, value_name = "DIR", default_value = DEFAULT_STORE)]
    pub store: PathBuf,

    /// The line to ask about.
    #[arg(long, value_name = "LINE")]
    pub line: String,
}

impl StoreArgs {
    /// The line's runs, organised; an error naming the lines there are when it has none.
    pub fn load(&self) -> anyhow::Result<LineData> {
        Ok(Store::new(&self.store).load_line(&self.line)?)
    }
}

/// The grinding plan's options (shared by `plan` and `report`).
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Shortest band judged, m (nominal centre wavelength).
    #[arg(long, value_name = "M", default_value = "0.00315", value_parser = crate::commands::positive_f64)]
    pub min_wavelength: f64,

    /// Longest band judged, m (nominal centre wavelength).
    #[arg(long, value_name = "M", default_value = "0.4", value_parser = crate::commands::positive_f64)]
    pub max_wavelength: f64,

    /// A section is in the plan when a band of the latest runs exceeds the limit by more
    /// than this, dB. The default, 3 dB, stays above the scatter of a 62 m section's band
    /// levels about a rail that sits at the limit.
    #[arg(long, value_name = "DB", default_value = "3", value_parser = finite_f64,
          allow_negative_numbers = true)]
    pub threshold_db: f64,

    /// A limit curve replacing ISO 3095:2013: CSV with columns wavelength_m (nominal band
    /// centre, m) and level_db (dB re 1 um); bands it does not list are not judged.
    #[arg(long, value_name = "CURVE.CSV")]
    pub limit_curve: Option<PathBuf>,
}

impl PlanArgs {
    pub fn settings(&self) -> anyhow::Result<railrough_store::PlanSettings> {
        let curve = match &self.limit_curve {
            Some(p) => Some(
                railrough_store::read_limit_curve(p)
                    .with_context(|| format!("cannot read --limit-curve {}", p.display()))?,
            ),
            None => None,
        };
        let s = railrough_store::PlanSettings {
            min_wavelength_m: self.min_wavelength,
            max_wavelength_m: self.max_wavelength,
            threshold_db: self.threshold_db,
            curve,
        };
        s.validate()?;
        Ok(s)
    }

    /// The limit judged against: "ISO 3095:2013" or the --limit-curve file.
    pub fn limit_name(&self) -> String {
        self.limit_curve
            .as_ref()
            .map_or("ISO 3095:2013".into(), |p| p.display().to_string())
    }
}

/// Reads the line's centreline (--alignment, a GeoJSON LineString) whose first point is at
/// `chainage_start_m` (else its property chainage_start_m, else 0 m).
pub fn read_alignment(path: &Path, chainage_start_m: Option<f64>) -> anyhow::Result<Alignment> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read --alignment {}", path.display()))?;
    Alignment::from_geojson(&text, chainage_start_m)
        .with_context(|| format!("--alignment {}", path.display()))
}
