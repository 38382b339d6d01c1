//! Questions answered from a line's rows: trends and the grinding plan.

use crate::error::StoreError;
use crate::store::Row;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// Seconds in a Julian year (365.25 days): the unit of the trend's slope.
const SECONDS_PER_YEAR: f64 = 365.25 * 86_400.0;

/// Two runs within this many seconds of each other count as equally recent (a run's time
/// is given to the second at best).
const SAME_TIME_S: f64 = 1.0;

/// Key of a band: its nominal centre wavelength in micrometres (nominal wavelengths are
/// printed to at most three significant figures down to 0.8 mm, so the micrometre is exact).
pub fn band_key(wavelength_m: f64) -> i64 {
    (wavelength_m * 1e6).round() as i64
}

/// A run as the analysis sees it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunInfo {
    pub run_id: String,
    pub date: String,
    pub run_time: String,
    pub run_timestamp_s: f64,
    pub direction: String,
    pub track: String,
    pub vehicle: String,
    pub channel: String,
    pub recording: String,
    pub chainage_source: String,
}

/// One run's value in one section and band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obs {
    /// Index into [`LineData::runs`].
    pub run: usize,
    pub level_db: f64,
    pub limit_db: Option<f64>,
}

/// A line's rows organised by section and band.
#[derive(Debug, Clone)]
pub struct LineData {
    /// Runs by time (then id).
    pub runs: Vec<RunInfo>,
    /// Section index -> (start_m, end_m).
    pub sections: BTreeMap<i64, (f64, f64)>,
    /// (section, band key) -> observations, by run time.
    pub obs: BTreeMap<(i64, i64), Vec<Obs>>,
    /// Band key -> nominal wavelength, m.
    pub bands: BTreeMap<i64, f64>,
}

impl LineData {
    /// Organises a line's rows (as [`crate::Store::read_line`] returns them).
    pub fn new(rows: &[Row]) -> Result<LineData, StoreError> {
        if rows.is_empty() {
            return Err(StoreError::Invalid(
                "the line has no runs in the store".into(),
            ));
        }
        let mut runs: Vec<RunInfo> = Vec::new();
        let mut run_index: BTreeMap<String, usize> = BTreeMap::new();
        let mut ordered: Vec<&Row> = rows.iter().collect();
        ordered.sort_by(|a, b| {
            a.run_timestamp_s
                .total_cmp(&b.run_timestamp_s)
                .then_with(|| a.run_id.cmp(&b.run_id))
        });
        let mut sections = BTreeMap::new();
        let mut obs: BTreeMap<(i64, i64), Vec<Obs>> = BTreeMap::new();
        let mut bands = BTreeMap::new();
        let mut lengths: BTreeSet<i64> = BTreeSet::new();
        for r in ordered {
            let run = *run_index.entry(r.run_id.clone()).or_insert_with(|| {
                runs.push(RunInfo {
                    run_id: r.run_id.clone(),
                    date: r.date.clone(),
                    run_time: r.run_time.clone(),
                    run_timestamp_s: r.run_timestamp_s,
                    direction: r.direction.clone(),
                    track: r.track.clone(),
                    vehicle: r.vehicle.clone(),
                    channel: r.channel.clone(),
                    recording: r.recording.clone(),
                    chainage_source: r.chainage_source.clone(),
                });
                runs.len() - 1
            });
            sections.insert(r.section, (r.start_m, r.end_m));
            // Section lengths to the millimetre: one grid per line.
            lengths.insert(((r.end_m - r.start_m) * 1e3).round() as i64);
            let k = band_key(r.wavelength_m);
            bands.insert(k, r.wavelength_m);
            obs.entry((r.section, k)).or_default().push(Obs {
                run,
                level_db: r.level_db,
                limit_db: r.limit_db,
            });
        }
        if lengths.len() > 1 {
            return Err(StoreError::Invalid(format!(
                "the line's runs use different section lengths ({} mm); ingest them with the \
                 same section settings: the `segment_length` option, the `segments` option and \
                 the `overlap` option",
                lengths
                    .iter()
                    .map(|l| l.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        Ok(LineData {
            runs,
            sections,
            obs,
            bands,
        })
    }

    /// Runs that cover `section`, by time.
    pub fn runs_in(&self, section: i64) -> Vec<usize> {
        let mut s: BTreeSet<usize> = BTreeSet::new();
        for ((sec, _), v) in self.obs.range((section, i64::MIN)..=(section, i64::MAX)) {
            debug_assert_eq!(*sec, section);
            s.extend(v.iter().map(|o| o.run));
        }
        s.into_iter().collect()
    }

    /// The most recent runs covering `section` (all those within [`SAME_TIME_S`] of the
    /// latest).
    pub fn latest_runs_in(&self, section: i64) -> Vec<usize> {
        let all = self.runs_in(section);
        let t = all
            .iter()
            .map(|&r| self.runs[r].run_timestamp_s)
            .fold(f64::NEG_INFINITY, f64::max);
        all.into_iter()
            .filter(|&r| self.runs[r].run_timestamp_s >= t - SAME_TIME_S)
            .collect()
    }
}

/// Ordinary least-squares straight line y = a + b x: (b, standard error of b). The slope
/// is None when the x do not vary; its standard error needs at least 3 points (n - 2
/// degrees of freedom for the residual variance).
pub fn least_squares_slope(x: &[f64], y: &[f64]) -> (Option<f64>, Option<f64>) {
    let n = x.len();
    if n < 2 {
        return (None, None);
    }
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return (None, None);
    }
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let b = sxy / sxx;
    if n < 3 {
        return (Some(b), None);
    }
    let a = my - b * mx;
    let ssr: f64 = x.iter().zip(y).map(|(u, v)| (v - a - b * u).powi(2)).sum();
    (Some(b), Some((ssr / (n as f64 - 2.0) / sxx).sqrt()))
}

/// Latest level and trend of one band in one section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrendBand {
    /// Nominal centre wavelength, m.
    pub wavelength_m: f64,
    /// Level in the latest run(s) (mean when several are equally recent), dB re 1 um.
    pub latest_level_db: f64,
    /// ISO 3095:2013 limit, dB re 1 um (None outside its range).
    pub limit_db: Option<f64>,
    /// latest_level_db - limit_db, dB.
    pub latest_exceedance_db: Option<f64>,
    /// Date of the latest run(s).
    pub latest_date: String,
    /// Least-squares slope of level on run time over all runs, dB per year (None with
    /// fewer than two distinct run times).
    pub slope_db_per_year: Option<f64>,
    /// Standard error of the slope, dB per year (None with fewer than 3 runs).
    pub slope_std_error_db_per_year: Option<f64>,
    /// Runs the trend uses.
    pub runs: usize,
    /// Date of the first run.
    pub first_date: String,
}

/// Latest levels and trends of one section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrendSection {
    /// Grid index.
    pub section: i64,
    /// Chainage, m.
    pub start_m: f64,
    pub end_m: f64,
    /// Runs covering the section.
    pub runs: usize,
    /// Bands, long to short wavelength.
    pub bands: Vec<TrendBand>,
}

/// Latest level and trend per section and band from all runs of a line.
pub fn trend(data: &LineData) -> Vec<TrendSection> {
    let mut out = Vec::new();
    for (&sec, &(start_m, end_m)) in &data.sections {
        let latest = data.latest_runs_in(sec);
        let mut bands = Vec::new();
        for (&k, &w) in data.bands.iter().rev() {
            let Some(v) = data.obs.get(&(sec, k)) else {
                continue;
            };
            let x: Vec<f64> = v
                .iter()
                .map(|o| data.runs[o.run].run_timestamp_s / SECONDS_PER_YEAR)
                .collect();
            let y: Vec<f64> = v.iter().map(|o| o.level_db).collect();
            let lat: Vec<&Obs> = v.iter().filter(|o| latest.contains(&o.run)).collect();
            // A band the latest run did not resolve (a faster run's short end) has no latest
            // level: the most recent runs that did resolve it stand in.
            let lat: Vec<&Obs> = if lat.is_empty() {
                let t = v
                    .iter()
                    .map(|o| data.runs[o.run].run_timestamp_s)
                    .fold(f64::NEG_INFINITY, f64::max);
                v.iter()
                    .filter(|o| data.runs[o.run].run_timestamp_s >= t - SAME_TIME_S)
                    .collect()
            } else {
                lat
            };
            let level = lat.iter().map(|o| o.level_db).sum::<f64>() / lat.len() as f64;
            let limit = lat.iter().find_map(|o| o.limit_db);
            let (slope, se) = least_squares_slope(&x, &y);
            bands.push(TrendBand {
                wavelength_m: w,
                latest_level_db: level,
                limit_db: limit,
                latest_exceedance_db: limit.map(|l| level - l),
                latest_date: data.runs[lat[0].run].date.clone(),
                slope_db_per_year: slope,
                slope_std_error_db_per_year: se,
                runs: v.len(),
                first_date: data.runs[v[0].run].date.clone(),
            });
        }
        out.push(TrendSection {
            section: sec,
            start_m,
            end_m,
            runs: data.runs_in(sec).len(),
            bands,
        });
    }
    out
}

/// What the grinding plan looks for.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanSettings {
    /// Band range, m (nominal centre wavelengths, inclusive).
    pub min_wavelength_m: f64,
    pub max_wavelength_m: f64,
    /// A section needs a band more than this far above the limit, dB.
    pub threshold_db: f64,
    /// A limit curve replacing ISO 3095:2013: (nominal wavelength m, level dB re 1 um);
    /// bands it does not list are not judged.
    #[serde(skip)]
    pub curve: Option<Vec<(f64, f64)>>,
}

impl PlanSettings {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), StoreError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(self.min_wavelength_m) && ok(self.max_wavelength_m)) {
            return Err(StoreError::Invalid(
                "the wavelength range must be finite and > 0 m".into(),
            ));
        }
        if self.min_wavelength_m > self.max_wavelength_m {
            return Err(StoreError::Invalid(format!(
                "the `min_wavelength` option ({} m) is above the `max_wavelength` option ({} m)",
                self.min_wavelength_m, self.max_wavelength_m
            )));
        }
        if !self.threshold_db.is_finite() {
            return Err(StoreError::Invalid(
                "the `threshold_db` option must be finite".into(),
            ));
        }
        Ok(())
    }

    fn in_range(&self, w: f64) -> bool {
        // Nominal wavelengths are rounded (0.0315 for 10^-1.5): half a percent of slack.
        w >= self.min_wavelength_m * (1.0 - 5e-3) && w <= self.max_wavelength_m * (1.0 + 5e-3)
    }

    fn limit_for(&self, w: f64, stored: Option<f64>) -> Option<f64> {
        match &self.curve {
            Some(c) => c
                .iter()
                .find(|(cw, _)| band_key(*cw) == band_key(w))
                .map(|(_, l)| *l),
            None => stored,
        }
    }
}

/// A stretch for the grinding train.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stretch {
    /// Chainage, m.
    pub start_m: f64,
    pub end_m: f64,
    pub length_m: f64,
    /// Grid indices of the first and last section.
    pub first_section: i64,
    pub last_section: i64,
    pub sections: usize,
    /// The band and section of the largest exceedance in the latest runs.
    pub worst_wavelength_m: f64,
    pub worst_exceedance_db: f64,
    pub worst_section_start_m: f64,
    /// Ranking score: worst exceedance x length, dB m.
    pub score_db_m: f64,
    /// Bands in the range above the threshold in some section of the stretch, m.
    pub bands_exceeding_m: Vec<f64>,
    /// Latest runs covering the stretch, and how many of them on their own exceed the
    /// threshold in it.
    pub latest_runs: usize,
    pub runs_agree: usize,
    /// All runs covering the stretch, and how many of them exceed the threshold in it.
    pub runs_total: usize,
    pub runs_agree_total: usize,
    /// Date of the latest run in the stretch.
    pub latest_date: String,
}

/// A section's state for the plan: worst wavelength m, its exceedance dB, and per run
/// whether it exceeds the threshold.
type SectionState = (f64, f64, Vec<(usize, bool)>);

/// Per section: the worst band exceedance of the latest runs (mean over them) in the plan's
/// range: (wavelength m, exceedance dB) and per run whether it exceeds the threshold.
fn section_state(data: &LineData, sec: i64, s: &PlanSettings) -> Option<SectionState> {
    let latest = data.latest_runs_in(sec);
    let mut worst: Option<(f64, f64)> = None;
    let mut per_run: BTreeMap<usize, f64> = BTreeMap::new();
    for (&k, &w) in &data.bands {
        if !s.in_range(w) {
            continue;
        }
        let Some(v) = data.obs.get(&(sec, k)) else {
            continue;
        };
        let mut sum = 0.0;
        let mut n = 0usize;
        for o in v {
            let Some(l) = s.limit_for(w, o.limit_db) else {
                continue;
            };
            let e = o.level_db - l;
            let m = per_run.entry(o.run).or_insert(f64::NEG_INFINITY);
            *m = m.max(e);
            if latest.contains(&o.run) {
                sum += e;
                n += 1;
            }
        }
        if n > 0 {
            let e = sum / n as f64;
            if worst.is_none_or(|(_, we)| e > we) {
                worst = Some((w, e));
            }
        }
    }
    let flags = per_run
        .into_iter()
        .map(|(r, e)| (r, e > s.threshold_db))
        .collect();
    worst.map(|(w, e)| (w, e, flags))
}

/// The grinding plan: contiguous stretches of sections whose latest runs exceed the limit
/// by more than the threshold in some band of the range, ranked by worst exceedance x length
/// (largest first).
pub fn plan(data: &LineData, s: &PlanSettings) -> Result<Vec<Stretch>, StoreError> {
    s.validate()?;
    struct Flagged {
        sec: i64,
        start: f64,
        end: f64,
        w: f64,
        e: f64,
        runs: Vec<(usize, bool)>,
    }
    let mut flagged: Vec<Flagged> = Vec::new();
    for (&sec, &(start, end)) in &data.sections {
        if let Some((w, e, runs)) = section_state(data, sec, s) {
            if e > s.threshold_db {
                flagged.push(Flagged {
                    sec,
                    start,
                    end,
                    w,
                    e,
                    runs,
                });
            }
        }
    }
    let mut groups: Vec<Vec<Flagged>> = Vec::new();
    for f in flagged {
        match groups.last_mut() {
            Some(g) if g.last().is_some_and(|l| l.sec + 1 == f.sec) => g.push(f),
            _ => groups.push(vec![f]),
        }
    }
    let mut out = Vec::new();
    for g in groups {
        let worst = g
            .iter()
            .max_by(|a, b| a.e.total_cmp(&b.e))
            .ok_or_else(|| StoreError::Invalid("empty stretch".into()))?;
        let (start_m, end_m) = (g[0].start, g[g.len() - 1].end);
        let mut latest: BTreeSet<usize> = BTreeSet::new();
        let mut all: BTreeMap<usize, bool> = BTreeMap::new();
        for f in &g {
            latest.extend(data.latest_runs_in(f.sec));
            for &(r, ex) in &f.runs {
                let e = all.entry(r).or_insert(false);
                *e |= ex;
            }
        }
        let runs_agree = latest.iter().filter(|r| all.get(r) == Some(&true)).count();
        let mut bands: BTreeSet<i64> = BTreeSet::new();
        for f in &g {
            for (&k, &w) in &data.bands {
                if !s.in_range(w) {
                    continue;
                }
                let Some(v) = data.obs.get(&(f.sec, k)) else {
                    continue;
                };
                let lat = data.latest_runs_in(f.sec);
                let es: Vec<f64> = v
                    .iter()
                    .filter(|o| lat.contains(&o.run))
                    .filter_map(|o| s.limit_for(w, o.limit_db).map(|l| o.level_db - l))
                    .collect();
                if !es.is_empty() && es.iter().sum::<f64>() / es.len() as f64 > s.threshold_db {
                    bands.insert(k);
                }
            }
        }
        let latest_date = latest
            .iter()
            .map(|&r| data.runs[r].date.clone())
            .max()
            .unwrap_or_default();
        out.push(Stretch {
            start_m,
            end_m,
            length_m: end_m - start_m,
            first_section: g[0].sec,
            last_section: g[g.len() - 1].sec,
            sections: g.len(),
            worst_wavelength_m: worst.w,
            worst_exceedance_db: worst.e,
            worst_section_start_m: worst.start,
            score_db_m: worst.e * (end_m - start_m),
            bands_exceeding_m: bands.iter().rev().map(|k| data.bands[k]).collect(),
            latest_runs: latest.len(),
            runs_agree,
            runs_total: all.len(),
            runs_agree_total: all.values().filter(|x| **x).count(),
            latest_date,
        });
    }
    out.sort_by(|a, b| b.score_db_m.total_cmp(&a.score_db_m));
    Ok(out)
}

/// The plan's stretches as a GeoJSON FeatureCollection of LineStrings along `alignment`
/// (vertices at most `step_m` apart, [lon, lat] degrees), each feature carrying the
/// stretch's fields as properties and its rank (1 = worst), for QGIS or ArcGIS.
pub fn stretches_geojson(
    alignment: &crate::chainage::Alignment,
    stretches: &[Stretch],
    step_m: f64,
) -> serde_json::Value {
    let step_m = if step_m > 0.0 { step_m } else { 10.0 };
    let features: Vec<serde_json::Value> = stretches
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let n = ((s.end_m - s.start_m) / step_m).ceil().max(1.0) as usize;
            let coords: Vec<[f64; 2]> = (0..=n)
                .map(|k| {
                    let (lon, lat) =
                        alignment.point_at(s.start_m + (s.end_m - s.start_m) * k as f64 / n as f64);
                    [lon, lat]
                })
                .collect();
            let mut props = serde_json::to_value(s).unwrap_or(serde_json::Value::Null);
            if let Some(m) = props.as_object_mut() {
                m.insert("rank".into(), serde_json::Value::from(i + 1));
            }
            serde_json::json!({
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": props,
            })
        })
        .collect();
    serde_json::json!({"type": "FeatureCollection", "features": features})
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The store names its options as the library does; the command line turns "the
    /// `min_wavelength` option" into --min-wavelength.
    #[test]
    fn plan_settings_errors_name_the_options() {
        let s = PlanSettings {
            min_wavelength_m: 0.5,
            max_wavelength_m: 0.1,
            threshold_db: 0.0,
            curve: None,
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains(
                "the `min_wavelength` option (0.5 m) is above the `max_wavelength` option (0.1 m)"
            ),
            "{e}"
        );
        assert!(!e.contains("--"), "{e}");
        let e = PlanSettings {
            threshold_db: f64::NAN,
            max_wavelength_m: 0.5,
            ..s
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("the `threshold_db` option must be finite"),
            "{e}"
        );
    }

    #[test]
    fn least_squares_recovers_a_line_and_its_scatter() {
        // y = 2 + 3x exactly: slope 3, zero standard error.
        let x = [0.0, 1.0, 2.0, 3.0];
        let y: Vec<f64> = x.iter().map(|v| 2.0 + 3.0 * v).collect();
        let (b, se) = least_squares_slope(&x, &y);
        assert!((b.unwrap() - 3.0).abs() < 1e-12);
        assert!(se.unwrap() < 1e-12);
        // Residuals +1, -1, -1, +1 about y = x: slope 1 (the residuals are orthogonal to x
        // - mean), SSR = 4, s^2 = 4 / 2 = 2, Sxx = 5, se = sqrt(2 / 5).
        let y2 = [1.0, 0.0, 1.0, 4.0];
        let (b, se) = least_squares_slope(&x, &y2);
        assert!((b.unwrap() - 1.0).abs() < 1e-12);
        assert!((se.unwrap() - (2.0f64 / 5.0).sqrt()).abs() < 1e-12);
        assert_eq!(least_squares_slope(&[1.0, 1.0], &[0.0, 1.0]), (None, None));
        assert!(least_squares_slope(&[0.0, 1.0], &[0.0, 1.0]).1.is_none());
    }
}
