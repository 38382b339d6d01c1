#!/usr/bin/env python3
"""Generate the scipy reference fixtures for the railrough-signal crate.

Regenerate (from the repository root):

    python3 reference/gen_signal_fixtures.py

This writes one JSON file per case to crates/railrough-signal/tests/fixtures/. Each file
starts with a "header" object naming this script, the numpy and scipy versions and the seed
that produced it. The Rust tests only read these files, so CI needs no Python.

Input signals are random (numpy default_rng, Gaussian) and are rounded to 10 significant
digits before anything is computed from them, so the decimal text stored in the fixture is
exactly the input scipy saw while keeping the files small. Outputs are stored with full
round-trip precision (Python's repr).
"""

import json
import pathlib

import numpy as np
import scipy
import scipy.signal

SEED = 20240611
OUT = pathlib.Path(__file__).resolve().parent.parent / "crates/railrough-signal/tests/fixtures"


def header(case, description):
    return {
        "generator": "reference/gen_signal_fixtures.py",
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "seed": SEED,
        "case": case,
        "description": description,
    }


def signal(rng, n, fs_hz):
    """A random test signal: white noise plus an offset, a trend and a tone.

    The offset and the trend make the detrend variants differ visibly; the tone gives a
    spectrum with a large dynamic range.
    """
    t = np.arange(n) / fs_hz
    x = (
        rng.standard_normal(n)
        + 0.7
        + 3.0 * t / t[-1]
        + 2.0 * np.sin(2 * np.pi * 0.1234 * fs_hz * t + 0.3)
    )
    return np.array([float(f"{v:.9e}") for v in x])


def detrend_arg(name):
    return {"none": False, "constant": "constant", "linear": "linear"}[name]


def write(name, obj):
    path = OUT / f"{name}.json"
    path.write_text(json.dumps(obj, separators=(",", ":")) + "\n")
    return path


def welch_case(rng, fs_hz, n, nperseg, noverlap, detrend):
    x = signal(rng, n, fs_hz)
    f, p = scipy.signal.welch(
        x,
        fs=fs_hz,
        window="hann",
        nperseg=nperseg,
        noverlap=noverlap,
        detrend=detrend_arg(detrend),
        scaling="density",
        average="mean",
    )
    n_segments = (n - noverlap) // (nperseg - noverlap)
    name = f"welch_fs{fs_hz}_n{n}_nperseg{nperseg}_noverlap{noverlap}_{detrend}"
    call = (
        f"scipy.signal.welch(x, fs={fs_hz}, window='hann', nperseg={nperseg}, "
        f"noverlap={noverlap}, detrend={detrend_arg(detrend)!r}, scaling='density', "
        "average='mean')"
    )
    return name, {
        "header": header(name, call),
        "kind": "welch",
        "fs_hz": fs_hz,
        "nperseg": nperseg,
        "noverlap": noverlap,
        "n_segments": n_segments,
        "detrend": detrend,
        "x": x.tolist(),
        "freq_hz": f.tolist(),
        "density": p.tolist(),
    }


def periodogram_case(rng, fs_hz, n, window, detrend):
    x = signal(rng, n, fs_hz)
    f, p = scipy.signal.periodogram(
        x, fs=fs_hz, window=window, detrend=detrend_arg(detrend), scaling="density"
    )
    name = f"periodogram_{window}_fs{fs_hz}_n{n}_{detrend}"
    call = (
        f"scipy.signal.periodogram(x, fs={fs_hz}, window={window!r}, "
        f"detrend={detrend_arg(detrend)!r}, scaling='density')"
    )
    return name, {
        "header": header(name, call),
        "kind": "periodogram",
        "fs_hz": fs_hz,
        "window": window,
        "detrend": detrend,
        "x": x.tolist(),
        "freq_hz": f.tolist(),
        "density": p.tolist(),
    }


def distance_case(rng):
    """Constant speed: the distance-aligned segments must be exactly scipy's segments.

    25.6 kHz at 20 m/s is 1280 samples/m, so 0.25 m segments hold 320 samples. Seven
    segments at 50 % overlap span 1 m; the analysis starts 0.1 m (128 samples) into a
    record of 1472 samples, so there are samples before and after the analysed stretch.
    """
    fs_hz, speed_m_s = 25600, 20.0
    start_m, segment_m, n_segments = 0.1, 0.25, 7
    per_m = int(fs_hz / speed_m_s)
    start_index = int(round(start_m * per_m))
    nperseg = int(round(segment_m * per_m))
    noverlap = nperseg // 2
    n_used = (n_segments + 1) * noverlap
    n = start_index + n_used + 64
    x = signal(rng, n, fs_hz)
    f, p = scipy.signal.welch(
        x[start_index : start_index + n_used],
        fs=fs_hz,
        window="hann",
        nperseg=nperseg,
        noverlap=noverlap,
        detrend="linear",
        scaling="density",
        average="mean",
    )
    name = "distance_constant_speed"
    call = (
        f"scipy.signal.welch(x[{start_index}:{start_index + n_used}], fs={fs_hz}, "
        f"window='hann', nperseg={nperseg}, noverlap={noverlap}, detrend='linear', "
        "scaling='density', average='mean'); positions are i * speed / fs"
    )
    return name, {
        "header": header(name, call),
        "kind": "distance",
        "fs_hz": fs_hz,
        "speed_m_s": speed_m_s,
        "start_m": start_m,
        "segment_length_m": segment_m,
        "n_segments": n_segments,
        "overlap": 0.5,
        "start_index": start_index,
        "nperseg": nperseg,
        "noverlap": noverlap,
        "detrend": "linear",
        "x": x.tolist(),
        "freq_hz": f.tolist(),
        "density": p.tolist(),
    }


def hann_case():
    sizes = [1, 2, 3, 7, 64, 127, 256, 1000]
    windows = {
        str(n): scipy.signal.get_window("hann", n, fftbins=True).tolist() for n in sizes
    }
    name = "hann_windows"
    return name, {
        "header": header(name, "scipy.signal.get_window('hann', n, fftbins=True)"),
        "kind": "hann",
        "windows": windows,
    }


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    cases = [
        welch_case(rng, 1000, 1000, 64, 32, "constant"),
        welch_case(rng, 25600, 3000, 127, 63, "linear"),
        welch_case(rng, 44100, 4100, 256, 128, "none"),
        welch_case(rng, 25600, 16000, 1000, 500, "constant"),
        welch_case(rng, 1000, 2000, 127, 100, "constant"),
        welch_case(rng, 44100, 5000, 1000, 250, "linear"),
        welch_case(rng, 44100, 777, 777, 0, "linear"),
        periodogram_case(rng, 1000, 1001, "boxcar", "constant"),
        periodogram_case(rng, 25600, 1024, "boxcar", "none"),
        periodogram_case(rng, 25600, 999, "boxcar", "linear"),
        periodogram_case(rng, 44100, 1000, "hann", "linear"),
        periodogram_case(rng, 1000, 999, "hann", "constant"),
        distance_case(rng),
        hann_case(),
    ]
    for old in OUT.glob("*.json"):
        old.unlink()
    total = 0
    for name, obj in cases:
        path = write(name, obj)
        total += path.stat().st_size
        print(f"{path.name}: {path.stat().st_size} bytes")
    print(f"total: {total} bytes")


if __name__ == "__main__":
    main()
