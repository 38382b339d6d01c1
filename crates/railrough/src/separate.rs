//! Wheel and rail roughness separated by synchronous averaging over whole wheel
//! revolutions (paper Section 5), and the report `railrough separate --json` prints.

use crate::error::{Error, Message};
use crate::options::SeparateOptions;
use crate::recording::FaultReport;
use crate::report::{read_options, RecordingSummary};
use crate::stream::{fault_reports, stream_recording, Input};
use crate::Event;
use railrough_derive::separate::{
    separate_stream, separation_length_m, wheel_spectrum, CircumferenceReport, CombRejection,
    ComponentBands, SeparatedNarrowband, SeparatedSection, LEAK_WARNING_DB,
};
use railrough_derive::{DeriveSettings, SeparateSettings, SkippedSection, WheelSpectrum};
use railrough_dynamics::Model;
use serde::{Deserialize, Serialize};

/// The report of a separation: `railrough separate --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeparateReport {
    /// The separated sections, in track order.
    pub sections: Vec<SeparateSection>,
    /// Every stretch of the recording that is not in `sections`, with the reason (the
    /// remainder at the end included).
    pub skipped: Vec<SkippedSection>,
    /// Faults found in the recording (a section holding one is skipped).
    pub faults: Vec<FaultReport>,
    /// The settings used.
    pub settings: SeparateSettingsReport,
    /// What was read.
    pub recording: RecordingSummary,
    /// The stored wheel spectrum file, when the command line wrote one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_out: Option<WheelOutReport>,
}

/// One separated section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeparateSection {
    pub index: usize,
    /// Start of the averaged revolutions and of the spectra, m.
    pub start_m: f64,
    /// End of the averaged revolutions (start + N x C), m.
    pub end_m: f64,
    /// End of the spectra's segments, m.
    pub psd_end_m: f64,
    /// Mean speed, m/s.
    pub speed_mps: f64,
    pub revolutions: usize,
    pub samples_per_revolution: usize,
    /// The circumference used (nominal or estimated) and why.
    pub circumference: CircumferenceReport,
    pub leak_corrected: bool,
    /// Band levels (dB re 1 um) of the rail (time-domain subtraction), the wheel, the
    /// combined roughness and the rail by PSD subtraction.
    pub rail: ComponentBands,
    pub wheel: ComponentBands,
    pub combined: ComponentBands,
    pub rail_psd_subtraction: ComponentBands,
    /// Per band: broadband comb rejection (dB), wheel harmonics in the band, the
    /// non-synchronous content of the wheel estimate (dB re 1 um, and relative to the rail
    /// and wheel levels in dB) and the leak warning.
    pub comb_rejection: Vec<CombRejection>,
    /// Bands flagged by the comb diagnostic, nominal wavelength in m.
    pub leak_warnings_m: Vec<f64>,
    /// The narrowband PSDs (option `narrowband`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub narrowband: Option<SeparatedNarrowband>,
}

/// The settings of a separation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeparateSettingsReport {
    /// m
    pub segment_length_m: f64,
    pub segments: usize,
    /// Fraction of the segment length.
    pub overlap: f64,
    /// Track the spectra of one section span, m.
    pub spectrum_length_m: f64,
    /// Track one separation section spans (and the step between sections), m.
    pub section_length_m: f64,
    /// Start of the first section, m.
    pub start_m: f64,
    pub revolutions: usize,
    /// m
    pub wheel_diameter_m: f64,
    /// "model file" or "--wheel-diameter" (the option).
    pub wheel_diameter_source: String,
    /// pi x wheel_diameter_m, m.
    pub nominal_circumference_m: f64,
    pub estimate_circumference: bool,
    /// Half-width of the search as a fraction of the nominal circumference.
    pub circumference_search: f64,
    pub min_energy_gain: f64,
    pub min_peak_to_median: f64,
    pub leak_correction: bool,
    /// dB: a band is flagged when its non-synchronous content exceeds the rail level minus
    /// this much.
    pub leak_warning_db: f64,
}

/// The stored wheel spectrum file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelOutReport {
    pub path: String,
    /// Sections whose wheel levels were energy-averaged.
    pub sections_averaged: usize,
    pub bands: usize,
}

impl SeparateReport {
    /// The JSON document, as `railrough separate --json` prints it (without the final line
    /// break).
    pub fn to_json(&self) -> String {
        crate::report::to_json(self)
    }

    /// Reads a report back from its JSON.
    pub fn from_json(text: &str) -> Result<SeparateReport, Error> {
        crate::report::from_json(text, "separate")
    }

    /// The wheel spectrum to store: the energy average of the sections' wheel band levels
    /// (`None` without a separated section).
    pub fn wheel_spectrum(&self) -> Option<WheelSpectrum> {
        let sections: Vec<SeparatedSection> = self
            .sections
            .iter()
            .map(SeparateSection::as_separated)
            .collect();
        wheel_spectrum(&sections)
    }
}

impl SeparateSection {
    /// The section in the pipeline's form (for [`railrough_derive::separate`]'s functions).
    fn as_separated(&self) -> SeparatedSection {
        SeparatedSection {
            index: self.index,
            start_m: self.start_m,
            end_m: self.end_m,
            psd_end_m: self.psd_end_m,
            speed_mps: self.speed_mps,
            revolutions: self.revolutions,
            samples_per_revolution: self.samples_per_revolution,
            circumference: self.circumference.clone(),
            leak_corrected: self.leak_corrected,
            rail: self.rail.clone(),
            wheel: self.wheel.clone(),
            combined: self.combined.clone(),
            rail_psd_subtraction: self.rail_psd_subtraction.clone(),
            comb_rejection: self.comb_rejection.clone(),
            narrowband: self.narrowband.clone().unwrap_or_default(),
        }
    }
}

/// Separates wheel and rail roughness in a recording (a file or arrays).
pub(crate) fn separate_input(
    input: Input<'_>,
    model: &Model,
    options: &SeparateOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<SeparateReport, Error> {
    options.validate()?;
    model.validate().map_err(|cause| Error::Dynamics {
        context: Message::text("the model"),
        cause,
    })?;
    let (diameter, diameter_source) = match options.wheel_diameter {
        Some(d) => (d, "--wheel-diameter"),
        None => (model.vehicle.wheel_diameter, "model file"),
    };
    // The model's range for the wheel diameter, also for the option.
    railrough_dynamics::Vehicle {
        wheel_diameter: diameter,
        ..model.vehicle
    }
    .validate()
    .map_err(|cause| Error::Dynamics {
        context: Message::default().option("wheel_diameter"),
        cause,
    })?;
    let sep = SeparateSettings {
        revolutions: options.revolutions as usize,
        estimate_circumference: !options.no_estimate_circumference,
        circumference_search: options.circumference_search / 100.0,
        correct_leak: !options.no_leak_correction,
        ..SeparateSettings::for_wheel_diameter(diameter)
    };
    let settings = DeriveSettings {
        segment_length_m: options.segment_length,
        segments: options.segments as usize,
        keep_narrowband: options.narrowband,
        ..DeriveSettings::default()
    };
    let separate_error = |cause| {
        Error::derive(Message::text(format!("cannot separate {}", input.name())), cause)
    };
    let opts = read_options(options.speed);
    let (st, fault_list, stats) = stream_recording(
        input,
        &opts,
        options.start,
        &mut |p| events(Event::Progress(p)),
        |fs| separate_stream(*model, settings, sep, options.start, fs).map_err(separate_error),
        |st, t, a, x, bad, settled| st.push(t, a, x, bad, settled).map_err(separate_error),
    )?;
    if let Some(a) = options.start {
        let (first, end) = (stats.first_position_m, stats.covered_end_m);
        if a >= end {
            return Err(Error::invalid(Message::default().option("start").and(format!(
                " {a} m lies outside the recording, which covers {first:.2}-{end:.2} m"
            ))));
        }
    }
    events(Event::Read {
        stats: &stats,
        faults: fault_list.len(),
    });
    let (sections, skipped) = st.finish().map_err(separate_error)?;
    let start_m = options.start.unwrap_or(stats.first_position_m);
    Ok(SeparateReport {
        sections: sections
            .into_iter()
            .map(|s| section_report(s, options.narrowband))
            .collect(),
        skipped,
        faults: fault_reports(&fault_list),
        settings: SeparateSettingsReport {
            segment_length_m: settings.segment_length_m,
            segments: settings.segments,
            overlap: settings.overlap,
            spectrum_length_m: settings.section_length_m(),
            section_length_m: separation_length_m(&sep, &settings),
            start_m,
            revolutions: sep.revolutions,
            wheel_diameter_m: diameter,
            wheel_diameter_source: diameter_source.to_string(),
            nominal_circumference_m: sep.nominal_circumference_m,
            estimate_circumference: sep.estimate_circumference,
            circumference_search: sep.circumference_search,
            min_energy_gain: sep.min_energy_gain,
            min_peak_to_median: sep.min_peak_to_median,
            leak_correction: sep.correct_leak,
            leak_warning_db: LEAK_WARNING_DB,
        },
        recording: RecordingSummary::new(&input, &stats),
        wheel_out: None,
    })
}

fn section_report(s: SeparatedSection, narrowband: bool) -> SeparateSection {
    let leak_warnings_m = s
        .comb_rejection
        .iter()
        .filter(|c| c.leak_warning)
        .map(|c| c.wavelength_m)
        .collect();
    SeparateSection {
        index: s.index,
        start_m: s.start_m,
        end_m: s.end_m,
        psd_end_m: s.psd_end_m,
        speed_mps: s.speed_mps,
        revolutions: s.revolutions,
        samples_per_revolution: s.samples_per_revolution,
        circumference: s.circumference,
        leak_corrected: s.leak_corrected,
        rail: s.rail,
        wheel: s.wheel,
        combined: s.combined,
        rail_psd_subtraction: s.rail_psd_subtraction,
        comb_rejection: s.comb_rejection,
        leak_warnings_m,
        narrowband: narrowband.then_some(s.narrowband),
    }
}
