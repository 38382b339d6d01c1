//! A run: a recording placed on the line's chainage and derived on the line's section grid.

use crate::chainage::{
    chainage_from_alignment, chainage_from_position, direction_of, Alignment, ChainageSource,
    Direction, SectionGrid,
};
use crate::error::StoreError;
use railrough_derive::{
    derive_recording, BadRange, DeriveSettings, Samples, SectionResult, TrackSource,
};
use railrough_io::{read_recording, scan_faults, FaultKind, ReadOptions, Recording};
use std::path::Path;

/// How to place a recording on the line when it has no `chainage_m` column.
#[derive(Debug, Clone, Default)]
pub struct Placement {
    /// Chainage of the first sample, m (with `position_m` or speed).
    pub chainage_start_m: Option<f64>,
    /// Direction of travel (with `chainage_start_m`; default increasing).
    pub direction: Option<Direction>,
    /// The line's centreline, for `lat`/`lon` columns.
    pub alignment: Option<Alignment>,
    /// Constant speed, m/s, for a recording with neither positions nor speeds.
    pub speed_mps: Option<f64>,
}

/// A recording with the chainage of every sample.
#[derive(Debug, Clone)]
pub struct PlacedRun {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Axle-box acceleration, m/s^2.
    pub accel_mps2: Vec<f64>,
    /// Chainage of each sample, m (non-monotone only inside faults).
    pub chainage_m: Vec<f64>,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Direction of travel.
    pub direction: Direction,
    /// Where the chainages came from.
    pub source: ChainageSource,
}

/// Extra columns of a CSV recording by name (NaN for empty cells); `None` for an absent
/// column. Rows align with [`read_recording`]'s (one entry per data row).
fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Option<Vec<f64>>>, StoreError> {
    let what = || format!("cannot read {}", path.display());
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| StoreError::Invalid(format!("{}: {e}", what())))?;
    let headers = rdr
        .headers()
        .map_err(|e| StoreError::Invalid(format!("{}: {e}", what())))?
        .clone();
    let idx: Vec<Option<usize>> = names
        .iter()
        .map(|n| headers.iter().position(|h| h == *n))
        .collect();
    let mut out: Vec<Option<Vec<f64>>> = idx.iter().map(|i| i.map(|_| Vec::new())).collect();
    if idx.iter().all(Option::is_none) {
        return Ok(out);
    }
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| StoreError::Invalid(format!("{}: {e}", what())))?;
        for (k, i) in idx.iter().enumerate() {
            if let (Some(i), Some(col)) = (i, out[k].as_mut()) {
                let cell = rec.get(*i).unwrap_or("");
                let v = if cell.is_empty() {
                    f64::NAN
                } else {
                    cell.parse::<f64>().map_err(|_| {
                        StoreError::Invalid(format!(
                            "{}: data row {}: {} '{cell}' is not a number",
                            what(),
                            row + 1,
                            names[k]
                        ))
                    })?
                };
                col.push(v);
            }
        }
    }
    Ok(out)
}

/// Whether the CSV header of `path` names `column`.
fn has_column(path: &Path, column: &str) -> Result<bool, StoreError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| StoreError::Invalid(format!("cannot read {}: {e}", path.display())))?;
    let h = rdr
        .headers()
        .map_err(|e| StoreError::Invalid(format!("cannot read {}: {e}", path.display())))?;
    Ok(h.iter().any(|x| x == column))
}

/// Reads a CSV recording and places every sample on the line's chainage: the `chainage_m`
/// column when present; else `lat`/`lon` on `placement.alignment` when both are given;
/// else `position_m` (or integrated `speed_mps`, or the constant `speed` option) from
/// `placement.chainage_start_m` in `placement.direction`.
pub fn place_recording(path: &Path, placement: &Placement) -> Result<PlacedRun, StoreError> {
    let has_pos = has_column(path, "position_m")? || has_column(path, "speed_mps")?;
    let extra = read_columns(path, &["chainage_m", "lat", "lon"])?;
    let (chain_col, lat, lon) = (&extra[0], &extra[1], &extra[2]);
    let mut opts = match placement.speed_mps {
        Some(v) => ReadOptions::with_speed(v),
        None => ReadOptions::default(),
    };
    let placeholder = !has_pos && placement.speed_mps.is_none();
    if placeholder {
        if chain_col.is_none() && !(lat.is_some() && lon.is_some() && placement.alignment.is_some())
        {
            return Err(StoreError::Invalid(format!(
                "{} has no chainage_m, position_m or speed_mps column (nor lat/lon with \
                 the `alignment` option); give the `speed` option for a constant speed",
                path.display()
            )));
        }
        // Positions are replaced by chainages below; the reader needs some to load.
        opts.constant_speed = Some(1.0);
    }
    let rec = read_recording(path, &opts)?;
    let n = rec.len();
    let (chainage_m, source, direction) = if let Some(c) = chain_col {
        if let Some(i) = c.iter().position(|x| !x.is_finite()) {
            return Err(StoreError::Invalid(format!(
                "{}: chainage_m in data row {} is empty or not finite",
                path.display(),
                i + 1
            )));
        }
        let d = direction_of(c);
        (c.clone(), ChainageSource::Column, d)
    } else if let (Some(la), Some(lo), Some(al)) = (lat, lon, &placement.alignment) {
        let pos = (!placeholder).then_some(rec.position_m.as_slice());
        chainage_from_alignment(al, la, lo, pos)?
    } else {
        let start = placement.chainage_start_m.ok_or_else(|| {
            StoreError::Invalid(format!(
                "{} has no chainage_m column: give the `chainage_start` option (and the \
                 `direction` option), or lat/lon columns with the `alignment` option",
                path.display()
            ))
        })?;
        let d = placement.direction.unwrap_or(Direction::Increasing);
        (
            chainage_from_position(&rec.position_m, start, d),
            ChainageSource::Position {
                chainage_start_m: start,
                direction: d,
            },
            d,
        )
    };
    debug_assert_eq!(chainage_m.len(), n);
    Ok(PlacedRun {
        time_s: rec.time_s,
        accel_mps2: rec.accel_mps2,
        chainage_m,
        sample_rate_hz: rec.sample_rate_hz,
        direction,
        source,
    })
}

/// A derived section on the line's grid.
#[derive(Debug, Clone)]
pub struct GridSection {
    /// Grid index: the section spans `grid.boundary_m(index)` to `grid.boundary_m(index + 1)`.
    pub index: i64,
    /// Chainage of the section's ends, m (start < end whatever the direction).
    pub start_m: f64,
    pub end_m: f64,
    /// The derived spectrum (its own `start_m`/`end_m` are in the derivation's travel
    /// coordinate).
    pub result: SectionResult,
}

/// What deriving a placed run gave.
#[derive(Debug, Clone)]
pub struct GridDerivation {
    pub sections: Vec<GridSection>,
    /// Grid sections the run covered but could not derive, with the reason, as chainage
    /// (start, end, reason).
    pub skipped: Vec<(f64, f64, String)>,
    /// Faults found in the recording.
    pub faults: usize,
}

/// Derives a placed run on the line's section grid.
///
/// The derivation runs in the travel coordinate `q = s * chainage` (s = +1 increasing, -1
/// decreasing), in which positions grow; the grid boundaries `origin + k L` are
/// `s * origin - k' L` there, again a grid of spacing L, so the first section starts at the
/// first boundary the run reaches and every section is a grid section. A band level does not
/// depend on the direction the rail is read in (the periodogram of a reversed segment is
/// the same), so runs in both directions fill the same sections comparably.
pub fn derive_on_grid(
    run: &PlacedRun,
    model: railrough_dynamics::Model,
    settings: &DeriveSettings,
    grid: &SectionGrid,
) -> Result<GridDerivation, StoreError> {
    let section_m = settings.section_length_m();
    if (section_m - grid.length_m).abs() > 1e-9 * grid.length_m.max(1.0) {
        return Err(StoreError::Invalid(format!(
            "the derive settings make {section_m} m sections but the grid has {} m",
            grid.length_m
        )));
    }
    let s = run.direction.sign();
    let mut q: Vec<f64> = run.chainage_m.iter().map(|c| s * c).collect();
    // Samples that go back are held at the furthest point reached (they are scanned as
    // reversing faults and excluded), as the recording loaders do.
    let mut furthest = f64::NEG_INFINITY;
    for x in q.iter_mut() {
        if *x < furthest {
            *x = furthest;
        } else {
            furthest = *x;
        }
    }
    let rec = Recording {
        time_s: run.time_s.clone(),
        accel_mps2: run.accel_mps2.clone(),
        position_m: q,
        sample_rate_hz: run.sample_rate_hz,
        position_source: railrough_io::PositionSource::Column,
        speed_mps: None,
        faults: Vec::new(),
        channel_labels: vec![railrough_io::columns::ACCEL.to_string()],
        extra_channels: Vec::new(),
        extra_faults: Vec::new(),
    };
    let faults = scan_faults(&rec)?;
    let bad: Vec<BadRange> = faults
        .iter()
        .map(|f| BadRange {
            // A gap's two neighbouring samples are kept but no segment may span the gap.
            range: match f.kind {
                FaultKind::Gap => f.start_index..(f.end_index.max(f.start_index + 2)),
                _ => f.start_index..f.end_index,
            },
            reason: format!("{}: {}", f.kind.name(), f.detail),
        })
        .collect();
    let q_grid = SectionGrid {
        origin_m: s * grid.origin_m,
        length_m: grid.length_m,
    };
    let q0 = rec.position_m[0];
    let start_q = q_grid.boundary_m(q_grid.first_boundary_at_or_after(q0));
    let samples = Samples {
        time_s: &rec.time_s,
        accel_mps2: &rec.accel_mps2,
        position_m: &rec.position_m,
        sample_rate_hz: rec.sample_rate_hz,
    };
    let d = derive_recording(
        &samples,
        &bad,
        &TrackSource::Fixed(model),
        settings,
        Some(start_q),
        &|_, _| {},
    )?;
    let to_chainage = |qa: f64, qb: f64| -> (f64, f64) {
        let (a, b) = (s * qa, s * qb);
        // Snap to the grid: the planner's ends are start + k L, exact up to rounding.
        let (a, b) = (a.min(b), a.max(b));
        (
            grid.boundary_m(grid.nearest_boundary(a)),
            grid.boundary_m(grid.nearest_boundary(b)),
        )
    };
    let mut sections: Vec<GridSection> = d
        .sections
        .into_iter()
        .map(|r| {
            let (a, b) = to_chainage(r.start_m, r.end_m);
            GridSection {
                index: grid.nearest_boundary(a),
                start_m: a,
                end_m: b,
                result: r,
            }
        })
        .collect();
    sections.sort_by_key(|g| g.index);
    let skipped = d
        .skipped
        .iter()
        .map(|k| {
            let (a, b) = (s * k.start_m, s * k.end_m);
            (a.min(b), a.max(b), k.reason.to_string())
        })
        .collect();
    Ok(GridDerivation {
        sections,
        skipped,
        faults: faults.len(),
    })
}
