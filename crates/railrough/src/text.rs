//! The text reports of `railrough derive` and `railrough separate` (without `--json`):
//! per section the band table and notes, then a summary of the sections, the skipped
//! stretches and the faults.

use crate::{DeriveBand, DeriveReport, DeriveSection, FaultReport, SeparateReport, SkippedSection};
use std::fmt::Write as _;

/// The name a report shows for a recording or model that came from memory, not a file.
const IN_MEMORY: &str = "(in memory)";

impl DeriveReport {
    /// The text report of `railrough derive` for one channel: each section's bands against
    /// the ISO 3095:2013 limit (dB re 1 um), with the wheel and sleeper-passing corrections
    /// and excluded segments, then the summary, skipped stretches and faults.
    pub fn summary_text(&self) -> String {
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = write_derive(&mut s, self);
        s
    }
}

impl SeparateReport {
    /// The text report of `railrough separate` for one channel computed with the model file
    /// `model_name`: each section's circumference and rail, wheel and combined band levels
    /// (dB re 1 um), the narrowband PSDs when the report keeps them, then the summary,
    /// skipped stretches and faults.
    pub fn summary_text(&self, model_name: &str) -> String {
        let mut s = String::new();
        let _ = write_separate(&mut s, self, model_name);
        s
    }
}

/// Number of bands above the limit, and the largest exceedance with its wavelength.
fn exceedances(bands: &[DeriveBand]) -> (usize, Option<(f64, f64)>) {
    let above = bands
        .iter()
        .filter(|b| b.exceedance_db.is_some_and(|e| e > 0.0))
        .count();
    let max = bands
        .iter()
        .filter_map(|b| b.exceedance_db.map(|e| (b.wavelength_m, e)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    (above, max)
}

fn fmt_opt(v: Option<f64>, width: usize, signed: bool) -> String {
    match v {
        Some(x) if signed => format!("{x:>+width$.2}"),
        Some(x) => format!("{x:>width$.2}"),
        None => format!("{:>width$}", "-"),
    }
}

fn write_derive(s: &mut String, d: &DeriveReport) -> std::fmt::Result {
    let st = &d.settings;
    let faults: &[FaultReport] = &d.faults;
    writeln!(
        s,
        "recording: {}   model: {}",
        d.recording.path.as_deref().unwrap_or(IN_MEMORY),
        d.model.path.as_deref().unwrap_or(IN_MEMORY)
    )?;
    writeln!(
        s,
        "sections of {} x {} m segments at {:.0} % overlap ({:.2} m) from {:.2} m; \
         levels in dB re 1 um, limit ISO 3095:2013",
        st.segments,
        st.segment_length_m,
        st.overlap * 100.0,
        st.section_length_m,
        st.start_m
    )?;
    let mut summary = Vec::new();
    for sec in &d.sections {
        let wheel = sec.bands.iter().any(|b| b.combined_level_db.is_some());
        writeln!(s)?;
        writeln!(
            s,
            "section {}: {:.2}-{:.2} m, {:.2} m/s (segments {:.2}-{:.2} m/s), {}/{} segments, \
             track: {} (k'_f = {:.4e} N/m^2, c'_f = {:.4e} N s/m^2)",
            sec.index,
            sec.start_m,
            sec.end_m,
            sec.speed_mps,
            sec.speed_min_mps,
            sec.speed_max_mps,
            sec.segments_used,
            st.segments,
            sec.track_source,
            sec.foundation_stiffness,
            sec.foundation_damping
        )?;
        if wheel {
            writeln!(
                s,
                "  {:>14}  {:>10}  {:>10}  {:>15}  {:>13}  {:>10}",
                "wavelength (m)",
                "level (dB)",
                "limit (dB)",
                "exceedance (dB)",
                "combined (dB)",
                "wheel (dB)"
            )?;
        } else {
            writeln!(
                s,
                "  {:>14}  {:>10}  {:>10}  {:>15}",
                "wavelength (m)", "level (dB)", "limit (dB)", "exceedance (dB)"
            )?;
        }
        for b in &sec.bands {
            let mark = if b.exceedance_db.is_some_and(|e| e > 0.0) {
                " *"
            } else {
                "  "
            };
            write!(
                s,
                "  {:>14}  {:>10.2}  {}  {}{mark}",
                b.wavelength_m,
                b.level_db,
                fmt_opt(b.limit_db, 10, false),
                fmt_opt(b.exceedance_db, 15, true)
            )?;
            if let Some(combined) = b.combined_level_db {
                write!(
                    s,
                    "  {:>13.2}  {}{}",
                    combined,
                    fmt_opt(b.wheel_level_db.flatten(), 10, false),
                    if b.wheel_floored == Some(true) {
                        " (wheel dominates: floor)"
                    } else {
                        ""
                    }
                )?;
            }
            if let Some(r) = b.sleeper_passing_removed_db {
                write!(s, "  sleeper passing: {r:+.2} dB removed")?;
            }
            writeln!(s)?;
        }
        if let Some(sp) = sec
            .sleeper_passing
            .as_ref()
            .filter(|sp| !sp.lines.is_empty())
        {
            let lines: Vec<String> = sp
                .lines
                .iter()
                .map(|l| format!("{:.4} m", l.wavelength_m))
                .collect();
            writeln!(
                s,
                "  sleeper passing (spacing {} m): lines at {} subtracted",
                sp.spacing_m,
                lines.join(", ")
            )?;
        }
        for e in &sec.segments_excluded {
            writeln!(
                s,
                "  excluded segment {} ({:.2}-{:.2} m): {}",
                e.index, e.start_m, e.end_m, e.reason
            )?;
        }
        if let Some(nb) = &sec.narrowband {
            writeln!(
                s,
                "  narrowband roughness PSD (before any wheel subtraction), line spacing {} cycles/m:",
                nb.dk_cpm
            )?;
            writeln!(
                s,
                "  {:>14}  {:>22}",
                "wavelength (m)", "PSD (m^2/(cycle/m))"
            )?;
            for (w, p) in nb.wavelength_m.iter().zip(&nb.psd) {
                writeln!(s, "  {w:>14.6}  {p:>22.6e}")?;
            }
        }
        summary.push(section_summary(sec, wheel));
    }
    write_summary(
        s,
        &summary,
        &d.skipped,
        "faults in the recording (their segments are excluded):",
        faults,
    )?;
    Ok(())
}

fn section_summary(sec: &DeriveSection, wheel: bool) -> String {
    let (above, max) = exceedances(&sec.bands);
    let range = match (sec.bands.first(), sec.bands.last()) {
        (Some(a), Some(b)) => format!("{} m to {} m", a.wavelength_m, b.wavelength_m),
        _ => "none".into(),
    };
    let limit = match max {
        Some((w, e)) if above > 0 => {
            format!("{above} above the limit, largest {e:+.2} dB at {w} m")
        }
        Some((w, e)) => format!("none above the limit (closest {e:+.2} dB at {w} m)"),
        None => "no band with a limit".into(),
    };
    format!(
        "section {} ({:.2}-{:.2} m, {:.2} m/s): {} bands ({range}){}, {limit}",
        sec.index,
        sec.start_m,
        sec.end_m,
        sec.speed_mps,
        sec.bands.len(),
        if wheel { ", wheel subtracted" } else { "" }
    )
}

fn write_separate(s: &mut String, d: &SeparateReport, model_name: &str) -> std::fmt::Result {
    let st = &d.settings;
    writeln!(
        s,
        "recording: {}   model: {}",
        d.recording.path.as_deref().unwrap_or(IN_MEMORY),
        model_name
    )?;
    writeln!(
        s,
        "sections of {} revolutions (nominal circumference {:.4} m, wheel diameter from the {}), \
         {:.2} m each from {:.2} m; spectra over {} x {} m segments ({:.2} m); levels in dB re \
         1 um{}",
        st.revolutions,
        st.nominal_circumference_m,
        st.wheel_diameter_source,
        st.section_length_m,
        st.start_m,
        st.segments,
        st.segment_length_m,
        st.spectrum_length_m,
        if st.leak_correction {
            ", corrected for the comb leak"
        } else {
            ", uncorrected"
        }
    )?;
    let mut summary = Vec::new();
    for sec in &d.sections {
        let c = &sec.circumference;
        writeln!(s)?;
        writeln!(
            s,
            "section {}: {:.2}-{:.2} m (spectra to {:.2} m), {:.2} m/s, {} points per revolution",
            sec.index,
            sec.start_m,
            sec.end_m,
            sec.psd_end_m,
            sec.speed_mps,
            sec.samples_per_revolution
        )?;
        writeln!(
            s,
            "  circumference: nominal {:.5} m, estimated {}, used {:.5} m ({})",
            c.nominal_m,
            c.estimated_m
                .map_or("-".to_string(), |e| format!("{e:.5} m")),
            c.used_m,
            c.decision
        )?;
        writeln!(
            s,
            "  {:>14}  {:>9}  {:>9}  {:>9}  {:>9}  {:>9}  {:>13}",
            "wavelength (m)", "rail", "wheel", "combined", "rail PSD", "limit", "nonsync-rail"
        )?;
        for i in 0..sec.rail.bands.len() {
            let r = &sec.rail.bands[i];
            let cr = &sec.comb_rejection[i];
            writeln!(
                s,
                "  {:>14}  {:>9.2}  {:>9.2}  {:>9.2}  {:>9.2}  {}  {:>13.1}{}",
                r.wavelength_m,
                r.level_db,
                sec.wheel.bands[i].level_db,
                sec.combined.bands[i].level_db,
                sec.rail_psd_subtraction.bands[i].level_db,
                fmt_opt(r.limit_db, 9, false),
                cr.nonsync_minus_rail_db,
                if cr.leak_warning { " !" } else { "" }
            )?;
        }
        if !sec.wheel.floored_m.is_empty() {
            writeln!(
                s,
                "  wheel not measurable (mostly rail leak; level is an upper bound) in the \
                 {} m band(s)",
                metres_list(&sec.wheel.floored_m)
            )?;
        }
        let flagged = &sec.leak_warnings_m;
        if !flagged.is_empty() {
            writeln!(
                s,
                "  ! rail content close to a wheel harmonic was probably taken for wheel \
                 roughness in the {} m band(s): the rail levels there are low",
                metres_list(flagged)
            )?;
        }
        if let Some(nb) = &sec.narrowband {
            writeln!(
                s,
                "  narrowband roughness PSDs (as derived), line spacing {} cycles/m, m^2/(cycle/m):",
                nb.dk_cpm
            )?;
            writeln!(
                s,
                "  {:>14}  {:>12}  {:>12}  {:>12}  {:>12}",
                "wavelength (m)", "rail", "wheel", "combined", "rail PSD"
            )?;
            for j in 0..nb.wavelength_m.len() {
                writeln!(
                    s,
                    "  {:>14.6}  {:>12.4e}  {:>12.4e}  {:>12.4e}  {:>12.4e}",
                    nb.wavelength_m[j],
                    nb.rail[j],
                    nb.wheel[j],
                    nb.combined[j],
                    nb.rail_psd_subtraction[j]
                )?;
            }
        }
        let line = format!(
            "section {} ({:.2}-{:.2} m): circumference {:.5} m ({}), {} bands, {} flagged",
            sec.index,
            sec.start_m,
            sec.end_m,
            c.used_m,
            if c.used_estimate {
                "estimated"
            } else {
                "nominal"
            },
            sec.rail.bands.len(),
            flagged.len()
        );
        summary.push(line);
    }
    write_summary(
        s,
        &summary,
        &d.skipped,
        "faults in the recording (their sections are skipped):",
        &d.faults,
    )?;
    Ok(())
}

/// Wavelengths for a text line: `0.8, 0.63`.
fn metres_list(wavelengths_m: &[f64]) -> String {
    wavelengths_m
        .iter()
        .map(|w| format!("{w}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn write_summary(
    s: &mut String,
    section_lines: &[String],
    skipped: &[SkippedSection],
    fault_heading: &str,
    faults: &[FaultReport],
) -> std::fmt::Result {
    writeln!(s)?;
    writeln!(s, "summary:")?;
    for line in section_lines {
        writeln!(s, "  {line}")?;
    }
    for k in skipped {
        writeln!(
            s,
            "  skipped {:.2}-{:.2} m ({:.2} m): {}",
            k.start_m, k.end_m, k.length_m, k.reason
        )?;
    }
    if !faults.is_empty() {
        writeln!(s, "{fault_heading}")?;
        for f in faults {
            writeln!(
                s,
                "  {} samples {}-{} ({:.2}-{:.2} m): {}",
                f.kind, f.start_index, f.end_index, f.start_m, f.end_m, f.detail
            )?;
        }
    }
    Ok(())
}
