//! The text report of an identification (`railrough identify` without `--json`).

use crate::{IdentifiedSection, IdentifyReport};
use std::fmt::Write as _;

impl IdentifyReport {
    /// The text report of `railrough identify` for one channel: a table of the identified
    /// values per section (MN/m^2, kN s/m^2), the model's starting point, each fit's
    /// termination and warnings, skipped stretches and faults. `sections` are the fits
    /// behind the report ([`crate::identify_channels_file`] returns them beside it).
    pub fn summary_text(&self, sections: &[IdentifiedSection]) -> String {
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = self.write_text(&mut s, sections);
        s
    }

    fn write_text(&self, s: &mut String, sections: &[IdentifiedSection]) -> std::fmt::Result {
        let report = self;
        let (skipped, faults, settings) = (&report.skipped, &report.faults, &report.settings);
        writeln!(
        *s,
        "recording {}, model {}: {} x {} m segments at {:.0} % overlap ({:.1} m sections) from {:.2} m",
        report.recording.path.as_deref().unwrap_or("(in memory)"),
        report.model.path.as_deref().unwrap_or("(in memory)"),
        settings.segments,
        settings.segment_length_m,
        100.0 * settings.overlap,
        settings.section_length_m,
        settings.start_m
    )?;
        writeln!(*s)?;
        writeln!(
            *s,
            "{:>17}  {:>6}  {:>17}  {:>17}  {:>13}  {:>6}  {:>6}  {:>5}  {:>8}  {:>4}",
            "section (m)",
            "v m/s",
            "k'_f MN/m^2",
            "c'_f kNs/m^2",
            "window Hz",
            "peak",
            "res dB",
            "zeta",
            "Cano k'f",
            "ok"
        )?;
        for sec in sections {
            let f = &sec.fit;
            writeln!(
                *s,
                "{:>17}  {:>6.2}  {:>17}  {:>17}  {:>13}  {:>6}  {:>6.2}  {:>5.3}  {:>8}  {:>4}",
                format!("{:.1}-{:.1}", sec.start_m, sec.end_m),
                sec.speed_mps,
                format!(
                    "{:.2} ± {:.2}",
                    f.foundation_stiffness / 1e6,
                    f.stiffness_std_error / 1e6
                ),
                format!(
                    "{:.2} ± {:.2}",
                    f.foundation_damping / 1e3,
                    f.damping_std_error / 1e3
                ),
                format!("{:.1}-{:.1}", f.fit_window_hz.0, f.fit_window_hz.1),
                f.detected_peak_hz
                    .map_or_else(|| "none".to_string(), |p| format!("{p:.1}")),
                f.residual_rms_db,
                f.p2_damping_ratio,
                f.cano.map_or_else(
                    || "-".to_string(),
                    |c| format!("{:.1}", c.foundation_stiffness / 1e6)
                ),
                if f.trustworthy { "yes" } else { "NO" }
            )?;
        }
        let model_line = sections.first().map(|sec| {
            format!(
                "start (model file): k'_f = {:.2} MN/m^2, c'_f = {:.2} kN s/m^2, P2 {:.2} Hz",
                sec.fit.start_foundation_stiffness / 1e6,
                sec.fit.start_foundation_damping / 1e3,
                sec.fit.start_p2_hz
            )
        });
        if let Some(line) = model_line {
            writeln!(*s)?;
            writeln!(*s, "{line}")?;
        }
        for sec in sections {
            let f = &sec.fit;
            writeln!(
                *s,
                "section {} ({:.1}-{:.1} m): {} after {} iterations; fitted P2 {}; {} lines{}",
                sec.index,
                sec.start_m,
                sec.end_m,
                f.termination,
                f.iterations,
                f.model_p2_hz
                    .map_or_else(|| "none".to_string(), |p| format!("{p:.2} Hz")),
                f.lines_used,
                if sec.segments_excluded.is_empty() {
                    String::new()
                } else {
                    format!(", {} segment(s) excluded", sec.segments_excluded.len())
                }
            )?;
            for w in &f.warnings {
                writeln!(*s, "  warning: {w}")?;
            }
        }
        if !skipped.is_empty() {
            writeln!(*s)?;
            writeln!(*s, "skipped:")?;
            for k in skipped {
                writeln!(*s, "  {:.1}-{:.1} m: {}", k.start_m, k.end_m, k.reason)?;
            }
        }
        if !faults.is_empty() {
            writeln!(*s)?;
            writeln!(*s, "faults:")?;
            for f in faults {
                writeln!(
                    *s,
                    "  {} at {:.2}-{:.2} m (samples {}-{}): {}",
                    f.kind, f.start_m, f.end_m, f.start_index, f.end_index, f.detail
                )?;
            }
        }
        Ok(())
    }
}
