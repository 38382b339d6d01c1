"""The Spark job end to end in local mode (local[2]): a small dataset of simulated runs (one
with faults and rows out of order, one given by speeds, one split over two files, one too
short, one with a column of the wrong type, one unreadable file) derived by
`python -m railrough.spark derive` and by `derive_dataset` from a session, the output read
back with pandas and DuckDB and every band compared with `railrough derive --json` on a CSV
of the same samples."""

from __future__ import annotations

import datetime as dt
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

# scripts/spark-test.sh installs pyspark and a Java runtime and requires these tests to run;
# elsewhere (the Python suite alone does not need Spark) they are skipped without pyspark.
if os.environ.get("RAILROUGH_SPARK_TESTS") == "required":
    import pyspark  # noqa: F401  (an ImportError here is a failed run, not a skip)
else:
    pytest.importorskip("pyspark")

from railrough import spark as rs  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "examples" / "table1.toml"

SIM_TABLES = """
[vehicle]
wheel_mass = 600.0
bogie_mass = 1000.0
suspension_stiffness = 1.40e6
suspension_damping = 30.0e3
wheel_diameter = 1.1

[track]
contact_stiffness = 1.35e9
rail_mass = 56.0
rail_bending_stiffness = 4.86e6
foundation_stiffness = 77.0e6
foundation_damping = 32.8e3
"""


def _binary() -> Path:
    b = Path(
        os.environ.get("RAILROUGH_CLI")
        or os.environ.get("RAILROUGH_BIN")
        or ROOT / "target" / "release" / "railrough"
    )
    if not b.is_file():
        raise RuntimeError(
            f"{b} is missing: build it with `cargo build --release -p railrough-cli` "
            "(scripts/spark-test.sh does) or set RAILROUGH_CLI"
        )
    return b


def _simulate(work: Path, name: str, speed: float, length: float, seed: int) -> pd.DataFrame:
    cfg = work / f"{name}.toml"
    cfg.write_text(
        SIM_TABLES
        + f"\n[run]\nspeed = {speed}\nlength = {length}\nsample_rate = 25600.0\n"
        + f"\n[roughness]\nseed = {seed}\n"
    )
    out = work / f"{name}.csv"
    subprocess.run(
        [str(_binary()), "-q", "simulate", "--config", str(cfg), "--out", str(out)],
        check=True,
        capture_output=True,
    )
    return pd.read_csv(out, comment="#")


def _write_csv(path: Path, cols: dict) -> None:
    """A recording CSV with every float written with repr (it reads back to the same
    float64), one row per sample in the given order."""
    names = list(cols)
    arrays = [np.asarray(cols[n], dtype=np.float64) for n in names]
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*arrays):
            f.write(",".join(repr(float(x)) for x in row) + "\n")


def _cli_derive(csv: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(_binary()), "-q", "derive", str(csv), "--model", str(MODEL), "--json", *extra],
        capture_output=True,
        text=True,
    )


def _meta(run_id: str, **kw) -> dict:
    base = {"run_id": run_id, "line": "L1", "date": "2026-03-01", "vehicle": "V7"}
    base.update(kw)
    return base


def _table(samples: pd.DataFrame, meta: dict) -> pa.Table:
    t = samples.copy()
    for k, v in meta.items():
        t[k] = v
    return pa.Table.from_pandas(t, preserve_index=False)


def build_dataset(work: Path) -> dict:
    """Writes the sample dataset (one folder of Parquet files) under `work`; returns its
    path and, per run, the samples and the columns of the CSV the CLI gets."""
    ds = work / "samples"
    ds.mkdir()
    csvs = {}
    rng = np.random.default_rng(16)

    # R1: a clean run at 20 m/s, split over two files.
    r1 = _simulate(work, "r1", 20.0, 140.0, 1)
    half = len(r1) // 2
    meta1 = _meta("R1", run_time="08:15", direction="increasing", chainage_start=1000.0)
    pq.write_table(_table(r1.iloc[:half], meta1), ds / "r1-a.parquet")
    pq.write_table(_table(r1.iloc[half:], meta1), ds / "r1-b.parquet")
    csvs["R1"] = (
        r1,
        {"time_s": r1.time_s, "position_m": r1.position_m, "accel_mps2": r1.accel_mps2},
    )

    # R2: faults (a 20 ms dropout, a burst of NaN samples), rows shuffled, decreasing chainage.
    r2 = _simulate(work, "r2", 25.0, 160.0, 2)
    keep = ~((r2.time_s > 2.0) & (r2.time_s < 2.02))
    r2 = r2[keep].reset_index(drop=True)
    r2.loc[40_000:40_300, "accel_mps2"] = np.nan
    meta2 = _meta("R2", date="2026-03-02", direction="decreasing", chainage_start=5000.0)
    shuffled = r2.iloc[rng.permutation(len(r2))]
    pq.write_table(_table(shuffled, meta2), ds / "r2.parquet")
    csvs["R2"] = (
        r2,
        {"time_s": r2.time_s, "position_m": r2.position_m, "accel_mps2": r2.accel_mps2},
    )

    # R3: speeds instead of positions (position_m null).
    r3 = _simulate(work, "r3", 18.0, 140.0, 3)
    s3 = pd.DataFrame(
        {
            "time_s": r3.time_s,
            "position_m": pd.Series([None] * len(r3), dtype="float64"),
            "accel_mps2": r3.accel_mps2,
            "speed_mps": np.full(len(r3), 18.0),
        }
    )
    # A malformed date: a warning in OUT/runs, the run still derived.
    pq.write_table(_table(s3, _meta("R3", date="2026-13-01")), ds / "r3.parquet")
    csvs["R3"] = (r3, {"time_s": r3.time_s, "speed_mps": s3.speed_mps, "accel_mps2": r3.accel_mps2})

    # R4: too short for one 62 m section.
    r4 = _simulate(work, "r4", 20.0, 30.0, 4)
    pq.write_table(_table(r4, _meta("R4")), ds / "r4.parquet")
    csvs["R4"] = (
        r4,
        {"time_s": r4.time_s, "position_m": r4.position_m, "accel_mps2": r4.accel_mps2},
    )

    # R5: the acceleration stored as text.
    r5 = r4.copy()
    r5["accel_mps2"] = r5["accel_mps2"].map(repr)
    pq.write_table(_table(r5, _meta("R5")), ds / "r5.parquet")

    # r7: rows without a run id.
    r7 = _table(r4.iloc[:1000], _meta("X"))
    r7 = r7.set_column(r7.schema.get_field_index("run_id"), "run_id", pa.nulls(1000, pa.string()))
    pq.write_table(r7, ds / "r7.parquet")

    # R6: not a Parquet file at all.
    (ds / "R6.parquet").write_bytes(b"PAR1 this is not a parquet file " * 10)
    return {"path": ds, "work": work, "csvs": csvs}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return build_dataset(tmp_path_factory.mktemp("spark-data"))


@pytest.fixture(scope="module")
def session():
    """One local[2] session for the module (a JVM start costs tens of seconds)."""
    from pyspark.sql import SparkSession

    os.environ.setdefault("PYSPARK_PYTHON", sys.executable)
    s = (
        SparkSession.builder.master("local[2]")
        .appName("railrough spark tests")
        .config("spark.ui.enabled", "false")
        .config("spark.ui.showConsoleProgress", "false")
        .config("spark.sql.shuffle.partitions", "4")
        .getOrCreate()
    )
    s.sparkContext.setLogLevel("FATAL")
    yield s
    s.stop()


@pytest.fixture(scope="module")
def job(session, dataset):
    """The command line `derive --input DATASET --model m.toml --output OUT --master
    local[2]`, run in the test's session (the entry point of `python -m railrough.spark`;
    `test_module_entry_point_*` runs that as a process)."""
    out = dataset["work"] / "out"
    code = rs.main(
        [
            "derive",
            "--input",
            str(dataset["path"]),
            "--model",
            str(MODEL),
            "--output",
            str(out),
            "--master",
            "local[2]",
        ]
    )
    assert code == 0
    return {
        "out": out,
        "bands": pd.read_parquet(out / "bands"),
        "runs": pd.read_parquet(out / "runs"),
    }


def _cli_doc(dataset, run_id: str, *extra: str) -> dict:
    samples, cols = dataset["csvs"][run_id]
    csv = dataset["work"] / f"{run_id}-{len(extra)}.csv"
    _write_csv(csv, cols)
    p = _cli_derive(csv, *extra)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


SECTION_KEYS = (
    "start_m",
    "end_m",
    "speed_mps",
    "speed_min_mps",
    "speed_max_mps",
    "segments_used",
    "excluded_length_m",
    "foundation_stiffness",
    "foundation_damping",
    "track_source",
)
BAND_KEYS = ("wavelength_m", "level_db", "limit_db", "exceedance_db", "sleeper_passing")


def _none(v):
    return None if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)) else v


def _assert_bands_equal_cli(bands: pd.DataFrame, doc: dict, run_id: str) -> None:
    """Every section and band of the run equals the CLI's document exactly (== on floats:
    both come from the same float64 computation, the JSON with round-trip digits)."""
    mine = bands[bands.run_id == run_id].sort_values(
        ["section", "wavelength_m"], ascending=[True, False]
    )
    expected = [(s, b) for s in doc["sections"] for b in s["bands"]]
    assert len(mine) == len(expected) > 0
    for row, (s, b) in zip(mine.itertuples(index=False), expected):
        assert row.section == s["index"]
        for k in SECTION_KEYS:
            assert getattr(row, k) == s[k], (run_id, s["index"], k)
        for k in BAND_KEYS:
            assert _none(getattr(row, k)) == b[k], (run_id, s["index"], b["wavelength_m"], k)
        assert row.exceeds_limit == (b["exceedance_db"] is not None and b["exceedance_db"] > 0)


@pytest.mark.parametrize("run_id", ["R1", "R2", "R3"])
def test_job_bands_equal_the_cli_derive_json(job, dataset, run_id):
    _assert_bands_equal_cli(job["bands"], _cli_doc(dataset, run_id), run_id)


def test_job_runs_report_status_skipped_sections_and_faults_as_the_cli(job, dataset):
    runs = job["runs"].set_index("run_id")
    assert sorted(runs.index) == ["R1", "R2", "R3", "R4", "R5", "R6", "r7"]
    assert runs.loc["R1"].warnings == ""
    assert runs.loc["R3"].warnings == "date '2026-13-01' is not a YYYY-MM-DD date"
    for rid in ("R1", "R2", "R3"):
        doc = _cli_doc(dataset, rid)
        r = runs.loc[rid]
        assert r.status == "ok" and r.reason == ""
        assert r.sections == len(doc["sections"])
        assert json.loads(r.skipped_json) == doc["skipped"]
        assert json.loads(r.faults_json) == doc["faults"]
        assert r.faults == len(doc["faults"])
    # The faults of R2 were found: a gap and the NaN burst.
    kinds = {f["kind"] for f in json.loads(runs.loc["R2"].faults_json)}
    assert {"gap", "nonfinite"} <= kinds, kinds
    assert runs.loc["R1"].samples == len(dataset["csvs"]["R1"][0])


def test_job_reports_bad_runs_with_their_reason(job, dataset):
    runs = job["runs"].set_index("run_id")
    for rid in ("R4", "R5", "R6"):
        assert runs.loc[rid].status == "failed" and runs.loc[rid].reason, rid
    # R4: the core's input error, which the CLI prints for the same samples.
    csv = dataset["work"] / "R4-cli.csv"
    _write_csv(csv, dataset["csvs"]["R4"][1])
    cli = _cli_derive(csv)
    assert cli.returncode == 1
    assert runs.loc["R4"].reason in cli.stderr or _core_message(cli.stderr) in runs.loc["R4"].reason
    assert "accel_mps2" in runs.loc["R5"].reason and "string" in runs.loc["R5"].reason
    assert runs.loc["R6"].reason.startswith("unreadable Parquet file")
    assert runs.loc["R6"].file.endswith("R6.parquet")
    r7 = runs.loc["r7"]
    assert r7.status == "failed" and r7.reason.endswith("r7.parquet have no run_id")
    assert r7.reason.startswith("1000 samples in ")
    assert set(job["bands"].run_id) == {"R1", "R2", "R3"}


def _core_message(stderr: str) -> str:
    """The CLI's message without its 'error:' prefix and file context."""
    line = stderr.strip().splitlines()[-1]
    return re.sub(r"^error:\s*", "", line).split(": ")[-1]


def test_job_bands_carry_the_store_columns_and_types(job):
    """OUT/bands has every column of the network-map store's Parquet schema, with the same
    Arrow type (read from the store's source, an independent statement of the schema)."""
    src = (ROOT / "crates" / "railrough-store" / "src" / "store.rs").read_text()
    body = src[src.index("fn schema()") : src.index("fn batch(")]
    kinds = {"s": pa.string(), "f": pa.float64(), "i": pa.int64()}
    expected = {m.group(2): kinds[m.group(1)] for m in re.finditer(r'\b([sfi])\("(\w+)"\)', body)}
    for m in re.finditer(r'Field::new\("(\w+)", DataType::(\w+)', body):
        expected[m.group(1)] = {"Float64": pa.float64(), "Boolean": pa.bool_()}[m.group(2)]
    expected["line"] = expected["date"] = pa.string()  # the store's partition keys
    assert len(expected) > 25
    schema = pq.ParquetDataset(job["out"] / "bands").schema
    for name, typ in expected.items():
        assert schema.field(name).type == typ, name
    for name in rs.BAND_COLUMNS:
        schema.field(name)


def test_job_bands_carry_the_run_metadata_and_chainage(job, dataset):
    b = job["bands"]
    r1 = b[b.run_id == "R1"]
    assert set(r1.line) == {"L1"} and set(r1.vehicle) == {"V7"} and set(r1.date) == {"2026-03-01"}
    ts = dt.datetime(2026, 3, 1, 8, 15, tzinfo=dt.timezone.utc).timestamp()
    assert set(r1.run_timestamp_s) == {ts}
    assert set(r1.chainage_source) == {"position_m from 1000 m, increasing"}
    p0 = float(dataset["csvs"]["R1"][0].position_m.iloc[0])
    assert np.allclose(r1.section_chainage_start_m, 1000.0 + r1.start_m - p0, rtol=0, atol=1e-9)
    r2 = b[b.run_id == "R2"]
    p0 = float(dataset["csvs"]["R2"][0].position_m.iloc[0])
    # Decreasing: the section [a, b] of travel lies at chainage [5000 - (b - p0), 5000 - (a - p0)].
    assert np.allclose(r2.section_chainage_start_m, 5000.0 - (r2.end_m - p0), rtol=0, atol=1e-9)
    assert np.allclose(r2.section_chainage_end_m, 5000.0 - (r2.start_m - p0), rtol=0, atol=1e-9)
    assert set(r2.direction) == {"decreasing"}
    assert r2["flags"].str.contains("segments_excluded").any()
    r3 = b[b.run_id == "R3"]
    assert r3.section_chainage_start_m.isna().all() and r3.run_timestamp_s.isna().all()


def test_job_output_reads_in_duckdb(job):
    duckdb = pytest.importorskip("duckdb")
    out = job["out"]
    con = duckdb.connect()
    n = con.execute(f"select count(*) from read_parquet('{out}/bands/*.parquet')").fetchone()[0]
    assert n == len(job["bands"])
    per_run = dict(
        con.execute(
            f"select run_id, count(*) from read_parquet('{out}/bands/*.parquet') group by run_id"
        ).fetchall()
    )
    assert per_run == job["bands"].groupby("run_id").size().to_dict()
    failed = con.execute(
        f"select run_id from read_parquet('{out}/runs/*.parquet') "
        "where status = 'failed' order by run_id"
    ).fetchall()
    assert [r[0] for r in failed] == ["R4", "R5", "R6", "r7"]


def test_module_entry_point_exits_1_on_a_bad_model_naming_it(tmp_path):
    """`python -m railrough.spark` as a process: a bad model stops the job before Spark
    starts, with one line naming the file (exit 1), and nothing is written."""
    bad_model = tmp_path / "bad.toml"
    bad_model.write_text("[vehicle]\nwheel_mass = 600.0\n")
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "railrough.spark",
            "derive",
            "--input",
            str(tmp_path),
            "--model",
            str(bad_model),
            "--output",
            str(tmp_path / "out"),
            "--master",
            "local[1]",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 1 and "bad.toml" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "out").exists()


def test_module_entry_point_usage_error_exits_2():
    p = subprocess.run(
        [sys.executable, "-m", "railrough.spark", "derive", "--input", "x"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2 and "--model" in p.stderr


def test_derive_dataset_from_a_session_with_options(session, dataset, tmp_path):
    """The notebook entry point on a dataset without schema conflicts (the fast path: one
    merged schema, the unreadable file noticed by its missing rows), with derive options."""
    ds = tmp_path / "ds"
    ds.mkdir()
    for f in ("r1-a.parquet", "r1-b.parquet", "r4.parquet", "R6.parquet"):
        (ds / f).write_bytes((dataset["path"] / f).read_bytes())
    model = MODEL.read_text()
    out = rs.derive_dataset(session, str(ds), model, str(tmp_path / "out"), segments=10, start=3.0)
    runs = out.runs.set_index("run_id")
    # 10 x 4 m sections are 22 m long: the 30 m run R4 has one now.
    assert runs.status.to_dict() == {"R1": "ok", "R4": "ok", "R6": "failed"}
    assert runs.loc["R6"].reason.startswith("unreadable Parquet file")
    bands = pd.read_parquet(out.bands_path)
    assert out.band_rows == len(bands)
    for rid in ("R1", "R4"):
        _assert_bands_equal_cli(
            bands, _cli_doc(dataset, rid, "--segments", "10", "--start", "3.0"), rid
        )
    # The same output again is refused, and replaced with overwrite=True.
    with pytest.raises(FileExistsError):
        rs.derive_dataset(session, str(ds), model, str(tmp_path / "out"))
    again = rs.derive_dataset(session, str(ds), model, str(tmp_path / "out"), overwrite=True)
    default = _cli_doc(dataset, "R1")
    assert again.runs_ok == 1
    assert again.band_rows == sum(len(s["bands"]) for s in default["sections"])


def _cli_json(command: str, dataset, run_id: str, *extra: str) -> dict:
    """`railrough COMMAND --json` on a CSV of the run's samples (the CLI's own reading)."""
    csv = dataset["work"] / f"{run_id}-{command}.csv"
    if not csv.exists():
        _write_csv(csv, dataset["csvs"][run_id][1])
    p = subprocess.run(
        [str(_binary()), "-q", command, str(csv), "--model", str(MODEL), "--json", *extra],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


@pytest.fixture(scope="module")
def small(dataset, tmp_path_factory):
    """R1 (over two files) and R4 (too short) only: the identify and separate jobs."""
    ds = tmp_path_factory.mktemp("spark-small")
    for f in ("r1-a.parquet", "r1-b.parquet", "r4.parquet"):
        (ds / f).write_bytes((dataset["path"] / f).read_bytes())
    return ds


def test_identify_job_sections_equal_the_cli_identify_json(session, dataset, small, tmp_path):
    out = tmp_path / "out"
    args = ["--input", str(small), "--model", str(MODEL), "--output", str(out)]
    assert rs.main(["identify", *args, "--master", "local[2]"]) == 0
    runs = pd.read_parquet(out / "runs").set_index("run_id")
    assert runs.status.to_dict() == {"R1": "ok", "R4": "failed"}
    assert runs.loc["R4"].reason
    sections = pd.read_parquet(out / "sections").sort_values("section")
    doc = _cli_json("identify", dataset, "R1")
    assert len(sections) == len(doc["sections"]) > 0
    assert runs.loc["R1"].sections == len(doc["sections"])
    for row, s in zip(sections.itertuples(index=False), doc["sections"]):
        assert row.run_id == "R1" and row.line == "L1"
        # The whole section, and its numbers as columns, exactly as the CLI prints them.
        assert json.loads(row.section_json) == s
        for k in ("start_m", "end_m", "foundation_stiffness", "foundation_damping"):
            assert getattr(row, k) == s[k], k
        assert row.stiffness_std_error == s["stiffness_std_error"]
        assert bool(row.trustworthy) == s["trustworthy"]
        assert row.flags == ",".join(k for k, v in s["flags"].items() if v)
    assert json.loads(runs.loc["R1"].faults_json) == doc["faults"]


def test_separate_job_bands_equal_the_cli_separate_json(session, dataset, small, tmp_path):
    out = tmp_path / "out"
    args = ["--input", str(small), "--model", str(MODEL), "--output", str(out)]
    assert rs.main(["separate", *args, "--master", "local[2]", "--revolutions", "16"]) == 0
    runs = pd.read_parquet(out / "runs").set_index("run_id")
    assert runs.status.to_dict() == {"R1": "ok", "R4": "failed"}
    bands = pd.read_parquet(out / "bands")
    doc = _cli_json("separate", dataset, "R1", "--revolutions", "16")
    assert len(doc["sections"]) > 0 and set(bands.run_id) == {"R1"}
    for s in doc["sections"]:
        mine = bands[bands.section == s["index"]]
        assert set(mine.revolutions) == {16}
        assert set(mine.end_m) == {s["end_m"]} and set(mine.start_m) == {s["start_m"]}
        assert set(mine.circumference_m) == {s["circumference"]["used_m"]}
        for component in rs.SEPARATE_COMPONENTS:
            got = mine[mine.component == component]
            expected = s[component]["bands"]
            assert list(got.wavelength_m) == [b["wavelength_m"] for b in expected], component
            assert list(got.level_db) == [b["level_db"] for b in expected], component
            assert [_none(v) for v in got.limit_db] == [b["limit_db"] for b in expected]


def test_run_metadata_reduced_on_the_driver_equals_the_reduction_in_spark(session):
    """The per-(file, run) metadata the driver reduces from the distinct combinations equals
    what Spark's own groupBy/min/max gives (the path kept for datasets with too many
    combinations): two values of a column in one run, nulls, a run over two files, rows
    without a run id, a problem text and a numeric chainage."""
    rows = []

    def add(f, rid, n, problem=None, **meta):
        for i in range(n):
            row = {"_file": f, "run_id": rid, "_problem": problem, "time_s": float(i)}
            for c in rs.META_COLUMNS:
                row[c] = meta.get(c)
            rows.append(row)

    add("file:/d/a.parquet", "A", 5, line="north", date="2026-01-02", chainage_start_m=12.5)
    add("file:/d/a.parquet", "A", 3, line="south", date="2026-01-02")
    add("file:/d/b.parquet", "A", 4, line="north", vehicle="v1")
    add("file:/d/b.parquet", "B", 6, problem="column accel_mps2 holds string values")
    add("file:/d/c.parquet", None, 2, line="west")
    add("file:/d/c.parquet", "C", 2, run_time="08:00:00", chainage_start_m=3.0)
    add("file:/d/c.parquet", "C", 1, run_time="07:59:00", chainage_start_m=-1.0)
    schema = "_file string, run_id string, _problem string, time_s double, " + ", ".join(
        f"{c} {'double' if c == 'chainage_start_m' else 'string'}" for c in rs.META_COLUMNS
    )
    df = session.createDataFrame(pd.DataFrame(rows).astype(object).where(pd.notna, None), schema)

    def ordered(per):
        # Missing values as None whatever the column's dtype (pandas 3 gives Spark's strings
        # as a string dtype with NaN); _runs_meta reads both alike.
        per = per.astype(object).where(per.notna(), None)
        per["run_id"] = per["run_id"].map(lambda v: "<none>" if v is None else v)
        cols = sorted(per.columns)
        return per[cols].sort_values(["_file", "run_id"]).reset_index(drop=True)

    driver, driver_files = rs._meta_frame(session, df)
    in_spark, spark_files = rs._meta_frame(session, df, driver_combinations=0)
    assert len(driver) == 5  # (a, A), (b, A), (b, B), (c, none), (c, C)
    pd.testing.assert_frame_equal(ordered(driver), ordered(in_spark), check_dtype=False)
    pd.testing.assert_frame_equal(
        driver_files.sort_values("_file").reset_index(drop=True),
        spark_files.sort_values("_file").reset_index(drop=True),
        check_dtype=False,
    )
    a = driver[(driver["_file"] == "file:/d/a.parquet")].iloc[0]
    assert (a["line"], a["_max_line"], a["samples"]) == ("north", "south", 8)
    c = driver[driver["run_id"] == "C"].iloc[0]
    assert (c["chainage_start_m"], c["_max_chainage_start_m"]) == (-1.0, 3.0)


def test_runs_in_files_spark_splits_equal_the_cli(session, dataset, tmp_path):
    """Files Spark splits over several scan partitions (row groups of 20 000 rows, 64 KiB
    partitions) still give each run whole to one worker: the bands equal the CLI's."""
    ds = tmp_path / "ds"
    ds.mkdir()
    for f in ("r2.parquet", "r3.parquet"):
        pq.write_table(pq.read_table(dataset["path"] / f), ds / f, row_group_size=20_000)
    conf = "spark.sql.files.maxPartitionBytes"
    session.conf.set(conf, str(64 * 1024))
    try:
        # The scan is planned when the job runs, so check that the setting splits the files.
        assert session.read.parquet(str(ds)).rdd.getNumPartitions() > 2
        out = rs.derive_dataset(session, str(ds), MODEL.read_text(), str(tmp_path / "out"))
    finally:
        session.conf.unset(conf)
    assert out.runs_ok == 2
    bands = pd.read_parquet(out.bands_path)
    for rid in ("R2", "R3"):
        _assert_bands_equal_cli(bands, _cli_doc(dataset, rid), rid)
