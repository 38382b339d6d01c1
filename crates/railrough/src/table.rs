//! The long tables behind `--csv`: one row per channel x section x band (derive, and
//! separate with the component as a column), or one row per channel x section with the
//! fitted values (identify). Plain CSV that pandas, R and spreadsheets read as they are:
//! numbers in full precision (shortest round-trip form), empty cells for missing values,
//! `true`/`false` for flags.

use crate::channels::Channels;
use crate::{DeriveReport, DeriveSection, IdentifyReport, SeparateReport};
use std::fmt::Write as _;

/// One row of a band table.
#[derive(Debug, Clone, PartialEq)]
pub struct BandRow {
    /// The channel's label.
    pub channel: String,
    /// Section number.
    pub section: usize,
    /// Start and end of the section, m.
    pub start_m: f64,
    pub end_m: f64,
    /// Mean speed over the section, m/s.
    pub speed_mps: f64,
    /// `rail`, `wheel` or `combined` (separate only).
    pub component: Option<&'static str>,
    /// Nominal centre wavelength of the band, m.
    pub wavelength_m: f64,
    /// Band level, dB re 1 um (`None`: not resolved in this section).
    pub level_db: Option<f64>,
    /// ISO 3095:2013 limit, dB re 1 um (`None` outside 0.4 m - 3.15 mm).
    pub limit_db: Option<f64>,
    /// Level minus limit, dB.
    pub exceedance_db: Option<f64>,
    /// Whether the section resolves the band (a band of another section of the same
    /// channel that this one does not reach, at its speed, is a row with `resolved` false).
    pub resolved: bool,
    /// Whether the level can be taken at face value: resolved, and not changed by the
    /// sleeper-passing subtraction, not a floor (wheel subtraction, leak correction), not
    /// flagged by the separation's comb diagnostic.
    pub trustworthy: bool,
}

/// Nominal wavelengths are stored as printed; two bands are the same within 1e-6 relative.
pub fn same_band(a: f64, b: f64) -> bool {
    (a / b - 1.0).abs() < 1e-6
}

/// Bands present in any of `bands`' lists, long to short wavelength.
pub fn band_union<'a>(lists: impl IntoIterator<Item = &'a [f64]>) -> Vec<f64> {
    let mut all: Vec<f64> = Vec::new();
    for w in lists.into_iter().flatten() {
        if !all.iter().any(|a| same_band(*a, *w)) {
            all.push(*w);
        }
    }
    all.sort_by(|a, b| b.total_cmp(a));
    all
}

/// The bands of a derivation's sections, long to short wavelength.
pub fn derive_band_union(sections: &[DeriveSection]) -> Vec<f64> {
    let lists: Vec<Vec<f64>> = sections
        .iter()
        .map(|s| s.bands.iter().map(|b| b.wavelength_m).collect())
        .collect();
    band_union(lists.iter().map(Vec::as_slice))
}

/// The rows of one channel's derivation.
pub fn derive_rows(report: &DeriveReport, channel: &str) -> Vec<BandRow> {
    let union = derive_band_union(&report.sections);
    let mut rows = Vec::new();
    for s in &report.sections {
        for &w in &union {
            let band = s.bands.iter().find(|b| same_band(b.wavelength_m, w));
            rows.push(BandRow {
                channel: channel.to_string(),
                section: s.index,
                start_m: s.start_m,
                end_m: s.end_m,
                speed_mps: s.speed_mps,
                component: None,
                wavelength_m: w,
                level_db: band.map(|b| b.level_db),
                limit_db: band.and_then(|b| b.limit_db),
                exceedance_db: band.and_then(|b| b.exceedance_db),
                resolved: band.is_some(),
                trustworthy: band
                    .is_some_and(|b| !b.sleeper_passing && b.wheel_floored != Some(true)),
            });
        }
    }
    rows
}

/// The rows of one channel's separation: rail, wheel and combined per section and band.
pub fn separate_rows(report: &SeparateReport, channel: &str) -> Vec<BandRow> {
    let mut rows = Vec::new();
    for s in &report.sections {
        for (name, c) in [
            ("rail", &s.rail),
            ("wheel", &s.wheel),
            ("combined", &s.combined),
        ] {
            for b in &c.bands {
                let w = b.wavelength_m;
                let flagged = s.leak_warnings_m.iter().any(|f| same_band(*f, w))
                    || c.floored_m.iter().any(|f| same_band(*f, w));
                rows.push(BandRow {
                    channel: channel.to_string(),
                    section: s.index,
                    start_m: s.start_m,
                    end_m: s.end_m,
                    speed_mps: s.speed_mps,
                    component: Some(name),
                    wavelength_m: w,
                    level_db: Some(b.level_db),
                    limit_db: b.limit_db,
                    exceedance_db: b.exceedance_db,
                    resolved: true,
                    trustworthy: !flagged,
                });
            }
        }
    }
    rows
}

fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x}"),
        _ => String::new(),
    }
}

/// The CSV text of band rows (with a `component` column when any row has one).
pub fn band_rows_csv(rows: &[BandRow]) -> String {
    let component = rows.iter().any(|r| r.component.is_some());
    let mut s = String::from("channel,section,start_m,end_m,speed_mps,");
    if component {
        s.push_str("component,");
    }
    s.push_str("wavelength_m,level_db,limit_db,exceedance_db,resolved,trustworthy\n");
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{},",
            csv_text(&r.channel),
            r.section,
            r.start_m,
            r.end_m,
            r.speed_mps
        );
        if component {
            let _ = write!(s, "{},", r.component.unwrap_or(""));
        }
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            r.wavelength_m,
            num(r.level_db),
            num(r.limit_db),
            num(r.exceedance_db),
            r.resolved,
            r.trustworthy
        );
    }
    s
}

/// A text cell, quoted when it holds a comma, a quote or a line break.
pub(crate) fn csv_text(t: &str) -> String {
    if t.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", t.replace('"', "\"\""))
    } else {
        t.to_string()
    }
}

/// The identification table: one row per channel x section with the identified values
/// (the model's parameter names, SI units: N/m^2 and N s/m^2, or per rail seat N/m and
/// N s/m for discrete supports), their standard errors, the fitted and detected P2 (Hz),
/// the fit's residual (dB) and whether it is trustworthy.
pub fn identify_csv(reports: &[(&str, &IdentifyReport)]) -> String {
    let mut keys: Vec<String> = Vec::new();
    for (_, r) in reports {
        for s in &r.sections {
            for k in s.values.keys() {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
    }
    let mut s = String::from("channel,section,start_m,end_m,speed_mps");
    for k in &keys {
        let _ = write!(s, ",{k}");
    }
    s.push_str(
        ",stiffness_std_error,damping_std_error,fitted_p2_hz,detected_peak_hz,\
         residual_rms_db,converged,trustworthy\n",
    );
    for (channel, r) in reports {
        for sec in &r.sections {
            let _ = write!(
                s,
                "{},{},{},{},{}",
                csv_text(channel),
                sec.index,
                sec.start_m,
                sec.end_m,
                sec.speed_mps
            );
            for k in &keys {
                let _ = write!(s, ",{}", num(sec.values.get(k).and_then(|v| v.as_f64())));
            }
            let _ = writeln!(
                s,
                ",{},{},{},{},{},{},{}",
                num(Some(sec.stiffness_std_error)),
                num(Some(sec.damping_std_error)),
                num(sec.fitted_p2_hz),
                num(sec.detected_peak_hz),
                num(Some(sec.residual_rms_db)),
                sec.converged,
                sec.trustworthy
            );
        }
    }
    s
}

impl Channels<DeriveReport> {
    /// The long band table of every channel (see [`BandRow`]).
    pub fn band_rows(&self) -> Vec<BandRow> {
        self.channels
            .iter()
            .flat_map(|c| derive_rows(&c.report, &c.label))
            .collect()
    }

    /// [`Channels::band_rows`] as CSV.
    pub fn band_table_csv(&self) -> String {
        band_rows_csv(&self.band_rows())
    }
}

impl Channels<SeparateReport> {
    /// The long band table of every channel, rail, wheel and combined (see [`BandRow`]).
    pub fn band_rows(&self) -> Vec<BandRow> {
        self.channels
            .iter()
            .flat_map(|c| separate_rows(&c.report, &c.label))
            .collect()
    }

    /// [`Channels::band_rows`] as CSV.
    pub fn band_table_csv(&self) -> String {
        band_rows_csv(&self.band_rows())
    }
}

impl Channels<IdentifyReport> {
    /// The identification table of every channel ([`identify_csv`]).
    pub fn section_table_csv(&self) -> String {
        let reports: Vec<(&str, &IdentifyReport)> = self
            .channels
            .iter()
            .map(|c| (c.label.as_str(), &c.report))
            .collect();
        identify_csv(&reports)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_union_runs_long_to_short_without_repeats() {
        let a = [0.1, 0.08, 0.063];
        let b = [0.125, 0.1, 0.08];
        assert_eq!(band_union([&a[..], &b[..]]), vec![0.125, 0.1, 0.08, 0.063]);
    }

    #[test]
    fn csv_cells_are_quoted_only_when_needed() {
        assert_eq!(csv_text("left"), "left");
        assert_eq!(csv_text("a,b"), "\"a,b\"");
        assert_eq!(csv_text("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(num(Some(f64::NAN)), "");
        assert_eq!(num(Some(-1.25)), "-1.25");
    }
}
