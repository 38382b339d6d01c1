#!/usr/bin/env python3
"""The `railrough derive` procedure in pandas + scipy, for the throughput benchmark.

Paper Section 2.1, as railrough implements it (crates/railrough-derive):

- read the CSV (time_s, accel_mps2, position_m) with pandas;
- sections of 30 distance-aligned segments of 4 m at 50 % overlap (62 m) follow each other
  from the first position; segment i of a section holds the samples with position in
  [a_i, a_i + 4 m);
- per segment: its mean speed v = (x_last - x_first) / (t_last - t_first), its Hann
  periodogram (scipy.signal.periodogram, detrend='constant', density), Eq. (1):
  S_delta(k) = v S_a(f) / |H(2 pi f)|^2 on k = f / v, with H from Eq. (2) evaluated in numpy
  from the model file's values (cached per segment length, as railrough caches it);
- the segment roughness periodograms are interpolated linearly onto the grid j / (4 m) up to
  the lowest segment Nyquist wavenumber and averaged;
- one-third-octave band levels (dB re 1 um) from the 1 m band down to the shortest band whose
  short-wavelength edge spans 4 samples at the section's mean speed, each bin counted with the
  fraction of its width inside the band (EN 15610 Annex C).

Segments holding a non-finite acceleration or a time gap (an interval above 1.5 sample
intervals) are left out; a section with fewer than half of its segments usable is skipped.
The remainder shorter than a section at the end is not reported.

Usage:
    python3 derive_scipy.py RECORDING.csv MODEL.toml [--json OUT.json] [--compare RAILROUGH.json]

--compare prints the largest band-level difference, dB, against `railrough derive --json`
output for the same recording (a check that the two compute the same thing).
"""

import argparse
import json
import sys
import time

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

import numpy as np
import pandas as pd
from scipy.signal import periodogram

SEGMENT_M = 4.0
SEGMENTS = 30
OVERLAP = 0.5
MIN_FRACTION = 0.5
SAMPLES_PER_WAVELENGTH = 4.0
R0 = 1e-6


def transfer_function(model, omega):
    """Eq. (2): H(w) = -w^2 H_w / (H_w + H_r + 1/k_H), (m/s^2)/m, complex, w in rad/s."""
    v, t = model["vehicle"], model["track"]
    m_w, m_b = v["wheel_mass"], v["bogie_mass"]
    k1, c1 = v["suspension_stiffness"], v["suspension_damping"]
    w2 = omega * omega
    s1 = k1 + 1j * omega * c1
    h_w = (s1 - m_b * w2) / (-w2 * ((m_w + m_b) * s1 - m_w * m_b * w2))
    # Euler beam on a viscoelastic foundation: H_r = 1 / (8 EI beta^3), principal 4th root.
    ei = t["rail_bending_stiffness"]
    q = (t["foundation_stiffness"] - t["rail_mass"] * w2 + 1j * omega * t["foundation_damping"]) / (4 * ei)
    beta = np.sqrt(np.sqrt(q))
    h_r = 1.0 / (8.0 * ei * beta**3)
    return -w2 * h_w / (h_w + h_r + 1.0 / t["contact_stiffness"])


def bands_between(longest_m, shortest_edge_m):
    """Band indices k (centre wavelength 10^(-k/10) m) from the band centred at a quarter of
    the segment length down to the shortest whose short edge is at least shortest_edge_m."""
    quarter = longest_m * 1.01
    k_long = int(np.ceil(-10 * np.log10(quarter)))
    k_short = int(np.floor(-10 * np.log10(shortest_edge_m) - 0.5))
    return [k for k in range(k_long, k_short + 1)]


def nominal_wavelength(k):
    # Preferred numbers: 1, 0.8, 0.63, 0.5, 0.4, 0.315, 0.25, 0.2, 0.16, 0.125 per decade.
    mantissas = [1.0, 0.8, 0.63, 0.5, 0.4, 0.315, 0.25, 0.2, 0.16, 0.125]
    decade, step = divmod(k, 10)
    return mantissas[step] * 10.0 ** (-decade)


def band_level_db(psd, dk, k):
    """Mean square of band k from a PSD on bins j dk (bin j covers [j dk - dk/2, j dk + dk/2],
    bin 0 covers [0, dk/2]), in dB re 1 um."""
    lo, hi = 10 ** ((k - 0.5) / 10), 10 ** ((k + 0.5) / 10)
    j0 = max(int(np.floor(lo / dk - 0.5)), 0)
    j1 = min(int(np.ceil(hi / dk + 0.5)), len(psd) - 1)
    j = np.arange(j0, j1 + 1)
    left = np.maximum(j * dk - dk / 2, 0.0)
    right = j * dk + dk / 2
    width = np.clip(np.minimum(right, hi) - np.maximum(left, lo), 0.0, None)
    ms = float(np.sum(psd[j] * width))
    return 10 * np.log10(ms / R0**2) if ms > 0 else float("-inf")


def derive(t, a, x, model):
    dt_all = np.diff(t[:1025])
    med = np.median(dt_all)
    dt = float(np.mean(dt_all[np.abs(dt_all - med) <= 1e-3 * med + 1e-9]))
    fs = 1.0 / dt
    gaps = np.flatnonzero(np.diff(t) > 1.5 * dt)  # interval i -> i+1 is a gap
    bad = ~np.isfinite(a)
    section_m = SEGMENT_M * (1 + (SEGMENTS - 1) * (1 - OVERLAP))
    hop = SEGMENT_M * (1 - OVERLAP)
    spacing = (x[-1] - x[0]) / (len(x) - 1)
    tol = 1e-9 * spacing
    covered = x[-1] + (x[-1] - x[-2])
    origin = x[0]
    n_sections = int(np.floor((covered - origin + 1e-6 * SEGMENT_M) / section_m))
    inv_h2_cache = {}
    sections, skipped = [], []
    dk = 1.0 / SEGMENT_M
    for s in range(n_sections):
        start = origin + s * section_m
        bounds = start + hop * np.arange(SEGMENTS)
        i0 = np.searchsorted(x, bounds - tol, side="left")
        i1 = np.searchsorted(x, bounds + SEGMENT_M - tol, side="left")
        usable = []
        for a0, a1 in zip(i0, i1):
            if a1 - a0 < 16 or bad[a0:a1].any():
                continue
            # A gap between samples g and g + 1 spoils both (railrough's excluded run).
            g = np.searchsorted(gaps, a0 - 1)
            if g < len(gaps) and gaps[g] <= a1 - 1:
                continue
            v = (x[a1 - 1] - x[a0]) / (t[a1 - 1] - t[a0])
            if not (v >= 0.5):
                continue
            usable.append((a0, a1, v))
        if len(usable) < int(np.ceil(MIN_FRACTION * SEGMENTS)):
            skipped.append({"start_m": start, "end_m": start + section_m})
            continue
        v_max = max(u[2] for u in usable)
        n_grid = int(np.floor(fs / (2 * v_max) / dk)) + 1
        k_grid = np.arange(n_grid) * dk
        acc = np.zeros(n_grid)
        time_used = 0.0
        for a0, a1, v in usable:
            n = a1 - a0
            f, s_a = periodogram(a[a0:a1], fs=fs, window="hann", detrend="constant", scaling="density")
            inv = inv_h2_cache.get(n)
            if inv is None:
                w = 2 * np.pi * f
                with np.errstate(divide="ignore", invalid="ignore"):
                    inv = np.where(f > 0, 1.0 / np.abs(transfer_function(model, w)) ** 2, 0.0)
                inv_h2_cache[n] = inv
            s_delta = v * s_a * inv
            acc += np.interp(k_grid, f / v, s_delta)
            time_used += n / fs
        acc /= len(usable)
        v_mean = len(usable) * SEGMENT_M / time_used
        k_top = (n_grid - 0.5) * dk
        bands = []
        for k in bands_between(SEGMENT_M / 4, SAMPLES_PER_WAVELENGTH * v_mean / fs):
            if 10 ** ((k + 0.5) / 10) > k_top:
                continue
            bands.append({"wavelength_m": nominal_wavelength(k), "level_db": band_level_db(acc, dk, k)})
        sections.append({"index": s, "start_m": start, "end_m": start + section_m,
                         "speed_mps": v_mean, "segments_used": len(usable), "bands": bands})
    return {"sample_rate_hz": fs, "sections": sections, "skipped": skipped}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("recording")
    p.add_argument("model")
    p.add_argument("--json", help="write the sections to this file")
    p.add_argument("--compare", help="railrough derive --json output to compare with")
    args = p.parse_args()
    t0 = time.perf_counter()
    with open(args.model, "rb") as f:
        model = tomllib.load(f)
    df = pd.read_csv(args.recording, usecols=["time_s", "accel_mps2", "position_m"],
                     dtype=np.float64, engine="c")
    t = df["time_s"].to_numpy()
    a = df["accel_mps2"].to_numpy()
    x = np.maximum.accumulate(df["position_m"].to_numpy())
    t1 = time.perf_counter()
    out = derive(t, a, x, model)
    t2 = time.perf_counter()
    print(f"read {len(t)} rows in {t1 - t0:.2f} s, derived {len(out['sections'])} sections "
          f"({len(out['skipped'])} skipped) in {t2 - t1:.2f} s", file=sys.stderr)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f)
    if args.compare:
        with open(args.compare) as f:
            rr = json.load(f)
        by_start = {round(s["start_m"], 6): s for s in rr["sections"]}
        worst, compared = 0.0, 0
        for s in out["sections"]:
            r = by_start.get(round(s["start_m"], 6))
            if r is None:
                continue
            levels = {round(b["wavelength_m"], 6): b["level_db"] for b in r["bands"]}
            for b in s["bands"]:
                other = levels.get(round(b["wavelength_m"], 6))
                if other is not None:
                    worst = max(worst, abs(other - b["level_db"]))
                    compared += 1
        print(f"compared {compared} band levels with {args.compare}: "
              f"largest difference {worst:.2e} dB", file=sys.stderr)


if __name__ == "__main__":
    main()
