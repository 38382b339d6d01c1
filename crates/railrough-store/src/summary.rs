//! The questions answered from the store as reports: the grinding plan and the trends of a
//! line, each with its JSON document and its text table; and the inputs they take (the
//! line's runs, a limit curve file).

use crate::analysis::{plan, trend, LineData, PlanSettings, Stretch, TrendSection};
use crate::store::Store;
use crate::StoreError;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The grinding plan of a line: the JSON document of `railrough plan --json`.
#[derive(Debug, Clone, Serialize)]
pub struct PlanReport {
    pub line: String,
    pub settings: PlanSettings,
    /// The limit judged against: "ISO 3095:2013" or the limit curve's file.
    pub limit: String,
    /// Ranked worst first (worst exceedance x length).
    pub stretches: Vec<Stretch>,
}

/// The trends of a line: the JSON document of `railrough trend --json`.
#[derive(Debug, Clone, Serialize)]
pub struct TrendReport {
    pub line: String,
    /// Runs of the line in the store.
    pub runs: usize,
    /// Slopes are least-squares fits of band level on run time over all runs, dB per
    /// year, with their standard errors.
    pub sections: Vec<TrendSection>,
}

impl Store {
    /// The runs of `line`, organised; an error naming the lines there are when it has none.
    ///
    /// # Errors
    /// A store that cannot be read, or no run of the line.
    pub fn load_line(&self, line: &str) -> Result<LineData, StoreError> {
        let rows = self.read_line(line)?;
        if rows.is_empty() {
            let lines = self.lines()?;
            return Err(StoreError::Invalid(format!(
                "the store {} holds no runs of line '{line}' (lines there: {})",
                self.root().display(),
                if lines.is_empty() {
                    "none".to_string()
                } else {
                    lines.join(", ")
                }
            )));
        }
        LineData::new(&rows)
    }
}

/// Reads a limit curve: CSV with columns `wavelength_m` (nominal band centre, m, > 0) and
/// `level_db` (dB re 1 um); (wavelength, level) pairs in file order.
///
/// # Errors
/// A file that cannot be read, without those columns, with a value that is not a finite
/// number (or a wavelength not above 0), or with no rows; the message says which row.
pub fn read_limit_curve(path: &Path) -> Result<Vec<(f64, f64)>, StoreError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)?;
    let h = rdr.headers()?.clone();
    let iw = h.iter().position(|x| x == "wavelength_m");
    let il = h.iter().position(|x| x == "level_db");
    let (Some(iw), Some(il)) = (iw, il) else {
        return Err(StoreError::Invalid(
            "needs columns wavelength_m and level_db".into(),
        ));
    };
    let mut out = Vec::new();
    for (i, r) in rdr.records().enumerate() {
        let r = r?;
        let num = |k: usize| -> Result<f64, StoreError> {
            let c = r.get(k).unwrap_or("");
            c.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    StoreError::Invalid(format!("row {}: '{c}' is not a finite number", i + 1))
                })
        };
        let w = num(iw)?;
        if w <= 0.0 {
            return Err(StoreError::Invalid(format!(
                "row {}: wavelength {w} m is not > 0",
                i + 1
            )));
        }
        out.push((w, num(il)?));
    }
    if out.is_empty() {
        return Err(StoreError::Invalid("no rows".into()));
    }
    Ok(out)
}

impl PlanReport {
    /// The grinding plan of `line` from its runs `data`; `limit` names the limit judged
    /// against ("ISO 3095:2013" or the curve's file).
    ///
    /// # Errors
    /// As [`plan`].
    pub fn new(
        line: &str,
        data: &LineData,
        settings: &PlanSettings,
        limit: String,
    ) -> Result<PlanReport, StoreError> {
        Ok(PlanReport {
            line: line.to_string(),
            settings: settings.clone(),
            limit,
            stretches: plan(data, settings)?,
        })
    }

    /// The plan as a text table, worst first.
    pub fn summary_text(&self) -> String {
        let (settings, limit) = (&self.settings, &self.limit);
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = writeln!(
            s,
            "grinding plan, line {}: bands {} m to {} m more than {} dB above {limit}",
            self.line, settings.min_wavelength_m, settings.max_wavelength_m, settings.threshold_db
        );
        let _ = writeln!(
            s,
            "{:>4} {:>10} {:>10} {:>10} {:>10} {:>10} {:>12} {:>8}",
            "rank",
            "start (m)",
            "end (m)",
            "length (m)",
            "worst (m)",
            "exc (dB)",
            "score (dB m)",
            "agree"
        );
        for (i, t) in self.stretches.iter().enumerate() {
            let _ = writeln!(
                s,
                "{:>4} {:>10.1} {:>10.1} {:>10.1} {:>10} {:>10.2} {:>12.1} {:>8}",
                i + 1,
                t.start_m,
                t.end_m,
                t.length_m,
                t.worst_wavelength_m,
                t.worst_exceedance_db,
                t.score_db_m,
                format!("{}/{}", t.runs_agree, t.latest_runs)
            );
        }
        if self.stretches.is_empty() {
            let _ = writeln!(s, "no stretch exceeds the threshold");
        }
        s
    }
}

impl TrendReport {
    /// The trends of `line` from its runs `data`.
    pub fn new(line: &str, data: &LineData) -> TrendReport {
        TrendReport {
            line: line.to_string(),
            runs: data.runs.len(),
            sections: trend(data),
        }
    }

    /// The trends as a text table: per section, the band growing fastest.
    pub fn summary_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "trend, line {} ({} runs): per section, the band growing fastest",
            self.line, self.runs
        );
        let _ = writeln!(
            s,
            "{:>10} {:>10} {:>5} {:>10} {:>12} {:>14} {:>12}",
            "start (m)", "end (m)", "runs", "band (m)", "latest (dB)", "slope (dB/yr)", "std err"
        );
        for sec in &self.sections {
            let fastest = sec
                .bands
                .iter()
                .filter(|b| b.slope_db_per_year.is_some())
                .max_by(|a, b| {
                    a.slope_db_per_year
                        .unwrap_or(0.0)
                        .total_cmp(&b.slope_db_per_year.unwrap_or(0.0))
                });
            let _ = match fastest {
                Some(b) => writeln!(
                    s,
                    "{:>10.1} {:>10.1} {:>5} {:>10} {:>12.2} {:>14.2} {:>12}",
                    sec.start_m,
                    sec.end_m,
                    sec.runs,
                    b.wavelength_m,
                    b.latest_level_db,
                    b.slope_db_per_year.unwrap_or(f64::NAN),
                    b.slope_std_error_db_per_year
                        .map_or("-".into(), |v| format!("{v:.2}"))
                ),
                None => writeln!(
                    s,
                    "{:>10.1} {:>10.1} {:>5}  (one run date: no trend)",
                    sec.start_m, sec.end_m, sec.runs
                ),
            };
        }
        s
    }
}
