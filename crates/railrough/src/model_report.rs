//! `model`: what a vehicle-track model predicts: the P2 resonance, the static track
//! stiffness, |H(f)| with its features, and for the layered tracks the pinned-pinned and
//! rail-seat resonances and the peaks of the rail receptance.
//!
//! On the discrete track every magnitude is the one a moving wheel sees: |H| is the root
//! of the bay-averaged |H|^2 ([`Model::transfer_power`]), and the P2 peaks are those of the
//! bay-averaged transfers. The phase is that of H with the bay-averaged rail receptance.

use crate::error::{Context as _, Error, Message};
use crate::Model;
use railrough_dynamics::{
    p2, pinned_pinned_hz, rail_receptance_peaks, seat_resonances, static_track_stiffness,
    transfer_peaks, transfer_table, ExtremumKind, RailModel,
};
use serde::Serialize;
use std::fmt::Write as _;

/// What the model report covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelReportOptions {
    /// Train speed, m/s, for the roughness wavelengths that excite P2.
    pub speed: f64,
    /// Lowest frequency of the |H| table and of the feature search, Hz.
    pub from_hz: f64,
    /// Highest frequency of the |H| table and of the feature search, Hz.
    pub to_hz: f64,
    /// Log-spaced frequencies in the |H| table (at least 2).
    pub points: usize,
}

impl Default for ModelReportOptions {
    fn default() -> Self {
        ModelReportOptions {
            speed: 20.0,
            from_hz: 5.0,
            to_hz: 5000.0,
            points: 31,
        }
    }
}

/// The report on a model: the JSON document of `railrough model --json`.
#[derive(Debug, Clone, Serialize)]
pub struct ModelReport {
    /// The P2 resonance.
    pub p2: P2Report,
    /// Train speed, m/s.
    pub speed_mps: f64,
    /// Roughness wavelengths exciting the two P2 peaks at `speed_mps`, m.
    pub wavelength_m: P2Wavelengths,
    /// Static track stiffness K0 = 1/H_r(0), N/m (rail on its foundation, no contact spring).
    pub static_track_stiffness_n_per_m: f64,
    /// Local maxima and minima of |H| between `from_hz` and `to_hz`.
    pub features: Vec<TransferFeature>,
    /// |H| on a log-spaced grid; the arrays have equal length.
    pub transfer: TransferTable,
    /// Resonances of a layered track ("two-layer" or "discrete"); absent for
    /// "euler-winkler".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub track: Option<LayeredTrackReport>,
    /// The frequency range of the features, Hz (in the text, not the JSON).
    #[serde(skip)]
    pub range_hz: (f64, f64),
    /// Whether the magnitudes are bay averages (discrete track).
    #[serde(skip)]
    pub bay_averaged: bool,
}

/// The two peaks called P2.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct P2Report {
    /// Peak of the displacement transfer |H_w/(H_w + H_r + 1/k_H)|, Hz.
    pub displacement_peak_hz: f64,
    /// Its value, dimensionless.
    pub displacement_peak_value: f64,
    /// Peak of |H|, Hz.
    pub accel_peak_hz: f64,
    /// Its value, (m/s^2)/m.
    pub accel_peak_value: f64,
    /// Its value, dB re 1 (m/s^2)/m.
    pub accel_peak_db: f64,
}

/// Roughness wavelengths that excite the P2 peaks, m.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct P2Wavelengths {
    /// At the displacement peak, m.
    pub displacement_peak: f64,
    /// At the |H| peak, m.
    pub accel_peak: f64,
}

/// A local extremum of |H|.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TransferFeature {
    /// "maximum" or "minimum".
    pub kind: &'static str,
    /// Frequency, Hz.
    pub f_hz: f64,
    /// |H|, (m/s^2)/m.
    pub value: f64,
}

/// |H| on a log-spaced frequency grid.
#[derive(Debug, Clone, Serialize)]
pub struct TransferTable {
    /// Frequencies, Hz.
    pub f_hz: Vec<f64>,
    /// |H|, (m/s^2)/m.
    pub magnitude: Vec<f64>,
    /// 20 lg |H|, dB re 1 (m/s^2)/m.
    pub level_db: Vec<f64>,
    /// arg H, degrees in (-180, 180], for upward acceleration per closing roughness.
    pub phase_deg: Vec<f64>,
    /// Discrete track: the smallest |H| over the wheel's position in the bay, (m/s^2)/m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bay_min_magnitude: Option<Vec<f64>>,
    /// Discrete track: the largest |H| over the wheel's position in the bay, (m/s^2)/m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bay_max_magnitude: Option<Vec<f64>>,
}

/// Resonances of a layered track.
#[derive(Debug, Clone, Serialize)]
pub struct LayeredTrackReport {
    /// The track model name.
    pub model: &'static str,
    /// "timoshenko" or "euler-bernoulli".
    pub rail: &'static str,
    /// Pinned-pinned frequencies (modes 1, 2, 3) of the discrete track, Hz: natural
    /// frequencies of one span simply supported at both ends, the standing waves with
    /// nodes on every support. Absent for the two-layer track.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pinned_pinned_hz: Option<Vec<f64>>,
    /// Undamped natural frequencies of one rail seat (rail mass of one bay on the pad,
    /// sleeper on the ballast), Hz. Absent without a sleeper mass.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seat_resonances_hz: Option<SeatResonances>,
    /// Local maxima of the (bay-averaged) rail receptance |H_r| between the range's ends.
    pub rail_receptance_peaks: Vec<ReceptancePeak>,
}

/// The two rail-seat resonances, Hz.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SeatResonances {
    /// Rail and sleeper in phase on the ballast, Hz.
    pub in_phase: f64,
    /// The rail on the pad against the sleeper, Hz.
    pub anti_phase: f64,
}

/// A peak of the rail receptance.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ReceptancePeak {
    /// Frequency, Hz.
    pub f_hz: f64,
    /// |H_r|, m/N.
    pub receptance_m_per_n: f64,
}

/// 20 lg of a magnitude, dB re 1 of its unit.
fn db(h: f64) -> f64 {
    20.0 * h.log10()
}

/// Whether the model's magnitudes are averages over the wheel's position in the bay.
fn is_bay_averaged(model: &Model) -> bool {
    model.track.model == RailModel::Discrete && model.track.supports.is_some()
}

/// |H| as the wheel sees it (root of the bay-averaged |H|^2), with its minimum and maximum
/// over the bay, (m/s^2)/m, at `f_hz`.
fn magnitudes(model: &Model, f_hz: f64) -> (f64, f64, f64) {
    let (mean, lo, hi) = model.transfer_power_across_bay(2.0 * std::f64::consts::PI * f_hz);
    (mean.sqrt(), lo.sqrt(), hi.sqrt())
}

/// The layered-track section of the report (None for euler-winkler).
fn layered_track(
    model: &Model,
    from_hz: f64,
    to_hz: f64,
) -> Result<Option<LayeredTrackReport>, Error> {
    let t = &model.track;
    if !t.model.is_layered() || t.supports.is_none() {
        return Ok(None);
    }
    let rail_receptance_peaks = rail_receptance_peaks(t, from_hz, to_hz)?
        .into_iter()
        .map(|e| ReceptancePeak {
            f_hz: e.f_hz,
            receptance_m_per_n: e.value,
        })
        .collect();
    Ok(Some(LayeredTrackReport {
        model: t.model.name(),
        rail: if t.shear.is_some() {
            "timoshenko"
        } else {
            "euler-bernoulli"
        },
        pinned_pinned_hz: (t.model == RailModel::Discrete)
            .then(|| (1..=3).filter_map(|n| pinned_pinned_hz(t, n)).collect()),
        seat_resonances_hz: seat_resonances(t).map(|r| SeatResonances {
            in_phase: r.in_phase_hz,
            anti_phase: r.anti_phase_hz,
        }),
        rail_receptance_peaks,
    }))
}

impl ModelReportOptions {
    /// Checks the frequency range: finite, positive, increasing and at most
    /// [`railrough_dynamics::p2::MAX_SCAN_DECADES`] wide.
    ///
    /// # Errors
    /// A range that is not.
    pub fn validate(&self) -> Result<(), Error> {
        let (lo, hi) = (self.from_hz, self.to_hz);
        if !(lo.is_finite() && lo > 0.0 && hi.is_finite()) {
            return Err(Error::invalid(
                Message::text("")
                    .option("from_hz")
                    .and(format!(" {lo} Hz and "))
                    .option("to_hz")
                    .and(format!(" {hi} Hz must be finite and greater than 0")),
            ));
        }
        if lo >= hi {
            return Err(Error::invalid(
                Message::text("")
                    .option("from_hz")
                    .and(format!(" {lo} Hz must be below "))
                    .option("to_hz")
                    .and(format!(" {hi} Hz")),
            ));
        }
        let decades = railrough_dynamics::p2::MAX_SCAN_DECADES;
        if hi.log10() - lo.log10() > decades {
            return Err(Error::invalid(
                Message::text("")
                    .option("from_hz")
                    .and(format!(" {lo} Hz to "))
                    .option("to_hz")
                    .and(format!(" {hi} Hz spans more than {decades} decades")),
            ));
        }
        Ok(())
    }
}

/// `railrough model`: the P2 resonance, the static track stiffness, |H(f)| from
/// `from_hz` to `to_hz` with its features, and the layered track's resonances.
///
/// # Errors
/// A frequency range that is empty, not positive or wider than the scan allows; a model
/// without a P2 resonance.
pub fn model_report(model: &Model, options: &ModelReportOptions) -> Result<ModelReport, Error> {
    options.validate()?;
    let (from_hz, to_hz) = (options.from_hz, options.to_hz);
    let p = p2(model).context("cannot locate the P2 resonance")?;
    let features = transfer_peaks(model, from_hz, to_hz)?;
    let table = transfer_table(model, from_hz, to_hz, options.points.max(2));
    let mags: Vec<(f64, f64, f64)> = table.iter().map(|r| magnitudes(model, r.0)).collect();
    let bay_averaged = is_bay_averaged(model);
    Ok(ModelReport {
        p2: P2Report {
            displacement_peak_hz: p.displacement_peak_hz,
            displacement_peak_value: p.displacement_peak_value,
            accel_peak_hz: p.accel_peak_hz,
            accel_peak_value: p.accel_peak_value,
            accel_peak_db: db(p.accel_peak_value),
        },
        speed_mps: options.speed,
        wavelength_m: P2Wavelengths {
            displacement_peak: p.wavelength_m(options.speed),
            accel_peak: p.accel_wavelength_m(options.speed),
        },
        static_track_stiffness_n_per_m: static_track_stiffness(&model.track),
        features: features
            .iter()
            .map(|e| TransferFeature {
                kind: match e.kind {
                    ExtremumKind::Maximum => "maximum",
                    _ => "minimum",
                },
                f_hz: e.f_hz,
                value: e.value,
            })
            .collect(),
        transfer: TransferTable {
            f_hz: table.iter().map(|r| r.0).collect(),
            magnitude: mags.iter().map(|m| m.0).collect(),
            level_db: mags.iter().map(|m| db(m.0)).collect(),
            phase_deg: table.iter().map(|r| r.1.arg().to_degrees()).collect(),
            bay_min_magnitude: bay_averaged.then(|| mags.iter().map(|m| m.1).collect()),
            bay_max_magnitude: bay_averaged.then(|| mags.iter().map(|m| m.2).collect()),
        },
        track: layered_track(model, from_hz, to_hz)?,
        range_hz: (from_hz, to_hz),
        bay_averaged,
    })
}

impl ModelReport {
    /// The text report of `railrough model` for the model file named `model_name`.
    pub fn summary_text(&self, model_name: &str) -> String {
        let mut s = String::new();
        let p = &self.p2;
        let v = self.speed_mps;
        // Writing to a String cannot fail.
        let _ = writeln!(s, "model: {model_name}");
        let _ = writeln!(s, "P2 resonance:");
        let _ = writeln!(
            s,
            "  displacement-transfer peak  {:9.3} Hz  |H_w/(H_w+H_r+1/k_H)| = {:.4}        \
             wavelength {:.4} m at {v} m/s",
            p.displacement_peak_hz, p.displacement_peak_value, self.wavelength_m.displacement_peak
        );
        let _ = writeln!(
            s,
            "  |H| peak                    {:9.3} Hz  |H| = {:.4e} (m/s^2)/m ({:.2} dB)  \
             wavelength {:.4} m at {v} m/s",
            p.accel_peak_hz, p.accel_peak_value, p.accel_peak_db, self.wavelength_m.accel_peak
        );
        let _ = writeln!(
            s,
            "static track stiffness K0 = {:.2} MN/m (rail on foundation, contact spring excluded)",
            self.static_track_stiffness_n_per_m / 1e6
        );
        if let Some(tr) = &self.track {
            let _ = writeln!(s, "track: {} on a {} rail", tr.model, tr.rail);
            if let Some(pp) = &tr.pinned_pinned_hz {
                let list: Vec<String> = pp.iter().map(|f| format!("{f:.1} Hz")).collect();
                let _ = writeln!(
                    s,
                    "  pinned-pinned (span eigenfrequencies, modes 1-3)  {}",
                    list.join(", ")
                );
            }
            if let Some(r) = &tr.seat_resonances_hz {
                let _ = writeln!(
                    s,
                    "  rail-seat resonances (rail of one bay on pad, sleeper on ballast)  \
                     in phase {:.1} Hz, rail on pad {:.1} Hz",
                    r.in_phase, r.anti_phase
                );
            }
            for p in &tr.rail_receptance_peaks {
                let _ = writeln!(
                    s,
                    "  rail receptance peak  {:10.3} Hz  |H_r| = {:.4e} m/N",
                    p.f_hz, p.receptance_m_per_n
                );
            }
            if self.bay_averaged {
                let _ = writeln!(
                    s,
                    "  |H| below: root of |H|^2 averaged over the wheel's position in the bay"
                );
            }
        }
        let _ = writeln!(
            s,
            "features of |H| from {} Hz to {} Hz:",
            self.range_hz.0, self.range_hz.1
        );
        for e in &self.features {
            let _ = writeln!(
                s,
                "  local {:7}  {:10.3} Hz  |H| = {:.4e} (m/s^2)/m",
                e.kind, e.f_hz, e.value
            );
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "{:>12}  {:>15}  {:>12}  {:>11}",
            "f (Hz)", "|H| ((m/s^2)/m)", "20lg|H| (dB)", "phase (deg)"
        );
        let t = &self.transfer;
        for i in 0..t.f_hz.len() {
            let _ = writeln!(
                s,
                "{:>12.4}  {:>15.6e}  {:>12.3}  {:>11.2}",
                t.f_hz[i], t.magnitude[i], t.level_db[i], t.phase_deg[i]
            );
        }
        s
    }
}

/// Points of the |H| figure: 200 per decade draws the sharp contact resonance smoothly.
#[cfg(feature = "plots")]
fn plot_points(from_hz: f64, to_hz: f64) -> usize {
    ((to_hz / from_hz).log10() * 200.0).ceil().max(2.0) as usize
}

/// |H| (and on the discrete track its bay minimum and maximum) at the figure's points.
#[cfg(feature = "plots")]
fn figure_rows(model: &Model, from_hz: f64, to_hz: f64) -> Vec<(f64, (f64, f64, f64))> {
    transfer_table(model, from_hz, to_hz, plot_points(from_hz, to_hz))
        .into_iter()
        .map(|(f, _)| (f, magnitudes(model, f)))
        .collect()
}

/// Writes the |H| figure's numbers as CSV: frequency (Hz), |H| (dB re 1 (m/s^2)/m) and,
/// on the discrete track, its minimum and maximum over the wheel's position in the bay.
///
/// # Errors
/// A file that cannot be written.
#[cfg(feature = "plots")]
pub fn write_transfer_csv(
    path: &std::path::Path,
    model: &Model,
    from_hz: f64,
    to_hz: f64,
) -> Result<(), Error> {
    let discrete = is_bay_averaged(model);
    let rows = figure_rows(model, from_hz, to_hz);
    crate::output::write_file(path, "the --plot table", |w| {
        if discrete {
            writeln!(w, "f_hz,level_db,bay_min_level_db,bay_max_level_db")?;
        } else {
            writeln!(w, "f_hz,level_db")?;
        }
        for (f, m) in &rows {
            if discrete {
                writeln!(w, "{f},{},{},{}", db(m.0), db(m.1), db(m.2))?;
            } else {
                writeln!(w, "{f},{}", db(m.0))?;
            }
        }
        Ok(())
    })
}

/// One of the magnitudes (bay mean, minimum, maximum) of a figure row, (m/s^2)/m.
#[cfg(feature = "plots")]
type Pick = fn(&(f64, f64, f64)) -> f64;

/// Draws |H| in dB re 1 (m/s^2)/m against frequency in Hz (log axis) from `from_hz` to
/// `to_hz`, with the P2 |H| peak marked and on the discrete track the bay average with its
/// minimum and maximum; SVG, or PNG when `path` ends in `.png`.
///
/// # Errors
/// A model without a P2 resonance, or a figure that cannot be written.
#[cfg(feature = "plots")]
pub fn write_transfer_figure(
    path: &std::path::Path,
    model: &Model,
    from_hz: f64,
    to_hz: f64,
) -> Result<(), Error> {
    use crate::plot::{line_plot, LineStyle, Marker, PlotSpec, Series};
    let p = p2(model).context("cannot locate the P2 resonance")?;
    let discrete = is_bay_averaged(model);
    let rows = figure_rows(model, from_hz, to_hz);
    let level =
        |pick: Pick| -> Vec<(f64, f64)> { rows.iter().map(|(f, m)| (*f, db(pick(m)))).collect() };
    let mut series = vec![Series {
        name: if discrete {
            "|H(f)|, bay average".into()
        } else {
            "|H(f)|".into()
        },
        points: level(|m| m.0),
        style: LineStyle::Solid,
        colour: 0,
    }];
    if discrete {
        let bay: [(&str, Pick, usize); 2] =
            [("min over bay", |m| m.1, 1), ("max over bay", |m| m.2, 2)];
        for (name, pick, colour) in bay {
            series.push(Series {
                name: name.into(),
                points: level(pick),
                style: LineStyle::Dashed,
                colour,
            });
        }
    }
    let mut markers = Vec::new();
    if (from_hz..=to_hz).contains(&p.accel_peak_hz) {
        markers.push(Marker {
            x: p.accel_peak_hz,
            label: format!("P2 {:.2} Hz (|H| peak)", p.accel_peak_hz),
        });
    }
    let spec = PlotSpec {
        title: "Roughness-to-axle-box-acceleration transfer function".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "|H| (dB re 1 (m/s²)/m)".into(),
        log_x: true,
        series,
        markers,
    };
    line_plot(path, &spec)
}
