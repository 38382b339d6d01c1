//! Rail roughness spectra from axle-box acceleration (ABA), after Carrigan & Talbot: one
//! entry point per job, on arrays in memory or on recording files (CSV, or Parquet with
//! the `parquet` feature), streamed in bounded memory.
//!
//! | job | arrays | file | report |
//! | --- | --- | --- | --- |
//! | roughness spectra per section (paper Section 2.1) | [`derive`] | [`derive_file`] | [`DeriveReport`] |
//! | track foundation from the P2 resonance (Section 4) | [`identify`] | [`identify_file`] | [`IdentifyReport`] |
//! | wheel and rail roughness separated (Section 5) | [`separate`] | [`separate_file`] | [`SeparateReport`] |
//! | several acceleration channels (left and right axle box) | | [`derive_channels_file`], [`identify_channels_file`], [`separate_channels_file`] | [`Channels`] |
//! | a simulated recording | | [`simulate_file`] | [`SimulatedRecording`] |
//! | what a model predicts (P2, \|H(f)\|, track resonances) | [`model_report`] | | [`ModelReport`] |
//! | EN 15610 spectra of a direct measurement | | [`profile_file`] | [`ProfileReport`] |
//! | ABA against a direct measurement, band by band | | [`compare_files`] | [`CompareReport`] |
//! | contact stiffness / wheel mass fitted to a direct measurement | | [`calibrate_file`] | [`CalibrateReport`] |
//! | every model-file key | [`KeysReport::new`] | | [`KeysReport`] |
//!
//! Each job takes a [`Model`] ([`load_model`], [`model_from_toml_str`],
//! [`model_from_keys`]) and its options ([`DeriveOptions`], [`IdentifyOptions`],
//! [`SeparateOptions`]: one field per option of the `railrough` command, same names in
//! snake_case, same units and defaults). A report serialises (`to_json`) to exactly the
//! JSON document `railrough <job> --json` prints; the command line is a thin face over
//! these functions, so the numbers are the same.
//!
//! Arrays go through the same reader checks, fault scan and streaming pipeline as a file:
//! [`derive`] on [`Samples`] and [`derive_file`] on the same data written as CSV give the
//! same report. Faults (dropouts, NaN runs, clipping, stops, reversing) exclude the
//! segments they touch and are listed; a section that cannot be processed is listed as
//! skipped with the reason. Whatever cannot give a result at all is an [`Error`], never a
//! panic; [`Error::is_input`] tells bad input from a failure of the machine.
//!
//! Units are SI throughout: m, s, kg, N; roughness band levels in dB re 1 um in
//! one-third-octave bands of wavelength.
//!
//! # Example
//!
//! 70 m of track at 20 m/s sampled at 25.6 kHz, held in memory: broadband noise plus a
//! 500 Hz tone, which is a 40 mm corrugation at that speed. Derived with the paper's
//! Table 1 model, the 40 mm band stands far above its neighbours:
//!
//! ```
//! use railrough::{derive, DeriveOptions, Model, Samples};
//!
//! let fs = 25_600.0; // Hz
//! let speed = 20.0; // m/s
//! let n = (70.0 / speed * fs) as usize;
//! let position: Vec<f64> = (0..n).map(|i| speed * i as f64 / fs).collect();
//! let mut state = 0x2545_f491_4f6c_dd1d_u64; // xorshift noise, uniform in [-0.5, 0.5)
//! let accel: Vec<f64> = (0..n)
//!     .map(|i| {
//!         state ^= state << 13;
//!         state ^= state >> 7;
//!         state ^= state << 17;
//!         let noise = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
//!         let t = i as f64 / fs;
//!         3.0 * (std::f64::consts::TAU * 500.0 * t).sin() + 0.1 * noise // m/s^2
//!     })
//!     .collect();
//! let samples = Samples::with_rate(&accel, fs).position(&position);
//! let report = derive(&samples, &Model::table1(), &DeriveOptions::default())?;
//!
//! let section = &report.sections[0]; // 30 x 4 m segments at 50 %: one 62 m section
//! let level = |wavelength_m: f64| {
//!     section
//!         .bands
//!         .iter()
//!         .find(|b| (b.wavelength_m / wavelength_m - 1.0).abs() < 1e-6)
//!         .map(|b| b.level_db)
//!         .expect("band resolved at 20 m/s")
//! };
//! println!(
//!     "{:.1}-{:.1} m at {:.1} m/s: {:.1} dB re 1 um in the 40 mm band",
//!     section.start_m, section.end_m, section.speed_mps, level(0.04)
//! );
//! assert!(level(0.04) > level(0.05) + 20.0 && level(0.04) > level(0.0315) + 20.0);
//! # Ok::<(), railrough::Error>(())
//! ```

// Errors carry the reader's or the pipeline's error with its values (up to about 140 bytes)
// and occur at most once per job, so they are returned unboxed.
#![allow(clippy::result_large_err)]

pub mod channels;
mod derive;
pub mod direct;
pub mod error;
#[cfg(feature = "plots")]
pub mod figures;
mod files;
mod identify;
mod identify_summary;
mod keys;
mod model;
mod model_report;
mod options;
pub mod output;
#[cfg(feature = "plots")]
pub mod plot;
mod recording;
mod report;
#[cfg(feature = "plots")]
pub mod reproduce;
mod separate;
pub mod simulate;
mod stream;
pub mod table;
mod text;

pub use channels::{
    derive_channels_file, identify_channels_file, parse_channels, separate_channels_file,
    ChannelReport, Channels,
};
pub use derive::{
    DeriveBand, DeriveModelReport, DeriveReport, DeriveSection, DeriveSettingsReport,
    TrackFileReport, TrackReport, VehicleReport, WheelSpectrumReport,
};
pub use direct::{
    calibrate_file, compare_files, profile_file, CalibrateOptions, CalibrateReport, CompareOptions,
    CompareReport, ProfileReport,
};
pub use error::{Error, Message};
pub use files::{read_track_file, read_wheel_spectrum};
pub use identify::{
    band_term_name, IdentifyModelReport, IdentifyReport, IdentifySection, IdentifySettingsReport,
    RoughnessReport, WindowReport,
};
pub use keys::{KeyReport, KeysReport};
pub use model::{load_model, model_from_keys, model_from_toml_str};
pub use model_report::{
    model_report, LayeredTrackReport, ModelReport, ModelReportOptions, P2Report, P2Wavelengths,
    ReceptancePeak, SeatResonances, TransferFeature, TransferTable,
};
#[cfg(feature = "plots")]
pub use model_report::{write_transfer_csv, write_transfer_figure};
pub use options::{ColumnsTable, DeriveOptions, IdentifyOptions, SeparateOptions};
pub use recording::FaultReport;
pub use report::{position_source, RecordingSummary};
pub use separate::{SeparateReport, SeparateSection, SeparateSettingsReport, WheelOutReport};
pub use simulate::{
    plan_simulation, simulate_file, SimulatedRecording, SimulationPlan, SimulationReport,
};
pub use stream::{Progress, StreamStats, CHUNK_ROWS, MAX_LISTED_FAULTS};

pub use railrough_derive::separate::{
    CircumferenceReport, CombRejection, ComponentBands, SeparatedNarrowband,
};
pub use railrough_derive::{
    BandLevel, ExcludedSegment, IdentifiedSection, Narrowband, SkippedSection, SleeperLine,
    SleeperPassing, WheelSpectrum,
};
pub use railrough_dynamics::{Model, RailModel, Track, Vehicle};
pub use railrough_fit::{BandTerm, CanoEstimate, FitFlags, IdentifySettings};

use std::path::Path;

/// A recording in memory: the columns of a recording file as arrays of equal length.
///
/// Times are `time_s`, or sample `i` at `i / sample_rate_hz` (give one of the two).
/// Positions are `position_m`, else the integral of `speed_mps`, else the constant
/// `speed` of the options, exactly as for a file with those columns. Bad arrays are input
/// errors: columns of different lengths, fewer than 2 samples, times that do not increase
/// uniformly, positions or speeds that are not finite (line numbers in such messages are
/// those of the same data written as CSV: the header is line 1, sample `i` is line
/// `i + 2`). NaN runs in `accel_mps2` are faults, as in a file.
#[derive(Debug, Clone, Copy, Default)]
pub struct Samples<'a> {
    /// Vertical axle-box acceleration, m/s^2 (either sign convention).
    pub accel_mps2: &'a [f64],
    /// Sample times, s, strictly increasing at a uniform rate.
    pub time_s: Option<&'a [f64]>,
    /// Sample rate, Hz (instead of `time_s`).
    pub sample_rate_hz: Option<f64>,
    /// Distance travelled along the track, m, non-decreasing.
    pub position_m: Option<&'a [f64]>,
    /// Vehicle speed per sample, m/s (used when `position_m` is absent).
    pub speed_mps: Option<&'a [f64]>,
}

impl<'a> Samples<'a> {
    /// Samples at a uniform rate (Hz); add positions or speeds with [`Samples::position`]
    /// or [`Samples::speed`], or give the options a constant speed.
    pub fn with_rate(accel_mps2: &'a [f64], sample_rate_hz: f64) -> Samples<'a> {
        Samples {
            accel_mps2,
            sample_rate_hz: Some(sample_rate_hz),
            ..Samples::default()
        }
    }

    /// Samples at the given times (s).
    pub fn with_times(accel_mps2: &'a [f64], time_s: &'a [f64]) -> Samples<'a> {
        Samples {
            accel_mps2,
            time_s: Some(time_s),
            ..Samples::default()
        }
    }

    /// With positions along the track, m.
    pub fn position(mut self, position_m: &'a [f64]) -> Samples<'a> {
        self.position_m = Some(position_m);
        self
    }

    /// With speeds per sample, m/s.
    pub fn speed(mut self, speed_mps: &'a [f64]) -> Samples<'a> {
        self.speed_mps = Some(speed_mps);
        self
    }
}

/// What a job reports while it runs (the `*_with_progress` functions); the plain functions
/// report nothing.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub enum Event<'a> {
    /// A chunk was read and processed.
    Progress(&'a Progress),
    /// Something the user should know that does not stop the job.
    Warning(&'a str),
    /// The whole recording was read: what was read and how many faults were found (all of
    /// them, also those past [`MAX_LISTED_FAULTS`]).
    Read {
        stats: &'a StreamStats,
        faults: usize,
    },
}

use stream::Input;

/// Rail roughness spectra of a recording in memory (see [`DeriveOptions`] and
/// [`DeriveReport`]).
pub fn derive(
    samples: &Samples<'_>,
    model: &Model,
    options: &DeriveOptions,
) -> Result<DeriveReport, Error> {
    derive::derive_input(Input::Samples(samples), model, options, &mut |_| {})
}

/// Rail roughness spectra of a recording file, read in chunks: its length is not limited
/// by memory.
pub fn derive_file(
    path: &Path,
    model: &Model,
    options: &DeriveOptions,
) -> Result<DeriveReport, Error> {
    derive::derive_input(Input::File(path), model, options, &mut |_| {})
}

/// [`derive`] with progress and warnings reported to `events`.
pub fn derive_with_progress(
    samples: &Samples<'_>,
    model: &Model,
    options: &DeriveOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<DeriveReport, Error> {
    derive::derive_input(Input::Samples(samples), model, options, events)
}

/// [`derive_file`] with progress and warnings reported to `events`.
pub fn derive_file_with_progress(
    path: &Path,
    model: &Model,
    options: &DeriveOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<DeriveReport, Error> {
    derive::derive_input(Input::File(path), model, options, events)
}

/// The track foundation per section of a recording in memory, identified from the P2
/// resonance; the model's foundation values are the starting point.
pub fn identify(
    samples: &Samples<'_>,
    model: &Model,
    options: &IdentifyOptions,
) -> Result<IdentifyReport, Error> {
    identify::identify_input(Input::Samples(samples), model, options, &mut |_| {}).map(|r| r.0)
}

/// [`identify`] on a recording file.
pub fn identify_file(
    path: &Path,
    model: &Model,
    options: &IdentifyOptions,
) -> Result<IdentifyReport, Error> {
    identify::identify_input(Input::File(path), model, options, &mut |_| {}).map(|r| r.0)
}

/// [`identify`] with progress reported to `events`.
pub fn identify_with_progress(
    samples: &Samples<'_>,
    model: &Model,
    options: &IdentifyOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<IdentifyReport, Error> {
    identify::identify_input(Input::Samples(samples), model, options, events).map(|r| r.0)
}

/// [`identify_file`] with progress reported to `events`; also returns the sections as
/// identified (the ABA spectrum and every candidate fit, for figures).
pub fn identify_file_with_progress(
    path: &Path,
    model: &Model,
    options: &IdentifyOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<(IdentifyReport, Vec<IdentifiedSection>), Error> {
    identify::identify_input(Input::File(path), model, options, events)
}

/// Wheel and rail roughness of a recording in memory, separated by synchronous averaging
/// over whole wheel revolutions.
pub fn separate(
    samples: &Samples<'_>,
    model: &Model,
    options: &SeparateOptions,
) -> Result<SeparateReport, Error> {
    separate::separate_input(Input::Samples(samples), model, options, &mut |_| {})
}

/// [`separate`] on a recording file.
pub fn separate_file(
    path: &Path,
    model: &Model,
    options: &SeparateOptions,
) -> Result<SeparateReport, Error> {
    separate::separate_input(Input::File(path), model, options, &mut |_| {})
}

/// [`separate`] with progress reported to `events`.
pub fn separate_with_progress(
    samples: &Samples<'_>,
    model: &Model,
    options: &SeparateOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<SeparateReport, Error> {
    separate::separate_input(Input::Samples(samples), model, options, events)
}

/// [`separate_file`] with progress reported to `events`.
pub fn separate_file_with_progress(
    path: &Path,
    model: &Model,
    options: &SeparateOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<SeparateReport, Error> {
    separate::separate_input(Input::File(path), model, options, events)
}
