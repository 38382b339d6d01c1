//! The network roughness map: runs placed on line chainage, derived on a fixed section grid,
//! kept in an Apache Parquet store, and the questions an infrastructure engineer asks of it
//! (latest level and trend per section and band, a grinding plan) with a self-contained
//! HTML report.
//!
//! - [`chainage`]: chainage from a column, from positions with a start and direction, or
//!   from lat/lon on a GeoJSON alignment; the section grid.
//! - [`run`]: reading a recording onto the line and deriving it on the grid (with
//!   `railrough-derive`).
//! - [`store`]: the Hive-partitioned Parquet dataset, atomic and idempotent writes.
//! - [`analysis`]: trends (least-squares dB per year with its standard error) and the
//!   grinding plan.
//! - [`html`]: the report.
//! - [`ingest`]: one run from recording to store ([`ingest()`]), with its summary.
//! - [`summary`]: the plan and trend reports (JSON and text) and their inputs.

pub mod analysis;
pub mod chainage;
pub mod error;
pub mod html;
pub mod ingest;
pub mod run;
pub mod store;
pub mod summary;

pub use analysis::{plan, trend, PlanSettings, Stretch, TrendBand, TrendSection};
pub use chainage::{Alignment, ChainageSource, Direction, SectionGrid};
pub use error::StoreError;
pub use ingest::{ingest, IngestReport, IngestSettings, SkippedRange};
pub use run::{derive_on_grid, place_recording, GridDerivation, PlacedRun, Placement};
pub use store::{Row, Store, DEFAULT_STORE};
pub use summary::{read_limit_curve, PlanReport, TrendReport};

/// What identifies and describes a run besides its samples.
#[derive(Debug, Clone, Default)]
pub struct RunMeta {
    pub run_id: String,
    pub line: String,
    /// YYYY-MM-DD.
    pub date: String,
    /// HH:MM[:SS], optional.
    pub time: Option<String>,
    pub track: Option<String>,
    pub vehicle: Option<String>,
    pub channel: Option<String>,
    /// The recording file.
    pub recording: String,
}

/// A section is flagged "speed_varies" when its segment speeds spread by more than this
/// fraction of the mean: the bands' short-wavelength end then moves within the section.
const SPEED_SPREAD_FLAG: f64 = 0.1;

/// The store's rows for a derived run: one per section x band.
pub fn rows_for_run(
    meta: &RunMeta,
    placed: &PlacedRun,
    derived: &GridDerivation,
    section_length_m: f64,
) -> Result<Vec<Row>, StoreError> {
    let ts = store::parse_timestamp(&meta.date, meta.time.as_deref())?;
    let ingested = store::now_unix_s();
    let source = placed.source.describe();
    let mut rows = Vec::new();
    for g in &derived.sections {
        let r = &g.result;
        let mut flags = Vec::new();
        if !r.segments_excluded.is_empty() {
            flags.push("segments_excluded");
        }
        if r.speed_mps > 0.0
            && (r.speed_max_mps - r.speed_min_mps) / r.speed_mps > SPEED_SPREAD_FLAG
        {
            flags.push("speed_varies");
        }
        debug_assert!((g.end_m - g.start_m - section_length_m).abs() < 1e-6);
        for b in &r.bands {
            rows.push(Row {
                run_id: meta.run_id.clone(),
                line: meta.line.clone(),
                date: meta.date.clone(),
                run_time: meta.time.clone().unwrap_or_default(),
                run_timestamp_s: ts,
                direction: placed.direction.name().into(),
                track: meta.track.clone().unwrap_or_default(),
                vehicle: meta.vehicle.clone().unwrap_or_default(),
                channel: meta.channel.clone().unwrap_or_default(),
                recording: meta.recording.clone(),
                chainage_source: source.clone(),
                ingested_unix_s: ingested,
                section: g.index,
                start_m: g.start_m,
                end_m: g.end_m,
                speed_mps: r.speed_mps,
                speed_min_mps: r.speed_min_mps,
                speed_max_mps: r.speed_max_mps,
                segments_used: r.segments_used as i64,
                excluded_length_m: r.excluded_length_m,
                foundation_stiffness: r.foundation_stiffness,
                foundation_damping: r.foundation_damping,
                track_source: r.track_source.clone(),
                flags: flags.join(","),
                wavelength_m: b.wavelength_m,
                level_db: b.level_db,
                limit_db: b.limit_db,
                exceedance_db: b.exceedance_db,
                exceeds_limit: b.exceedance_db.is_some_and(|e| e > 0.0),
            });
        }
    }
    if rows.is_empty() {
        return Err(StoreError::Invalid(
            "the run derived no section on the line's grid".into(),
        ));
    }
    Ok(rows)
}
