"""The Spark job's per-run logic without Spark: what a worker makes of one run's rows (sorted,
derived by the core, turned into plain rows; a bad run into a status row, never an
exception), the run metadata rules shared with the network-map store, and the names given to
unreadable files."""

from __future__ import annotations

import datetime as dt
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import railrough
from railrough import spark as rs

ROOT = Path(__file__).resolve().parents[2]
MODEL_TOML = (ROOT / "examples" / "table1.toml").read_text()


def _recording(speed=20.0, length=70.0, fs=25600.0, seed=5):
    """A synthetic run: random acceleration at a constant speed (enough for one 62 m
    section)."""
    n = int(length / speed * fs)
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    return pd.DataFrame(
        {"time_s": t, "position_m": t * speed, "accel_mps2": rng.normal(0.0, 3.0, n)}
    )


def _results(d):
    """The derived results of a document (its paths and settings echo aside)."""
    return {k: d[k] for k in ("sections", "skipped", "faults")}


def test_derive_run_sorts_rows_by_time_and_equals_derive_on_the_arrays():
    rec = _recording()
    direct = railrough.derive(
        rec.accel_mps2.to_numpy(),
        model=railrough.Model.from_toml_str(MODEL_TOML),
        time=rec.time_s.to_numpy(),
        position=rec.position_m.to_numpy(),
    ).to_dict()
    shuffled = rec.sample(frac=1.0, random_state=3)
    assert not shuffled.time_s.is_monotonic_increasing
    assert _results(rs.derive_run(shuffled, MODEL_TOML)) == _results(direct)
    assert len(direct["sections"]) == 1


def test_derive_run_uses_speeds_when_positions_are_empty():
    rec = _recording(speed=15.0, length=65.0)
    by_speed = rec.assign(position_m=np.nan, speed_mps=15.0)
    d = rs.derive_run(by_speed, MODEL_TOML)
    direct = railrough.derive(
        rec.accel_mps2.to_numpy(),
        model=railrough.Model.from_toml_str(MODEL_TOML),
        time=rec.time_s.to_numpy(),
        speed=np.full(len(rec), 15.0),
    ).to_dict()
    assert _results(d) == _results(direct)


def test_derive_run_passes_the_options_on():
    rec = _recording(length=70.0)
    d = rs.derive_run(rec, MODEL_TOML, {"segments": 10, "segment_length": 2.0, "start": 1.0})
    s = d["sections"]
    # 10 x 2 m at 50 % overlap = 11 m sections from 1 m.
    assert s[0]["start_m"] == 1.0 and s[0]["end_m"] == 12.0
    # Bands from a quarter of the segment length (0.5 m) down.
    assert s[0]["bands"][0]["wavelength_m"] == 0.5


def _worker_rows(pdf, options=None):
    out = rs._worker(MODEL_TOML, options or {})((np.int64(42),), pdf.assign(run_key=42))
    assert out.column_names == [n for n, _ in rs._WORKER_FIELDS]
    assert str(out.schema.types[0]) == "int64"
    return out.to_pandas()


def test_worker_turns_a_run_into_one_status_row_and_one_row_per_band():
    rec = _recording()
    out = _worker_rows(rec)
    run = out[out.kind == "run"].iloc[0]
    assert run.status == "ok" and run.reason == "" and run.samples == len(rec)
    bands = out[out.kind == "band"]
    d = rs.derive_run(rec, MODEL_TOML)
    assert len(bands) == sum(len(s["bands"]) for s in d["sections"])
    assert list(bands.level_db) == [b["level_db"] for s in d["sections"] for b in s["bands"]]
    assert json.loads(run.skipped_json) == d["skipped"]
    # Bands outside the ISO 3095 range have no limit: null, not NaN.
    assert bands.limit_db.isna().sum() == sum(
        b["limit_db"] is None for s in d["sections"] for b in s["bands"]
    )


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda r: r.iloc[:2000], None),  # too short for a section: the core's message
        (lambda r: r.drop(columns=["accel_mps2"]), "accel_mps2"),
        (lambda r: r.assign(time_s=np.where(np.arange(len(r)) == 7, np.nan, r.time_s)), "time_s"),
        (lambda r: r.assign(position_m=0.0), None),  # never moves
        (lambda r: r.assign(time_s=0.5), None),  # time not increasing
    ],
)
def test_worker_reports_a_bad_run_instead_of_raising(make, words):
    out = _worker_rows(make(_recording()))
    assert len(out) == 1
    row = out.iloc[0]
    assert row.kind == "run" and row.status == "failed" and row.reason
    if words:
        assert words in row.reason
    assert "Traceback" not in row.reason


def test_worker_gives_the_input_error_message_for_a_bad_run():
    short = _recording().iloc[:2000]
    with pytest.raises(railrough.InputError) as e:
        rs.derive_run(short, MODEL_TOML)
    assert _worker_rows(short).iloc[0].reason == str(e.value)


def test_flags_follow_the_store_rule():
    s = {"segments_excluded": [], "speed_mps": 20.0, "speed_min_mps": 19.5, "speed_max_mps": 21.0}
    assert rs._flags(s) == ""
    assert rs._flags(dict(s, speed_max_mps=21.6)) == "speed_varies"  # 2.1 / 20 > 0.1
    assert rs._flags(dict(s, segments_excluded=[{"index": 0}])) == "segments_excluded"


@pytest.mark.parametrize(
    "date, tod",
    [
        ("1970-01-01", None),
        ("2026-03-01", "08:15"),
        ("2024-02-29", "23:59:30"),
        ("1999-12-31", "00:00:01.5"),
    ],
)
def test_run_timestamp_matches_the_calendar(date, tod):
    y, m, d = map(int, date.split("-"))
    h = mi = 0
    s = 0.0
    if tod:
        q = tod.split(":")
        h, mi = int(q[0]), int(q[1])
        s = float(q[2]) if len(q) == 3 else 0.0
    ref = dt.datetime(y, m, d, h, mi, tzinfo=dt.timezone.utc).timestamp() + s
    assert rs.run_timestamp_s(date, tod) == ref


@pytest.mark.parametrize(
    "date", ["2026-02-29", "2026-13-01", "26-01-01", "2026/01/01", "2026-1-01"]
)
def test_bad_dates_give_the_store_message(date):
    with pytest.raises(ValueError, match=f"date '{date}' is not a YYYY-MM-DD date"):
        rs.run_timestamp_s(date, None)


def test_check_meta_defaults_and_warnings():
    m, w = rs.check_meta({"date": "2026-03-01", "chainage_start_m": 1250.5, "direction": None})
    assert w == [] and m["direction"] == "increasing"
    assert m["chainage_source"] == "position_m from 1250.5 m, increasing"
    m, w = rs.check_meta({"chainage_start_m": 3000.0, "direction": "decreasing"})
    assert m["chainage_source"] == "position_m from 3000 m, decreasing"
    assert m["run_timestamp_s"] is None
    # Malformed metadata is a warning (the run is still derived), the value left out.
    m, w = rs.check_meta({"direction": "up", "chainage_start_m": 5.0})
    assert w == ["direction 'up' is neither 'increasing' nor 'decreasing'"]
    assert m["chainage_start_m"] is None and m["chainage_source"] == ""
    m, w = rs.check_meta({"date": "2026-02-30"})
    assert w == ["date '2026-02-30' is not a YYYY-MM-DD date"] and m["run_timestamp_s"] is None


def test_runs_meta_warns_of_two_values_in_a_run_and_names_samples_without_a_run_id():
    """The per-(file, run) aggregates as the Spark job collects them (min and max of each
    metadata column): a run over two files with two lines, and a file of rows without a
    run id."""
    base = {c: None for c in rs.META_COLUMNS}
    base.update({f"_max_{c}": None for c in rs.META_COLUMNS})
    rows = [
        dict(
            base,
            _file="file:/d/a.parquet",
            run_id="A",
            samples=10,
            _problem=None,
            line="north",
            _max_line="north",
            run_key=1,
        ),
        dict(
            base,
            _file="file:/d/b.parquet",
            run_id="A",
            samples=5,
            _problem=None,
            line="south",
            _max_line="south",
            run_key=1,
        ),
        dict(base, _file="file:/d/c.parquet", run_id=None, samples=7, _problem=None, run_key=None),
    ]
    meta, no_id = rs._runs_meta(pd.DataFrame(rows))
    a = meta.set_index("run_id").loc["A"]
    assert a.samples == 15 and a.line == "north" and a._problem is None
    assert "metadata column line has more than one value" in a.warnings
    assert no_id == [
        {
            "run_id": "c",
            "status": "failed",
            "reason": "7 samples in /d/c.parquet have no run_id",
            "samples": 7,
            "file": "/d/c.parquet",
        }
    ]


def test_rust_display_of_chainages():
    # As Rust's `{}` prints an f64 (the store's chainage_source text).
    assert [rs._rust_display(x) for x in (0.0, 1000.0, -12.0, 1250.5, 0.1, 1e-7)] == [
        "0",
        "1000",
        "-12",
        "1250.5",
        "0.1",
        "0.0000001",
    ]


@pytest.mark.parametrize(
    "path, run_id",
    [
        ("file:/data/samples/run_id=R%2017/part-0.parquet", "R 17"),
        ("file:///data/samples/line=L1/run_id=A/x.snappy.parquet", "A"),
        ("s3a://bucket/fleet/R42.parquet", "R42"),
        ("/data/x/part-00003-abc.snappy.parquet", "part-00003-abc"),
        ("/data/x/run9.pq", "run9"),
    ],
)
def test_unreadable_files_are_named_after_their_run(path, run_id):
    assert rs._run_id_of_file(path) == run_id


def test_local_name_strips_the_scheme():
    assert rs._local_name("file:///data/runs/a%20b/c.parquet") == "/data/runs/a b/c.parquet"
    assert rs._local_name("file:/data/runs/c.parquet") == "/data/runs/c.parquet"


def test_the_command_line_checks_its_options():
    p = rs._parser()
    args = p.parse_args(
        [
            "derive",
            "--input",
            "d",
            "--model",
            "m",
            "--output",
            "o",
            "--segments",
            "10",
            "--segment-length",
            "2",
            "--overlap",
            "0.25",
            "--start",
            "-5",
        ]
    )
    assert (args.segments, args.segment_length, args.overlap, args.start) == (10, 2.0, 0.25, -5.0)
    for bad in (
        ["--segments", "0"],
        ["--segment-length", "-1"],
        ["--overlap", "0.95"],
        ["--start", "nan"],
    ):
        with pytest.raises(SystemExit) as e:
            p.parse_args(["derive", "--input", "d", "--model", "m", "--output", "o", *bad])
        assert e.value.code == 2


def test_main_exits_1_on_an_unreadable_model(tmp_path, capsys):
    code = rs.main(
        [
            "derive",
            "--input",
            str(tmp_path),
            "--model",
            str(tmp_path / "none.toml"),
            "--output",
            str(tmp_path / "out"),
        ]
    )
    assert code == 1
    assert "none.toml" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    assert os.listdir(tmp_path) == []
