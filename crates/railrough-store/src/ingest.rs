//! Ingesting a run: a recording placed on the line, derived on the line's section grid and
//! written to the store, with a summary of what was stored.

use crate::chainage::SectionGrid;
use crate::run::{derive_on_grid, place_recording, Placement};
use crate::store::{parse_timestamp, Store};
use crate::{rows_for_run, RunMeta, StoreError};
use railrough_derive::DeriveSettings;
use serde::Serialize;
use std::path::Path;

/// How a run is placed, derived and described.
#[derive(Debug, Clone)]
pub struct IngestSettings {
    /// How the samples get their chainage.
    pub placement: Placement,
    /// The derivation (its segment settings fix the section length of the grid).
    pub derive: DeriveSettings,
    /// Chainage of a section boundary of the line's grid, m.
    pub grid_origin_m: f64,
    /// The run's identity and description.
    pub meta: RunMeta,
}

/// What an ingest stored: the JSON document of `railrough ingest --json`.
#[derive(Debug, Clone, Serialize)]
pub struct IngestReport {
    pub run_id: String,
    pub line: String,
    /// YYYY-MM-DD.
    pub date: String,
    /// The Parquet file written.
    pub file: String,
    /// "increasing" or "decreasing" chainage.
    pub direction: &'static str,
    /// Where the chainage came from.
    pub chainage_source: String,
    /// Chainage covered by derived sections, m.
    pub start_m: f64,
    pub end_m: f64,
    /// Sections derived.
    pub sections: usize,
    /// Rows written (sections x bands).
    pub rows: usize,
    /// Grid sections the run covered but could not derive.
    pub skipped: Vec<SkippedRange>,
    /// Faults found in the recording.
    pub faults: usize,
    /// Whether the run replaced a stored copy.
    pub replaced: bool,
}

/// A stretch of chainage not derived, with the reason.
#[derive(Debug, Clone, Serialize)]
pub struct SkippedRange {
    /// Chainage, m.
    pub start_m: f64,
    pub end_m: f64,
    pub reason: String,
}

/// Places the recording at `recording` on the line, derives it on the line's grid with
/// `model` and writes it to `store`, replacing a stored run of the same id. `progress`
/// receives a line when the run is placed (before the derivation) and when it is stored.
///
/// # Errors
/// A bad date or time, an empty run id or line, a recording that cannot be read, placed
/// or derived, or a store that cannot be written.
pub fn ingest(
    store: &Store,
    recording: &Path,
    model: railrough_dynamics::Model,
    settings: &IngestSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<IngestReport, StoreError> {
    let meta = &settings.meta;
    // Check the metadata before the (long) derivation.
    parse_timestamp(&meta.date, meta.time.as_deref())?;
    if meta.run_id.trim().is_empty() || meta.line.trim().is_empty() {
        return Err(StoreError::Invalid(
            "the `run_id` option and the `line` option must not be empty".into(),
        ));
    }
    let in_context = |e: StoreError| StoreError::Context {
        what: format!("cannot ingest {}", recording.display()),
        source: Box::new(e),
    };
    let placed = place_recording(recording, &settings.placement).map_err(in_context)?;
    let (c_first, c_last) = (
        placed.chainage_m[0],
        placed.chainage_m[placed.chainage_m.len() - 1],
    );
    progress(&format!(
        "placed {} samples at {} Hz from chainage {:.2} m to {:.2} m ({})",
        placed.time_s.len(),
        placed.sample_rate_hz,
        c_first,
        c_last,
        placed.source.describe()
    ));
    let grid = SectionGrid {
        origin_m: settings.grid_origin_m,
        length_m: settings.derive.section_length_m(),
    };
    let derived = derive_on_grid(&placed, model, &settings.derive, &grid).map_err(in_context)?;
    let rows = rows_for_run(meta, &placed, &derived, grid.length_m)?;
    let replaced = store
        .read_line(&meta.line)
        .map(|r| r.iter().any(|x| x.run_id == meta.run_id))
        .unwrap_or(false);
    let file = store.write_run(&rows)?;
    progress(&format!(
        "{} run {}: {} section(s), {} row(s) in {}",
        if replaced { "replaced" } else { "stored" },
        meta.run_id,
        derived.sections.len(),
        rows.len(),
        file.display()
    ));
    Ok(IngestReport {
        run_id: meta.run_id.clone(),
        line: meta.line.clone(),
        date: meta.date.clone(),
        file: file.display().to_string(),
        direction: placed.direction.name(),
        chainage_source: placed.source.describe(),
        start_m: derived.sections.first().map_or(f64::NAN, |s| s.start_m),
        end_m: derived.sections.last().map_or(f64::NAN, |s| s.end_m),
        sections: derived.sections.len(),
        rows: rows.len(),
        skipped: derived
            .skipped
            .iter()
            .map(|(a, b, r)| SkippedRange {
                start_m: *a,
                end_m: *b,
                reason: r.clone(),
            })
            .collect(),
        faults: derived.faults,
        replaced,
    })
}
