//! Streaming: the recording (a CSV or Parquet file, by extension, or arrays in memory) is
//! read in chunks and each section is derived, identified or separated as soon as its
//! samples and faults are complete, so memory stays bounded by a few sections and a chunk
//! whatever the recording's length. The result is the whole-file loader's
//! (the test-only `recording::load` then `derive_recording`): positions are clamped to the
//! furthest point reached and faults become the same excluded runs.

use railrough_derive::{BadRange, Derivation, DeriveSettings, StreamDeriver, TrackSource};
use railrough_io::{
    ArraySource, Arrays, Chunk, Fault, FaultKind, IoError, PositionSource, ReadOptions,
    RecordingFormat, RecordingReader, SampleTimes,
};
use std::fs::File;
use std::path::Path;

use crate::error::{Error, Message};
use crate::recording::FaultReport;
use crate::Samples;

/// Where a recording comes from.
#[derive(Debug, Clone, Copy)]
pub enum Input<'a> {
    /// A CSV or Parquet file (by its extension).
    File(&'a Path),
    /// Arrays in memory.
    Samples(&'a Samples<'a>),
}

impl Input<'_> {
    /// The recording as messages and reports name it: the file's path, or "the recording".
    pub fn name(&self) -> String {
        match self {
            Input::File(p) => p.display().to_string(),
            Input::Samples(_) => "the recording".to_string(),
        }
    }

    /// The file's path as the reports give it (`None` for arrays).
    pub fn path(&self) -> Option<String> {
        match self {
            Input::File(p) => Some(p.display().to_string()),
            Input::Samples(_) => None,
        }
    }

    /// The context of a reading error: "cannot use recording <path>" or "cannot use the
    /// recording".
    fn read_context(&self) -> Message {
        match self {
            Input::File(p) => Message::text(format!("cannot use recording {}", p.display())),
            Input::Samples(_) => Message::text("cannot use the recording"),
        }
    }

    /// Opens the reader.
    fn open(&self, opts: &ReadOptions) -> Result<Source<'_>, Error> {
        let wrap = |cause| Error::Io {
            context: self.read_context(),
            cause,
        };
        match self {
            Input::File(p) => RecordingReader::open(p, opts)
                .map(Source::File)
                .map_err(wrap),
            Input::Samples(s) => {
                let arrays = s.arrays()?;
                RecordingReader::from_arrays(arrays, opts)
                    .map(Source::Arrays)
                    .map_err(wrap)
            }
        }
    }
}

/// An open reader of either kind.
enum Source<'a> {
    File(RecordingReader<File>),
    Arrays(RecordingReader<ArraySource<'a>>),
}

impl Source<'_> {
    fn sample_rate_hz(&self) -> f64 {
        match self {
            Source::File(r) => r.sample_rate_hz(),
            Source::Arrays(r) => r.sample_rate_hz(),
        }
    }

    fn position_source(&self) -> PositionSource {
        match self {
            Source::File(r) => r.position_source(),
            Source::Arrays(r) => r.position_source(),
        }
    }

    fn next_chunk(&mut self, rows: usize) -> Result<Option<Chunk>, IoError> {
        match self {
            Source::File(r) => r.next_chunk(rows),
            Source::Arrays(r) => r.next_chunk(rows),
        }
    }
}

impl<'a> Samples<'a> {
    /// The arrays as the reader takes them; errors for a missing or doubled time axis.
    fn arrays(&self) -> Result<Arrays<'a>, Error> {
        let time = match (self.time_s, self.sample_rate_hz) {
            (Some(t), None) => SampleTimes::Times(t),
            (None, Some(fs)) => {
                if !(fs.is_finite() && fs > 0.0) {
                    return Err(Error::invalid_text(format!(
                        "sample_rate_hz = {fs} is not allowed: the sample rate must be finite \
                         and greater than 0 Hz"
                    )));
                }
                SampleTimes::Rate(fs)
            }
            (None, None) => {
                return Err(Error::invalid_text(
                    "the recording has no time axis: give time_s (s) or sample_rate_hz (Hz)",
                ))
            }
            (Some(_), Some(_)) => {
                return Err(Error::invalid_text(
                    "the recording has two time axes: give time_s (s) or sample_rate_hz (Hz), \
                     not both",
                ))
            }
        };
        Ok(Arrays {
            time,
            accel_mps2: self.accel_mps2,
            position_m: self.position_m,
            speed_mps: self.speed_mps,
        })
    }
}

/// Rows read per chunk: 64 Ki rows are 2 MiB of samples, small next to a section's buffer
/// at high rates and large enough that per-chunk work (fault hand-over, section readiness)
/// costs nothing to speak of.
pub const CHUNK_ROWS: usize = 1 << 16;

/// What a streamed derivation read and held.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamStats {
    /// Data rows read.
    pub rows: usize,
    /// Chunks read.
    pub chunks: usize,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Time from the first to the last sample, s.
    pub duration_s: f64,
    /// Where positions came from.
    pub position_source: PositionSource,
    /// Format the recording was read as (`None`: arrays in memory).
    pub format: Option<RecordingFormat>,
    /// Position of the first sample, m.
    pub first_position_m: f64,
    /// End of the covered track: the last (clamped) position plus one sample interval of
    /// travel, m.
    pub covered_end_m: f64,
    /// Most samples the deriver held at once (the memory bound, in samples).
    pub peak_buffered_samples: usize,
}

/// Where a streamed derivation has got to, for progress messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Rows read so far.
    pub rows: usize,
    /// Time of the last row read, s from the first sample.
    pub elapsed_recording_s: f64,
    /// Position of the last row read, m.
    pub position_m: f64,
    /// Sections derived or skipped so far.
    pub sections: usize,
}

/// The excluded run of samples for a fault, as the whole-file loader makes it: a gap's two
/// neighbouring samples are kept but no segment may span the gap, so both are marked.
pub fn bad_range(f: &Fault) -> BadRange {
    BadRange {
        range: match f.kind {
            FaultKind::Gap | FaultKind::Jump => f.start_index..(f.end_index.max(f.start_index + 2)),
            _ => f.start_index..f.end_index,
        },
        reason: format!("{}: {}", f.kind.name(), f.detail),
    }
}

/// Most faults listed one by one in a report; the others are counted by kind and
/// summarised in one last entry, so that a flood of faults (a recording at half its rate
/// is one gap per sample) keeps memory and reports bounded. Every fault still excludes its
/// samples.
pub const MAX_LISTED_FAULTS: usize = 1000;

/// The faults of a streamed recording: the first [`MAX_LISTED_FAULTS`] as found, and a
/// count by kind of the rest.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultLog {
    listed: Vec<Fault>,
    total: usize,
    /// Unlisted faults by kind, with the lowest and highest position and index they cover.
    unlisted: std::collections::BTreeMap<&'static str, usize>,
    unlisted_span: Option<(usize, usize, f64, f64)>,
}

impl FaultLog {
    /// Adds faults, listing them while there is room.
    pub fn extend(&mut self, faults: impl IntoIterator<Item = Fault>) {
        for f in faults {
            self.total += 1;
            if self.listed.len() < MAX_LISTED_FAULTS {
                self.listed.push(f);
                continue;
            }
            *self.unlisted.entry(f.kind.name()).or_default() += 1;
            let span =
                self.unlisted_span
                    .get_or_insert((f.start_index, f.end_index, f.start_m, f.end_m));
            span.0 = span.0.min(f.start_index);
            span.1 = span.1.max(f.end_index);
            span.2 = span.2.min(f.start_m);
            span.3 = span.3.max(f.end_m);
        }
    }

    /// Every fault found, listed or not.
    pub fn len(&self) -> usize {
        self.total
    }

    /// The listed faults, ordered by start index.
    #[cfg(test)]
    pub fn listed(&self) -> &[Fault] {
        &self.listed
    }

    fn sort(&mut self) {
        self.listed
            .sort_by_key(|f| (f.start_index, f.end_index, f.kind));
    }
}

/// Faults as the JSON output reports them: the listed ones, then (past
/// [`MAX_LISTED_FAULTS`]) one entry of kind `"unlisted"` that counts the rest by kind.
pub fn fault_reports(faults: &FaultLog) -> Vec<FaultReport> {
    let mut out: Vec<FaultReport> = faults
        .listed
        .iter()
        .map(|f| FaultReport {
            kind: f.kind.name().to_string(),
            start_index: f.start_index,
            end_index: f.end_index,
            start_m: f.start_m,
            end_m: f.end_m,
            detail: f.detail.clone(),
        })
        .collect();
    if let Some((i0, i1, x0, x1)) = faults.unlisted_span {
        let counts: Vec<String> = faults
            .unlisted
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        out.push(FaultReport {
            kind: "unlisted".to_string(),
            start_index: i0,
            end_index: i1,
            start_m: x0,
            end_m: x1,
            detail: format!(
                "{} more fault(s) not listed one by one ({}); their samples are excluded \
                 like the others",
                faults.total - faults.listed.len(),
                counts.join(", ")
            ),
        });
    }
    out
}

/// Derives roughness spectra from the recording while reading it.
///
/// Reads chunks of [`CHUNK_ROWS`] rows; clamps positions that go back (reversing faults) to
/// the furthest point reached, carried across chunks; hands each chunk's faults to the
/// deriver as excluded runs with the chunk's settled index. `progress` is called after each
/// chunk. Returns the derivation, every fault (ordered by start index, as a whole read
/// orders them) and what was read.
///
/// Errors: reading errors say "cannot use recording <path>", derivation errors (no section
/// fits, none usable, a start before the recording) "cannot derive <path>".
pub fn derive_streaming(
    input: Input<'_>,
    opts: &ReadOptions,
    settings: DeriveSettings,
    track: TrackSource,
    start_m: Option<f64>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Derivation, FaultLog, StreamStats), Error> {
    derive_chunked(input, opts, settings, track, start_m, progress, CHUNK_ROWS)
}

/// [`derive_streaming`] with chunks of `chunk_rows` rows.
fn derive_chunked(
    input: Input<'_>,
    opts: &ReadOptions,
    settings: DeriveSettings,
    track: TrackSource,
    start_m: Option<f64>,
    progress: &mut dyn FnMut(&Progress),
    chunk_rows: usize,
) -> Result<(Derivation, FaultLog, StreamStats), Error> {
    let derive_error = |cause| {
        Error::derive(
            Message::text(format!("cannot derive {}", input.name())),
            cause,
        )
    };
    let source = input.open(opts)?;
    let sample_rate_hz = source.sample_rate_hz();
    let mut deriver =
        StreamDeriver::new(settings, track, start_m, sample_rate_hz).map_err(derive_error)?;
    let (faults, mut stats) = read_chunked(
        input,
        source,
        start_m,
        progress,
        chunk_rows,
        &mut |t, a, x, bad, settled| deriver.push(t, a, x, bad, settled).map_err(derive_error),
    )?;
    stats.peak_buffered_samples = deriver.peak_buffered();
    let derivation = deriver.finish().map_err(derive_error)?;
    Ok((derivation, faults, stats))
}

/// What [`read_chunked`] hands each chunk to: (time s, accel m/s^2, position m, the chunk's
/// faults as excluded runs, the settled index) -> sections completed.
pub type ChunkSink<'a> =
    dyn FnMut(&[f64], &[f64], &[f64], Vec<BadRange>, usize) -> Result<usize, Error> + 'a;

/// Opens the recording (its first rows are read, to find the sample rate) and streams it
/// through `push` ([`read_chunked`]) once `make_sink` has built the consumer for its sample
/// rate (Hz).
pub fn stream_recording<S>(
    input: Input<'_>,
    opts: &ReadOptions,
    start_m: Option<f64>,
    progress: &mut dyn FnMut(&Progress),
    make: impl FnOnce(f64) -> Result<S, Error>,
    push: impl FnMut(&mut S, &[f64], &[f64], &[f64], Vec<BadRange>, usize) -> Result<usize, Error>,
) -> Result<(S, FaultLog, StreamStats), Error> {
    let source = input.open(opts)?;
    let mut sink = make(source.sample_rate_hz())?;
    let mut push = push;
    let (faults, stats) = read_chunked(
        input,
        source,
        start_m,
        progress,
        CHUNK_ROWS,
        &mut |t, a, x, bad, settled| push(&mut sink, t, a, x, bad, settled),
    )?;
    Ok((sink, faults, stats))
}

/// Reads the recording in chunks of `chunk_rows` rows on a reader thread (one chunk
/// ahead), clamps positions that go back to the furthest point reached (carried across
/// chunks), and hands each chunk to `push` as (time, accel, position, its faults as
/// excluded runs, the settled index); `push` returns how many sections it completed.
/// Returns every fault (ordered by start index) and what was read (`peak_buffered_samples`
/// is left 0 for the caller).
fn read_chunked(
    input: Input<'_>,
    source: Source<'_>,
    start_m: Option<f64>,
    progress: &mut dyn FnMut(&Progress),
    chunk_rows: usize,
    push: &mut ChunkSink<'_>,
) -> Result<(FaultLog, StreamStats), Error> {
    let read_error = |cause| Error::Io {
        context: input.read_context(),
        cause,
    };
    let mut reader = source;
    let sample_rate_hz = reader.sample_rate_hz();
    let position_source = reader.position_source();
    let mut faults = FaultLog::default();
    let (mut first_t, mut last_t) = (f64::NAN, f64::NAN);
    let mut first_x = f64::NAN;
    // The last two (clamped) positions, for the covered end.
    let (mut prev_x, mut last_x) = (f64::NAN, f64::NAN);
    let (mut rows, mut chunks, mut sections) = (0, 0, 0);
    // Reading (parsing, fault scan, clamping) runs on its own thread, one chunk ahead of the
    // processing, so the two overlap; the channel holds one chunk, which bounds the memory
    // to three chunks beside the section buffer.
    let (tx, rx) = std::sync::mpsc::sync_channel::<Result<Chunk, IoError>>(1);
    std::thread::scope(|scope| -> Result<(), Error> {
        scope.spawn(move || {
            let mut furthest = f64::NEG_INFINITY;
            loop {
                let next = match reader.next_chunk(chunk_rows) {
                    Ok(Some(mut chunk)) => {
                        clamp_positions(&mut chunk.position_m, &mut furthest);
                        Ok(chunk)
                    }
                    Ok(None) => break,
                    Err(e) => Err(e),
                };
                let failed = next.is_err();
                // A closed channel means the processing stopped on an error.
                if tx.send(next).is_err() || failed {
                    break;
                }
            }
        });
        for next in rx {
            let mut chunk = next.map_err(read_error)?;
            let n = chunk.len();
            if rows == 0 && n > 0 {
                first_t = chunk.time_s[0];
                first_x = chunk.position_m[0];
                if let Some(a) = start_m {
                    if a < first_x {
                        return Err(Error::invalid(Message::default().option("start").and(
                            format!(
                                " {a} m lies before the recording, which starts at {first_x:.2} m"
                            ),
                        )));
                    }
                }
            }
            // The last chunk may hold no rows, only the faults still open at the end.
            if n > 0 {
                last_t = chunk.time_s[n - 1];
                prev_x = if n >= 2 {
                    chunk.position_m[n - 2]
                } else {
                    last_x
                };
                last_x = chunk.position_m[n - 1];
            }
            rows += n;
            chunks += 1;
            let bad: Vec<BadRange> = chunk.faults.iter().map(bad_range).collect();
            faults.extend(std::mem::take(&mut chunk.faults));
            sections += push(
                &chunk.time_s,
                &chunk.accel_mps2,
                &chunk.position_m,
                bad,
                chunk.settled_end,
            )?;
            progress(&Progress {
                rows,
                elapsed_recording_s: last_t - first_t,
                position_m: last_x,
                sections,
            });
        }
        Ok(())
    })?;
    faults.sort();
    let covered_end_m = if rows >= 2 {
        last_x + (last_x - prev_x)
    } else {
        last_x
    };
    let stats = StreamStats {
        rows,
        chunks,
        sample_rate_hz,
        duration_s: last_t - first_t,
        position_source,
        format: match input {
            Input::File(p) => Some(RecordingFormat::from_path(p)),
            Input::Samples(_) => None,
        },
        first_position_m: first_x,
        covered_end_m,
        peak_buffered_samples: 0,
    };
    Ok((faults, stats))
}

/// Holds positions that go back (reversing faults) at the furthest point reached so far,
/// as the whole-file loader does, carrying `furthest` across chunks.
fn clamp_positions(position_m: &mut [f64], furthest: &mut f64) {
    for x in position_m.iter_mut() {
        if *x < *furthest {
            *x = *furthest;
        } else {
            *furthest = *x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording;
    use railrough_derive::derive_recording;
    use railrough_dynamics::Model;

    /// A recording at 25.6 kHz, 20 m/s, with every fault kind (a dropout, NaNs, a clipped
    /// run, a stop, a reversing run), long enough for several sections.
    fn faulty_csv(path: &Path) {
        let fs = 25_600.0;
        let n = 5 * 62 * 1280 + 40_000;
        let mut s = String::from("time_s,accel_mps2,position_m\n");
        let (mut x, mut k) = (0.0f64, 0usize);
        for i in 0..n {
            if i == 30_000 {
                k += 40;
                x += 40.0 * 20.0 / fs;
            }
            let v = if (120_000..130_000).contains(&i) {
                0.0
            } else {
                20.0
            };
            if i > 0 {
                x += v / fs;
            }
            let pos = if (200_000..200_300).contains(&i) {
                x - 0.2
            } else {
                x
            };
            let a = match i {
                60_000..=60_099 => f64::NAN,
                90_000..=90_499 => 30.0,
                _ => (i as f64 * 0.71).sin() * 3.0 + (i as f64 * 0.013).cos(),
            };
            s.push_str(&format!("{},{a},{pos}\n", k as f64 / fs));
            k += 1;
        }
        std::fs::write(path, s).unwrap();
    }

    #[test]
    fn streaming_gives_the_whole_file_derivation_and_faults() {
        let dir = std::env::temp_dir().join(format!("railrough-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("faulty.csv");
        faulty_csv(&path);
        let track = TrackSource::Fixed(Model::table1());
        // keep_narrowband is honoured by both paths: the documents agree either way.
        for keep_narrowband in [true, false] {
            let settings = DeriveSettings {
                keep_narrowband,
                ..DeriveSettings::default()
            };

            let loaded = recording::load(&path, None).unwrap();
            let kinds: Vec<&str> = loaded.rec.faults.iter().map(|f| f.kind.name()).collect();
            for k in ["gap", "nonfinite", "clipped", "stopped", "reversing"] {
                assert!(kinds.contains(&k), "{k} missing from {kinds:?}");
            }
            let whole = derive_recording(
                &loaded.samples(),
                &loaded.bad,
                &track,
                &settings,
                None,
                &|_, _| {},
            )
            .unwrap();
            assert!(!whole.skipped.is_empty() && whole.sections.len() >= 3);
            assert!(whole
                .sections
                .iter()
                .any(|s| !s.segments_excluded.is_empty()));
            let whole_json = serde_json::to_string(&whole).unwrap();
            let whole_faults = serde_json::to_string(&loaded.fault_reports()).unwrap();

            // Chunks smaller than a section, not aligned with anything, and the default.
            for chunk in [4093, 50_000, CHUNK_ROWS] {
                let mut calls = 0;
                let (d, faults, stats) = derive_chunked(
                    Input::File(&path),
                    &ReadOptions::default(),
                    settings,
                    track.clone(),
                    None,
                    &mut |_| calls += 1,
                    chunk,
                )
                .unwrap();
                // Same samples, same arithmetic in the same order: the documents are identical.
                assert_eq!(
                    serde_json::to_string(&d).unwrap(),
                    whole_json,
                    "chunk {chunk}"
                );
                assert_eq!(
                    serde_json::to_string(&fault_reports(&faults)).unwrap(),
                    whole_faults
                );
                assert_eq!(faults.len(), faults.listed().len());
                assert_eq!(stats.rows, loaded.rec.len());
                assert_eq!(calls, stats.chunks);
                assert_eq!(
                    stats.covered_end_m.to_bits(),
                    loaded.samples().covered_end_m().to_bits()
                );
                assert_eq!(
                    stats.duration_s.to_bits(),
                    loaded.rec.duration_s().to_bits()
                );
                // Bounded: a section (62 m at 20 m/s is 79 360 samples) and a chunk, with room
                // for the section that follows.
                assert!(
                    stats.peak_buffered_samples < 2 * 79_360 + chunk,
                    "chunk {chunk}: {}",
                    stats.peak_buffered_samples
                );
            }
            let narrow = whole.sections.iter().all(|s| s.narrowband.psd.is_empty());
            assert_eq!(narrow, !keep_narrowband);
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_start_before_the_recording_is_an_error_naming_it() {
        let dir = std::env::temp_dir().join(format!("railrough-stream-s-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("short.csv");
        let mut s = String::from("time_s,accel_mps2,position_m\n");
        for i in 0..3000 {
            s.push_str(&format!(
                "{},{},{}\n",
                i as f64 / 1000.0,
                (i as f64).sin(),
                10.0 + i as f64 / 100.0
            ));
        }
        std::fs::write(&path, s).unwrap();
        let e = derive_streaming(
            Input::File(&path),
            &ReadOptions::default(),
            DeriveSettings::default(),
            TrackSource::Fixed(Model::table1()),
            Some(5.0),
            &mut |_| {},
        )
        .unwrap_err();
        assert!(e.is_input());
        let msg = e.cli_message();
        assert!(
            msg.contains("--start 5 m lies before the recording") && msg.contains("10.00"),
            "{msg}"
        );
        assert!(e.to_string().starts_with("start 5 m lies before"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
