//! Faults inside an otherwise usable recording: dropouts, NaN runs, clipping, stops,
//! reversing.
//!
//! A fault marks a run of samples (and the stretch of track under them) that the pipeline
//! must exclude; the rest of the recording stays usable. See the crate docs for which
//! conditions are faults and which are fatal errors.

use std::collections::VecDeque;

use serde::Serialize;

use crate::error::{short, IoError};
use crate::recording::Recording;

/// What is wrong with a run of samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultKind {
    /// A time gap (dropout): an interval longer than [`FaultOptions::gap_factor`] times the
    /// sample interval. The two samples around the gap are kept, but no segment may span
    /// the gap.
    Gap,
    /// Acceleration samples that are NaN, infinite, or larger in magnitude than
    /// [`MAX_ACCEL_MPS2`] (no accelerometer reads that; squared and summed over a segment,
    /// such values overflow the spectrum).
    NonFinite,
    /// Acceleration stuck at one value for at least [`FaultOptions::clip_min_run`] samples
    /// (saturation, or a sensor that stopped updating).
    Clipped,
    /// Speed below [`FaultOptions::stop_speed_mps`], averaged over the trailing
    /// [`FaultOptions::stop_window_s`]: a stop or near-stop. The run starts a window before
    /// the mean first falls below the threshold (the mean lags a sudden stop by up to a
    /// window) and ends where the mean is back above it (which lags the restart), so it
    /// covers the whole stop.
    Stopped,
    /// Position below the largest position reached before (the vehicle reversed, or the
    /// position signal jumped back): the track under these samples was already covered.
    Reversing,
    /// A forward step in position between two samples that no train makes: faster than
    /// [`JUMP_SPEED_MPS`] over the interval and longer than [`JUMP_MIN_M`] (an odometer
    /// reset, a corrupted value). Like a gap, the two samples around it are kept but no
    /// segment may span it; the detail gives its size.
    Jump,
}

/// Acceleration magnitudes above this (m/s^2, about 100 000 g, far beyond any
/// accelerometer's range) are a [`FaultKind::NonFinite`] fault.
pub const MAX_ACCEL_MPS2: f64 = 1e6;

/// Forward position steps faster than this (m/s, 720 km/h: above any train's speed) are a
/// [`FaultKind::Jump`].
pub const JUMP_SPEED_MPS: f64 = 200.0;

/// Forward position steps shorter than this (m) are never a jump: at high sample rates a
/// quantised position (1 mm steps) can step faster than [`JUMP_SPEED_MPS`] between two
/// samples, and steps this short cannot misplace a segment.
pub const JUMP_MIN_M: f64 = 0.05;

impl FaultKind {
    /// The lowercase name used in reports (`gap`, `nonfinite`, `clipped`, `stopped`,
    /// `reversing`, `jump`).
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Gap => "gap",
            FaultKind::NonFinite => "nonfinite",
            FaultKind::Clipped => "clipped",
            FaultKind::Stopped => "stopped",
            FaultKind::Reversing => "reversing",
            FaultKind::Jump => "jump",
        }
    }
}

/// One fault: the samples `start_index..end_index` (0-based row indices, end exclusive)
/// and the stretch of track `start_m..=end_m` under them are affected.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fault {
    pub kind: FaultKind,
    /// First affected sample (0-based index of the data row).
    pub start_index: usize,
    /// One past the last affected sample.
    pub end_index: usize,
    /// Lowest track position affected, m. For a gap: the position before the gap.
    pub start_m: f64,
    /// Highest track position affected, m. For a gap: the position after the gap.
    pub end_m: f64,
    /// A one-line description with the values involved.
    pub detail: String,
}

/// Thresholds of fault detection.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultOptions {
    /// An interval longer than this many sample intervals is a gap. Default 1.5: half a
    /// missing sample is far beyond any timing jitter a logger has.
    pub gap_factor: f64,
    /// This many identical consecutive acceleration values or more are a clipped run.
    /// Default 8: a quantised but live accelerometer signal does not repeat one value 8
    /// times at the sample rates ABA is recorded at, while saturation holds for far longer.
    pub clip_min_run: usize,
    /// Speeds below this are a stop, m/s. Default 0.5 m/s (1.8 km/h, below walking pace):
    /// ABA scales with speed squared, so there it is ~60 dB below its level at 20 m/s.
    pub stop_speed_mps: f64,
    /// The speed compared with `stop_speed_mps` is the mean over this trailing window, s.
    /// Default 0.1 s, long enough to average out position quantisation (1 mm steps at
    /// 0.5 m/s are 50 steps) and short next to a stop.
    pub stop_window_s: f64,
}

impl Default for FaultOptions {
    fn default() -> Self {
        FaultOptions {
            gap_factor: 1.5,
            clip_min_run: 8,
            stop_speed_mps: 0.5,
            stop_window_s: 0.1,
        }
    }
}

impl FaultOptions {
    /// Checks that every threshold is in its allowed range.
    pub fn validate(&self) -> Result<(), IoError> {
        if !(self.gap_factor.is_finite() && self.gap_factor > 1.0) {
            return Err(IoError::InvalidOption {
                option: "gap_factor",
                value: self.gap_factor,
                allowed: "> 1 and finite",
            });
        }
        if self.clip_min_run < 2 {
            return Err(IoError::InvalidOption {
                option: "clip_min_run",
                value: self.clip_min_run as f64,
                allowed: ">= 2 samples",
            });
        }
        if !(self.stop_speed_mps.is_finite() && self.stop_speed_mps >= 0.0) {
            return Err(IoError::InvalidOption {
                option: "stop_speed_mps",
                value: self.stop_speed_mps,
                allowed: ">= 0 m/s and finite",
            });
        }
        if !(self.stop_window_s.is_finite() && self.stop_window_s >= 0.0) {
            return Err(IoError::InvalidOption {
                option: "stop_window_s",
                value: self.stop_window_s,
                allowed: ">= 0 s and finite",
            });
        }
        Ok(())
    }
}

#[derive(Debug, Clone)]
struct Run {
    start: usize,
    start_m: f64,
    last_m: f64,
}

#[derive(Debug, Clone)]
struct ClipRun {
    start: usize,
    bits: u64,
    value: f64,
    start_m: f64,
    last_m: f64,
}

#[derive(Debug, Clone)]
struct ReverseRun {
    start: usize,
    min_m: f64,
}

/// Finds faults sample by sample, so that a streamed recording is scanned with bounded
/// memory (a trailing window of `stop_window_s`).
///
/// Push samples in order with [`FaultScanner::push`]; collect the faults that have ended with
/// [`FaultScanner::take_faults`]; [`FaultScanner::finish`] ends the open runs. Time and
/// position are expected finite and time strictly increasing, as the readers guarantee.
#[derive(Debug, Clone)]
pub struct FaultScanner {
    opts: FaultOptions,
    dt: f64,
    window: usize,
    index: usize,
    prev_t: f64,
    history: VecDeque<(f64, f64)>,
    nonfinite: Option<Run>,
    clip: Option<ClipRun>,
    stop: Option<Run>,
    stop_min_speed: f64,
    reverse: Option<ReverseRun>,
    running_max_m: f64,
    moved: bool,
    done: Vec<Fault>,
}

impl FaultScanner {
    /// A scanner for a recording with the nominal sample interval `sample_interval_s` (s).
    ///
    /// Fails when an option is out of range or the interval is not > 0 and finite.
    pub fn new(sample_interval_s: f64, opts: FaultOptions) -> Result<FaultScanner, IoError> {
        opts.validate()?;
        if !(sample_interval_s.is_finite() && sample_interval_s > 0.0) {
            return Err(IoError::InvalidOption {
                option: "sample_interval_s",
                value: sample_interval_s,
                allowed: "> 0 s and finite",
            });
        }
        // At least one sample back, so that a speed exists from the second sample on.
        let window = ((opts.stop_window_s / sample_interval_s).round() as usize).max(1);
        Ok(FaultScanner {
            opts,
            dt: sample_interval_s,
            window,
            index: 0,
            prev_t: f64::NAN,
            history: VecDeque::with_capacity(window + 1),
            nonfinite: None,
            clip: None,
            stop: None,
            stop_min_speed: f64::INFINITY,
            reverse: None,
            running_max_m: f64::NEG_INFINITY,
            moved: false,
            done: Vec::new(),
        })
    }

    /// The gap threshold, s: intervals longer than this are [`FaultKind::Gap`].
    pub fn gap_threshold_s(&self) -> f64 {
        self.opts.gap_factor * self.dt
    }

    /// Number of samples pushed so far.
    pub fn samples(&self) -> usize {
        self.index
    }

    /// Whether any sample so far had a (windowed) speed at or above the stop speed.
    pub fn has_moved(&self) -> bool {
        self.moved
    }

    /// Every fault touching a sample before this index has been found (returned by
    /// [`FaultScanner::take_faults`] or waiting there); samples from here on may still
    /// turn out to belong to a fault that is not over yet.
    pub fn settled_end(&self) -> usize {
        // A stop that opens at the next sample starts a window before it.
        let mut end = self.index.saturating_sub(self.window);
        for start in [
            self.nonfinite.as_ref().map(|r| r.start),
            self.clip.as_ref().map(|r| r.start),
            self.stop.as_ref().map(|r| r.start),
            self.reverse.as_ref().map(|r| r.start),
        ]
        .into_iter()
        .flatten()
        {
            end = end.min(start);
        }
        end
    }

    /// Scans the next sample: time (s), acceleration (m/s^2), position (m).
    pub fn push(&mut self, time_s: f64, accel_mps2: f64, position_m: f64) {
        let i = self.index;
        self.gap(i, time_s, position_m);
        self.nonfinite(i, accel_mps2, position_m);
        self.clipped(i, accel_mps2, position_m);
        self.jump(i, time_s, position_m);
        self.reversing(i, position_m);
        self.stopped(i, time_s, position_m);
        self.prev_t = time_s;
        self.index += 1;
    }

    /// Scans consecutive samples: the same faults, in the same state, as pushing them one
    /// by one with [`FaultScanner::push`], but each check runs over the whole slice in its
    /// own loop, which is several times faster on long runs of clean samples. The slices
    /// must have the same length (the shortest one's is used otherwise).
    pub fn push_slices(&mut self, time_s: &[f64], accel_mps2: &[f64], position_m: &[f64]) {
        let n = time_s.len().min(accel_mps2.len()).min(position_m.len());
        if n == 0 {
            return;
        }
        let (t, a, x) = (&time_s[..n], &accel_mps2[..n], &position_m[..n]);
        let base = self.index;
        self.gaps(base, t, x);
        self.nonfinite_runs(base, a, x);
        self.clipped_runs(base, a, x);
        self.jumps_and_reversing(base, t, x);
        self.stops(base, t, x);
        self.prev_t = t[n - 1];
        self.index += n;
    }

    /// [`FaultScanner::gap`] over a slice starting at sample `base`.
    fn gaps(&mut self, base: usize, t: &[f64], x: &[f64]) {
        let threshold = self.gap_threshold_s();
        let mut prev_t = self.prev_t;
        let mut prev_x = self.history.back().map(|&(_, px)| px);
        for (j, (&tj, &xj)) in t.iter().zip(x).enumerate() {
            // The first sample of the recording has no interval (NaN compares false).
            if tj - prev_t > threshold && base + j > 0 {
                let fault = gap_fault(base + j, self.dt, prev_t, tj, prev_x.unwrap_or(xj), xj);
                self.done.push(fault);
            }
            prev_t = tj;
            prev_x = Some(xj);
        }
    }

    /// [`FaultScanner::nonfinite`] over a slice starting at sample `base`.
    fn nonfinite_runs(&mut self, base: usize, a: &[f64], x: &[f64]) {
        let bad = |v: f64| !v.is_finite() || v.abs() > MAX_ACCEL_MPS2;
        let mut j = 0;
        let n = a.len();
        while j < n {
            if self.nonfinite.is_none() {
                // Clean samples: nothing to do until the next bad one.
                match a[j..].iter().position(|&v| bad(v)) {
                    Some(k) => j += k,
                    None => return,
                }
                self.nonfinite = Some(Run {
                    start: base + j,
                    start_m: x[j],
                    last_m: x[j],
                });
                j += 1;
                continue;
            }
            let end = a[j..].iter().position(|&v| !bad(v)).map_or(n, |k| j + k);
            if let Some(run) = &mut self.nonfinite {
                if end > j {
                    run.last_m = x[end - 1];
                }
            }
            if end == n {
                return;
            }
            if let Some(run) = self.nonfinite.take() {
                self.done.push(nonfinite_fault(run, base + end));
            }
            j = end + 1;
        }
    }

    /// [`FaultScanner::clipped`] over a slice starting at sample `base`.
    fn clipped_runs(&mut self, base: usize, a: &[f64], x: &[f64]) {
        let min_run = self.opts.clip_min_run;
        let mut run = self.clip.take();
        for (j, &v) in a.iter().enumerate() {
            if let Some(r) = &run {
                if v.is_finite() && v.to_bits() == r.bits {
                    continue;
                }
            }
            let i = base + j;
            if let Some(mut r) = run.take() {
                // The run held the previous sample (every sample joins or starts a run,
                // or ends the open one).
                if j > 0 {
                    r.last_m = x[j - 1];
                }
                if i - r.start >= min_run {
                    self.done.push(clip_fault(r, i));
                }
            }
            if v.is_finite() {
                run = Some(ClipRun {
                    start: i,
                    bits: v.to_bits(),
                    value: v,
                    start_m: x[j],
                    last_m: x[j],
                });
            }
        }
        if let (Some(r), Some(&last)) = (&mut run, x.last()) {
            r.last_m = last;
        }
        self.clip = run;
    }

    /// [`FaultScanner::jump`] and [`FaultScanner::reversing`] (which share the running
    /// maximum) over a slice starting at sample `base`.
    fn jumps_and_reversing(&mut self, base: usize, t: &[f64], x: &[f64]) {
        let mut prev_t = self.prev_t;
        for (j, (&tj, &xj)) in t.iter().zip(x).enumerate() {
            let i = base + j;
            let from = self.running_max_m;
            if i > 0 && from.is_finite() {
                let step = xj - from;
                if step > JUMP_MIN_M && step > JUMP_SPEED_MPS * (tj - prev_t) {
                    self.done.push(jump_fault(i, prev_t, tj, from, xj));
                }
            }
            if xj < from {
                match &mut self.reverse {
                    Some(run) => run.min_m = run.min_m.min(xj),
                    None => {
                        self.reverse = Some(ReverseRun {
                            start: i,
                            min_m: xj,
                        })
                    }
                }
            } else {
                if let Some(run) = self.reverse.take() {
                    self.done.push(reverse_fault(run, i, from));
                }
                self.running_max_m = xj;
            }
            prev_t = tj;
        }
    }

    /// [`FaultScanner::stopped`] over a slice starting at sample `base`: the trailing
    /// window is the carried history followed by the slice.
    fn stops(&mut self, base: usize, t: &[f64], x: &[f64]) {
        let h0 = self.history.len();
        let (ht, hx): (Vec<f64>, Vec<f64>) = self.history.iter().copied().unzip();
        let at = |c: usize| -> (f64, f64) {
            if c < h0 {
                (ht[c], hx[c])
            } else {
                (t[c - h0], x[c - h0])
            }
        };
        let window = self.window;
        let stop_speed = self.opts.stop_speed_mps;
        for j in 0..t.len() {
            let c = h0 + j;
            // The history holds the last `window` samples, fewer at the start.
            let held = c.min(window);
            if held == 0 {
                continue;
            }
            let (t0, x0) = at(c - held);
            let (tj, xj) = (t[j], x[j]);
            let speed = (xj - x0) / (tj - t0);
            let stopped = speed.is_nan() || speed < stop_speed;
            if stopped {
                self.stop_min_speed = self.stop_min_speed.min(speed);
                match &mut self.stop {
                    Some(run) => run.last_m = xj,
                    None => {
                        self.stop = Some(Run {
                            start: base + j - held,
                            start_m: x0,
                            last_m: xj,
                        })
                    }
                }
            } else {
                self.moved = true;
                if let Some(run) = self.stop.take() {
                    let fault = stop_fault(run, base + j, self.stop_min_speed, stop_speed);
                    self.done.push(fault);
                    self.stop_min_speed = f64::INFINITY;
                }
            }
        }
        // Keep the last `window` samples of history and slice.
        let total = h0 + t.len();
        let keep_from = total.saturating_sub(window);
        let mut history = VecDeque::with_capacity(window + 1);
        history.extend((keep_from..total).map(at));
        self.history = history;
    }

    fn gap(&mut self, i: usize, t: f64, x: f64) {
        if i == 0 {
            return;
        }
        if t - self.prev_t > self.gap_threshold_s() {
            let prev_x = self.history.back().map_or(x, |&(_, px)| px);
            let fault = gap_fault(i, self.dt, self.prev_t, t, prev_x, x);
            self.done.push(fault);
        }
    }

    fn jump(&mut self, i: usize, t: f64, x: f64) {
        if i == 0 || !self.running_max_m.is_finite() {
            return;
        }
        let from = self.running_max_m;
        let step = x - from;
        let interval = t - self.prev_t;
        if step > JUMP_MIN_M && step > JUMP_SPEED_MPS * interval {
            self.done.push(jump_fault(i, self.prev_t, t, from, x));
        }
    }

    fn nonfinite(&mut self, i: usize, a: f64, x: f64) {
        // NaN and infinities are not finite; finite values beyond the bound join them.
        if !a.is_finite() || a.abs() > MAX_ACCEL_MPS2 {
            match &mut self.nonfinite {
                Some(run) => run.last_m = x,
                None => {
                    self.nonfinite = Some(Run {
                        start: i,
                        start_m: x,
                        last_m: x,
                    })
                }
            }
        } else if let Some(run) = self.nonfinite.take() {
            self.done.push(nonfinite_fault(run, i));
        }
    }

    fn clipped(&mut self, i: usize, a: f64, x: f64) {
        if let Some(run) = &mut self.clip {
            if a.is_finite() && a.to_bits() == run.bits {
                run.last_m = x;
                return;
            }
        }
        if let Some(run) = self.clip.take() {
            if i - run.start >= self.opts.clip_min_run {
                self.done.push(clip_fault(run, i));
            }
        }
        if a.is_finite() {
            self.clip = Some(ClipRun {
                start: i,
                bits: a.to_bits(),
                value: a,
                start_m: x,
                last_m: x,
            });
        }
    }

    fn reversing(&mut self, i: usize, x: f64) {
        if x < self.running_max_m {
            match &mut self.reverse {
                Some(run) => run.min_m = run.min_m.min(x),
                None => self.reverse = Some(ReverseRun { start: i, min_m: x }),
            }
        } else {
            if let Some(run) = self.reverse.take() {
                self.done.push(reverse_fault(run, i, self.running_max_m));
            }
            self.running_max_m = x;
        }
    }

    fn stopped(&mut self, i: usize, t: f64, x: f64) {
        if let Some(&(t0, x0)) = self.history.front() {
            let speed = (x - x0) / (t - t0);
            // NaN compares as stopped: a speed that cannot be computed is no evidence of
            // motion.
            let stopped = speed.is_nan() || speed < self.opts.stop_speed_mps;
            if stopped {
                self.stop_min_speed = self.stop_min_speed.min(speed);
                match &mut self.stop {
                    Some(run) => run.last_m = x,
                    None => {
                        // The trailing mean falls below the threshold up to a window after
                        // the vehicle does (a window after a sudden stop), so the run
                        // starts at the window's first sample, which is also the first
                        // sample of the recording when the recording starts standing.
                        self.stop = Some(Run {
                            start: i - (self.history.len()),
                            start_m: x0,
                            last_m: x,
                        });
                    }
                }
            } else {
                self.moved = true;
                if let Some(run) = self.stop.take() {
                    let fault = stop_fault(run, i, self.stop_min_speed, self.opts.stop_speed_mps);
                    self.done.push(fault);
                    self.stop_min_speed = f64::INFINITY;
                }
            }
        }
        self.history.push_back((t, x));
        if self.history.len() > self.window {
            self.history.pop_front();
        }
    }

    /// Faults that have ended so far and were not taken before, ordered by start index.
    pub fn take_faults(&mut self) -> Vec<Fault> {
        let mut faults = std::mem::take(&mut self.done);
        sort_faults(&mut faults);
        faults
    }

    /// Ends every open run at the last sample and returns the faults not taken before.
    pub fn finish(&mut self) -> Vec<Fault> {
        let end = self.index;
        if let Some(run) = self.nonfinite.take() {
            self.done.push(nonfinite_fault(run, end));
        }
        if let Some(run) = self.clip.take() {
            if end - run.start >= self.opts.clip_min_run {
                self.done.push(clip_fault(run, end));
            }
        }
        if let Some(run) = self.reverse.take() {
            self.done.push(reverse_fault(run, end, self.running_max_m));
        }
        if let Some(run) = self.stop.take() {
            let fault = stop_fault(run, end, self.stop_min_speed, self.opts.stop_speed_mps);
            self.done.push(fault);
        }
        self.take_faults()
    }
}

pub(crate) fn sort_faults(faults: &mut [Fault]) {
    faults.sort_by(|a, b| {
        (a.start_index, a.end_index, a.kind).cmp(&(b.start_index, b.end_index, b.kind))
    });
}

/// The gap between samples `i - 1` (at `prev_t` s, `prev_x` m) and `i` (`t` s, `x` m) of a
/// recording sampled every `dt` s.
fn gap_fault(i: usize, dt: f64, prev_t: f64, t: f64, prev_x: f64, x: f64) -> Fault {
    let interval = t - prev_t;
    let missing = (interval / dt).round() - 1.0;
    Fault {
        kind: FaultKind::Gap,
        start_index: i - 1,
        end_index: i + 1,
        start_m: prev_x.min(x),
        end_m: prev_x.max(x),
        detail: format!(
            "time gap of {} s (about {missing} missing samples) from t = {} s to {t} s",
            short(interval),
            prev_t
        ),
    }
}

/// The forward jump from the furthest position `from` m (reached by sample `i - 1`, at
/// `prev_t` s) to `x` m at sample `i` (`t` s).
fn jump_fault(i: usize, prev_t: f64, t: f64, from: f64, x: f64) -> Fault {
    let step = x - from;
    Fault {
        kind: FaultKind::Jump,
        start_index: i - 1,
        end_index: i + 1,
        start_m: from,
        end_m: x,
        detail: format!(
            "position jumps forward by {} m (from {} m to {} m) between t = {} s and {t} s",
            short(step),
            short(from),
            short(x),
            prev_t
        ),
    }
}

fn nonfinite_fault(run: Run, end: usize) -> Fault {
    Fault {
        kind: FaultKind::NonFinite,
        start_index: run.start,
        end_index: end,
        start_m: run.start_m.min(run.last_m),
        end_m: run.start_m.max(run.last_m),
        detail: format!(
            "{} acceleration sample(s) are NaN, infinite or beyond +-{MAX_ACCEL_MPS2:e} m/s^2",
            end - run.start
        ),
    }
}

fn clip_fault(run: ClipRun, end: usize) -> Fault {
    Fault {
        kind: FaultKind::Clipped,
        start_index: run.start,
        end_index: end,
        start_m: run.start_m.min(run.last_m),
        end_m: run.start_m.max(run.last_m),
        detail: format!(
            "acceleration stuck at {} m/s^2 for {} sample(s)",
            run.value,
            end - run.start
        ),
    }
}

fn reverse_fault(run: ReverseRun, end: usize, max_m: f64) -> Fault {
    Fault {
        kind: FaultKind::Reversing,
        start_index: run.start,
        end_index: end,
        start_m: run.min_m,
        end_m: max_m,
        detail: format!(
            "position goes back {} m, from {} m to {} m, over {} sample(s)",
            short(max_m - run.min_m),
            short(max_m),
            short(run.min_m),
            end - run.start
        ),
    }
}

fn stop_fault(run: Run, end: usize, min_speed: f64, stop_speed: f64) -> Fault {
    Fault {
        kind: FaultKind::Stopped,
        start_index: run.start,
        end_index: end,
        start_m: run.start_m.min(run.last_m),
        end_m: run.start_m.max(run.last_m),
        detail: format!(
            "speed below {stop_speed} m/s for {} sample(s) (lowest {} m/s)",
            end - run.start,
            short(min_speed)
        ),
    }
}

/// All faults of a whole recording, with default thresholds, ordered by start index.
///
/// The recording's [`Recording::sample_rate_hz`] sets the gap threshold. The readers already
/// put this list in [`Recording::faults`]; this is for recordings built in memory.
pub fn scan_faults(rec: &Recording) -> Result<Vec<Fault>, IoError> {
    scan_faults_with(rec, &FaultOptions::default())
}

/// All faults of a whole recording with the given thresholds, ordered by start index.
pub fn scan_faults_with(rec: &Recording, opts: &FaultOptions) -> Result<Vec<Fault>, IoError> {
    let mut scanner = FaultScanner::new(1.0 / rec.sample_rate_hz, opts.clone())?;
    for ((&t, &a), &x) in rec.time_s.iter().zip(&rec.accel_mps2).zip(&rec.position_m) {
        scanner.push(t, a, x);
    }
    Ok(scanner.finish())
}
