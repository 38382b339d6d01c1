"""Throughput of the Spark job against the CLI on a fleet of runs.

Writes N synthetic runs of M minutes each (25.6 kHz, 20 m/s; axle-box acceleration of
smoothed noise plus a 60 Hz tone) as a Parquet dataset, one file per run, one row per
sample (run_id, time_s, position_m, accel_mps2, line, date), then times

  - `railrough derive` on each run's file in a shell loop (one process per run);
  - `python -m railrough.spark derive` with --master local[1];
  - the same with --master local[2];

end to end (JVM start, reading and writing included), and reports samples per second of
wall time and per CPU second (user + system of every process: on a machine shared with other
work the second is the fair figure per core), the job's own derive phase (from its progress
lines), and the peak memory: for the CLI the largest process's peak RSS; for Spark, sampled
every 0.2 s from /proc, the JVM (driver and executor in local mode) and the Python workers
together and apart.

    python3 reference/bench/spark_bench.py [--runs 20] [--minutes 10] [--work DIR]

Needs: the release CLI (`cargo build --release -p railrough-cli`), the railrough Python
package with pyspark (scripts/spark-test.sh installs them), Linux (/proc). The dataset is
written to WORK (default: railrough-spark-bench in the temp folder; 20 x 10 min is about
9 GB) and left there for reruns; delete it afterwards. Both outputs are checked to hold the
same band levels as the CLI's documents.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "examples" / "table1.toml"
FS = 25600.0
SPEED = 20.0


def write_run(path: Path, run_id: str, minutes: float, seed: int) -> int:
    """One run as Parquet, written in blocks of a million rows; returns the sample count."""
    n = int(round(minutes * 60.0 * FS))
    rng = np.random.default_rng(seed)
    schema = pa.schema(
        [
            ("run_id", pa.string()),
            ("time_s", pa.float64()),
            ("position_m", pa.float64()),
            ("accel_mps2", pa.float64()),
            ("line", pa.string()),
            ("date", pa.string()),
        ]
    )
    block = 1 << 20
    carry = 0.0
    with pq.ParquetWriter(path, schema) as w:
        for i0 in range(0, n, block):
            i = np.arange(i0, min(n, i0 + block))
            t = i / FS
            white = rng.normal(0.0, 4.0, i.size)
            # Two-sample average: noise falling off towards the Nyquist frequency.
            shifted = np.concatenate(([carry], white[:-1]))
            carry = white[-1]
            accel = 0.5 * (white + shifted) + 2.0 * np.sin(2 * np.pi * 60.0 * t)
            w.write_table(
                pa.table(
                    {
                        "run_id": pa.array([run_id] * i.size),
                        "time_s": t,
                        "position_m": t * SPEED,
                        "accel_mps2": accel,
                        "line": pa.array(["BENCH"] * i.size),
                        "date": pa.array(["2026-01-15"] * i.size),
                    },
                    schema=schema,
                )
            )
    return n


class Sampler(threading.Thread):
    """Peak RSS of a process tree, sampled from /proc: the JVM(s), the Python workers, and
    their sum."""

    def __init__(self, root_pid: int, period_s: float = 0.2):
        super().__init__(daemon=True)
        self.root, self.period = root_pid, period_s
        self.peak = {"jvm": 0, "python_workers": 0, "python_worker_max": 0, "total": 0}
        self.stop = threading.Event()
        # CPU seconds (user + system) of every process of the tree, the last value seen.
        self.cpu_ticks: dict = {}

    def cpu_s(self) -> float:
        """CPU seconds used by the tree (the driver, the JVM and the Python workers)."""
        return sum(self.cpu_ticks.values()) / os.sysconf("SC_CLK_TCK")

    @staticmethod
    def _children() -> tuple:
        """Children of every process, and each process's CPU ticks (utime + stime)."""
        kids: dict = {}
        ticks: dict = {}
        for st in glob.glob("/proc/[0-9]*/stat"):
            try:
                with open(st) as f:
                    fields = f.read().rsplit(")", 1)[1].split()
                pid = int(st.split("/")[2])
                kids.setdefault(int(fields[1]), []).append(pid)
                ticks[pid] = int(fields[11]) + int(fields[12])
            except (OSError, IndexError, ValueError):
                pass
        return kids, ticks

    @staticmethod
    def _rss_and_name(pid: int):
        try:
            with open(f"/proc/{pid}/status") as f:
                text = f.read()
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            return 0, ""
        m = re.search(r"VmRSS:\s+(\d+) kB", text)
        return (int(m.group(1)) * 1024 if m else 0), cmd

    def run(self):
        while not self.stop.is_set():
            kids, ticks = self._children()
            todo, tree = [self.root], []
            while todo:
                p = todo.pop()
                tree.append(p)
                todo.extend(kids.get(p, []))
            for p in tree:
                if p in ticks:
                    self.cpu_ticks[p] = max(self.cpu_ticks.get(p, 0), ticks[p])
            jvm = workers = wmax = 0
            for p in tree[1:]:
                rss, cmd = self._rss_and_name(p)
                if "java" in cmd.split(" ")[0]:
                    jvm += rss
                elif "pyspark" in cmd or "daemon" in cmd or "worker" in cmd:
                    workers += rss
                    wmax = max(wmax, rss)
            for k, v in (
                ("jvm", jvm),
                ("python_workers", workers),
                ("python_worker_max", wmax),
                ("total", jvm + workers),
            ):
                self.peak[k] = max(self.peak[k], v)
            time.sleep(self.period)


def time_spark(dataset: Path, out: Path, master: str, module: str = "railrough.spark") -> dict:
    cmd = [
        sys.executable,
        "-m",
        module,
        "derive",
        "--input",
        str(dataset),
        "--model",
        str(MODEL),
        "--output",
        str(out),
        "--master",
        master,
        "--overwrite",
    ]
    env = dict(os.environ, PYSPARK_PYTHON=sys.executable)
    env.setdefault("PYSPARK_SUBMIT_ARGS", "--driver-memory 4g pyspark-shell")
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    sampler = Sampler(p.pid)
    sampler.start()
    _, err = p.communicate()
    wall = time.monotonic() - t0
    sampler.stop.set()
    sampler.join()
    if p.returncode != 0:
        raise SystemExit(f"{master}: the job failed:\n{err[-3000:]}")
    marks = dict(re.findall(r"railrough\.spark: (read|derived) .*\(([\d.]+) s\)$", err, re.M))
    derive_s = float(marks["derived"]) - float(marks["read"]) if len(marks) == 2 else None
    return {
        "wall_s": wall,
        "cpu_s": sampler.cpu_s(),
        "derive_phase_s": derive_s,
        "peak_rss_bytes": sampler.peak,
    }


def time_cli(files: list, out: Path) -> dict:
    binary = ROOT / "target" / "release" / "railrough"
    out.mkdir(parents=True, exist_ok=True)
    loop = (
        f'for f in "$@"; do "{binary}" -q derive "$f" --model "{MODEL}" --json '
        f'> "{out}/$(basename "$f" .parquet).json"; done'
    )
    t0 = time.monotonic()
    p = subprocess.Popen(["bash", "-c", loop, "bash", *map(str, files)])
    # wait4: the rusage of bash and the processes it waited for; ru_maxrss is the largest
    # single process's peak (kB on Linux).
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.monotonic() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit("the CLI loop failed")
    return {
        "wall_s": wall,
        "cpu_s": ru.ru_utime + ru.ru_stime,
        "peak_rss_bytes": ru.ru_maxrss * 1024,
    }


def check_same(cli_dir: Path, spark_out: Path) -> dict:
    """Band levels of the Spark output against the CLI's documents: how many, how many
    identical, and the largest difference (dB)."""
    import pandas as pd

    bands = pd.read_parquet(spark_out / "bands")
    n = same = 0
    worst = 0.0
    for doc_path in sorted(cli_dir.glob("*.json")):
        doc = json.loads(doc_path.read_text())
        mine = bands[bands.run_id == doc_path.stem].sort_values(
            ["section", "wavelength_m"], ascending=[True, False]
        )
        levels = [b["level_db"] for s in doc["sections"] for b in s["bands"]]
        if len(levels) != len(mine):
            raise SystemExit(f"{doc_path.stem}: {len(mine)} Spark bands, {len(levels)} CLI bands")
        for a, b in zip(mine.level_db, levels):
            n += 1
            same += a == b
            worst = max(worst, abs(a - b))
    return {"bands": n, "identical": same, "max_abs_diff_db": worst}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=20, help="number of runs (default 20)")
    ap.add_argument("--minutes", type=float, default=10.0, help="minutes per run (default 10)")
    ap.add_argument(
        "--work", type=Path, default=Path(tempfile.gettempdir()) / "railrough-spark-bench"
    )
    ap.add_argument("--json", type=Path, help="also write the results here")
    ap.add_argument(
        "--masters",
        default="local[1],local[2]",
        help="Spark masters to time, comma-separated (default local[1],local[2])",
    )
    ap.add_argument(
        "--module",
        default="railrough.spark",
        help="the job's module (to time another version of it; default railrough.spark)",
    )
    a = ap.parse_args()
    masters = [m for m in a.masters.split(",") if m]
    ds = a.work / f"samples-{a.runs}x{a.minutes:g}min"
    if not (ds / "_COMPLETE").exists():
        shutil.rmtree(ds, ignore_errors=True)
        ds.mkdir(parents=True)
        t0 = time.monotonic()
        for r in range(a.runs):
            write_run(ds / f"run{r:03d}.parquet", f"run{r:03d}", a.minutes, seed=r)
        (ds / "_COMPLETE").write_text("")
        print(
            f"wrote {a.runs} runs x {a.minutes:g} min to {ds} in {time.monotonic() - t0:.0f} s",
            file=sys.stderr,
        )
    files = sorted(ds.glob("run*.parquet"))
    samples = a.runs * int(round(a.minutes * 60.0 * FS))
    results = {
        "runs": a.runs,
        "minutes_per_run": a.minutes,
        "samples": samples,
        "cores": os.cpu_count(),
    }
    results["cli_loop"] = time_cli(files, a.work / "cli")
    for master in masters:
        out = a.work / f"out-{re.sub(r'[^0-9A-Za-z]+', '-', master)}"
        results[master] = time_spark(ds, out, master, a.module)
        results[master]["against_cli"] = check_same(a.work / "cli", out)
    print(f"{a.runs} runs x {a.minutes:g} min = {samples:,} samples at 25.6 kHz")
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(
        f"{'':12} {'wall s':>8} {'samples/s':>12} {'CPU s':>8} {'samples/CPU s':>14} "
        f"{'derive phase s':>15} {'peak RSS':>30}"
    )
    for k in ("cli_loop", *masters):
        r = results[k]
        r["samples_per_s"] = samples / r["wall_s"]
        r["samples_per_cpu_s"] = samples / r["cpu_s"] if r["cpu_s"] > 0 else None
        peak = r["peak_rss_bytes"]
        if isinstance(peak, dict):
            mb = {k: v / 2**20 for k, v in peak.items()}
            mem = (
                f"JVM {mb['jvm']:.0f} MB, Python {mb['python_workers']:.0f} MB "
                f"(max {mb['python_worker_max']:.0f})"
            )
            phase = f"{r['derive_phase_s']:.1f}" if r["derive_phase_s"] else "-"
        else:
            mem = f"{peak / 2**20:.0f} MB (largest process)"
            phase = "-"
        per_cpu = f"{r['samples_per_cpu_s']:14,.0f}" if r["samples_per_cpu_s"] else f"{'-':>14}"
        print(
            f"{k:12} {r['wall_s']:8.1f} {r['samples_per_s']:12,.0f} {r['cpu_s']:8.1f} "
            f"{per_cpu} {phase:>15} {mem:>30}"
        )
    for master in masters:
        c = results[master]["against_cli"]
        print(
            f"{master}: {c['identical']} of {c['bands']} band levels identical to the CLI's, "
            f"largest difference {c['max_abs_diff_db']:.3g} dB"
        )
    if a.json:
        a.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
