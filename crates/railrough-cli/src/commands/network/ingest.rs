//! `railrough ingest`: derive a run on the line's section grid and write it to the store.

use super::read_alignment;
use crate::commands::{
    finite_f64, model::load_model, overlap_fraction, positive_f64, print_json, Context,
};
use railrough_derive::DeriveSettings;
use railrough_store::{Direction, IngestSettings, Placement, RunMeta, Store, DEFAULT_STORE};
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Positions are line chainage in metres: a chainage_m column; else lat/lon columns matched
onto --alignment (with position_m or speed_mps in the file, the matches only fix the offset
and direction of those positions); else position_m (or integrated speed_mps, or --speed)
from --chainage-start in --direction. Sections lie on the line's fixed grid: multiples of
the section length (62 m for 30 x 4 m segments at 50 %) from --grid-origin, so every run of
the line, in either direction, fills the same sections.

The run is written to <store>/line=<LINE>/date=<DATE>/part-<RUN-ID>.parquet, atomically
(temporary file and rename); ingesting the same --run-id again replaces it.";

/// Options of `railrough ingest`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Recording (CSV) with time_s (s), accel_mps2 (m/s^2), and chainage_m (m), or
    /// position_m (m) or speed_mps (m/s), or lat/lon (degrees).
    #[arg(value_name = "RECORDING.CSV")]
    pub recording: PathBuf,

    /// Model file (TOML) with [vehicle] and [track] tables, SI units.
    #[arg(long, value_name = "PATH")]
    pub model: PathBuf,

    /// The results store folder (created if missing).
    #[arg(long, value_name = "DIR", default_value = DEFAULT_STORE)]
    pub store: PathBuf,

    /// The line the run is on.
    #[arg(long, value_name = "LINE")]
    pub line: String,

    /// The run's identifier; the same id again replaces the stored run.
    #[arg(long, value_name = "ID")]
    pub run_id: String,

    /// Date of the run, YYYY-MM-DD.
    #[arg(long, value_name = "YYYY-MM-DD")]
    pub date: String,

    /// Time of day of the run, HH:MM or HH:MM:SS (UTC), to order runs of one day.
    #[arg(long, value_name = "HH:MM:SS")]
    pub time: Option<String>,

    /// Chainage of the first sample, m (with position_m or speed_mps).
    #[arg(long, value_name = "M", value_parser = finite_f64, allow_negative_numbers = true)]
    pub chainage_start: Option<f64>,

    /// Direction of travel relative to chainage.
    #[arg(long, value_name = "DIR", value_parser = ["increasing", "decreasing"])]
    pub direction: Option<String>,

    /// The line's centreline, a GeoJSON LineString ([lon, lat] degrees; the chainage of its
    /// first point is --chainage-start, or its property chainage_start_m, or 0), to place
    /// lat/lon columns.
    #[arg(long, value_name = "LINE.GEOJSON")]
    pub alignment: Option<PathBuf>,

    /// Constant train speed in m/s, for a recording with no positions or speeds.
    #[arg(long, value_name = "M/S", value_parser = positive_f64)]
    pub speed: Option<f64>,

    /// Track, vehicle and axle/channel names, stored with the run.
    #[arg(long, value_name = "NAME")]
    pub track: Option<String>,
    #[arg(long, value_name = "NAME")]
    pub vehicle: Option<String>,
    #[arg(long, value_name = "NAME")]
    pub channel: Option<String>,

    /// Segment length in m (the section grid follows from the segment settings).
    #[arg(long, value_name = "M", default_value = "4", value_parser = positive_f64)]
    pub segment_length: f64,

    /// Segments per section.
    #[arg(long, value_name = "N", default_value_t = 30,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub segments: u32,

    /// Overlap of consecutive segments, fraction in [0, 0.95).
    #[arg(long, value_name = "FRACTION", default_value = "0.5", value_parser = overlap_fraction)]
    pub overlap: f64,

    /// Chainage of a section boundary of the line's grid, m.
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite_f64,
          allow_negative_numbers = true)]
    pub grid_origin: f64,

    /// Print a JSON summary of what was stored on standard output.
    #[arg(long)]
    pub json: bool,
}

/// Runs `railrough ingest`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let model = load_model(&args.model)?;
    let direction = args
        .direction
        .as_deref()
        .map(Direction::parse)
        .transpose()?;
    let alignment = match &args.alignment {
        Some(p) => Some(read_alignment(p, args.chainage_start)?),
        None => None,
    };
    let settings = IngestSettings {
        placement: Placement {
            chainage_start_m: args.chainage_start,
            direction,
            alignment,
            speed_mps: args.speed,
        },
        derive: DeriveSettings {
            segment_length_m: args.segment_length,
            segments: args.segments as usize,
            overlap: args.overlap,
            keep_narrowband: false,
            ..DeriveSettings::default()
        },
        grid_origin_m: args.grid_origin,
        meta: RunMeta {
            run_id: args.run_id.clone(),
            line: args.line.clone(),
            date: args.date.clone(),
            time: args.time.clone(),
            track: args.track.clone(),
            vehicle: args.vehicle.clone(),
            channel: args.channel.clone(),
            recording: args.recording.display().to_string(),
        },
    };
    let store = Store::new(&args.store);
    let report = railrough_store::ingest(&store, &args.recording, model, &settings, &mut |line| {
        ctx.progress(line)
    })?;
    if args.json {
        print_json(&report)?;
    }
    Ok(())
}
