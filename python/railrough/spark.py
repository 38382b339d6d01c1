"""Rail roughness for a fleet on Apache Spark: ``python -m railrough.spark derive`` (and
``identify``, ``separate``).

The job reads a Parquet dataset of axle-box samples, one row per sample, runs every run
through the Rust core inside the Spark workers and writes two Parquet datasets::

    python -m railrough.spark derive   --input DATASET --model m.toml --output OUT [--master local[2]]
    python -m railrough.spark identify --input DATASET --model m.toml --output OUT
    python -m railrough.spark separate --input DATASET --model m.toml --output OUT

or, from a notebook with a running session, :func:`derive_dataset`,
:func:`identify_dataset`, :func:`separate_dataset`.

Input
-----
One row per sample with

=================  =========================================================================
``run_id``         string (other types are cast to string); groups the samples into runs
``time_s``         sample time, s (rows of a run may come in any order: they are sorted)
``accel_mps2``     vertical axle-box acceleration, m/s^2
``position_m``     distance travelled, m; or
``speed_mps``      vehicle speed, m/s (used for a run whose ``position_m`` is absent or empty)
=================  =========================================================================

and, optionally, the run metadata of ``railrough ingest`` (one value per run): ``line``,
``date`` (YYYY-MM-DD), ``run_time`` or ``time`` (HH:MM[:SS]), ``direction``
(``increasing``/``decreasing``), ``chainage_start_m`` or ``chainage_start`` (m, the
chainage of the run's first sample), ``track``, ``vehicle``, ``channel`` and
``recording``. Other columns are ignored. Hive-partitioned datasets
(``.../run_id=R17/part-0.parquet``) are read with their partition columns.

Output
------
``OUT/bands``: one row per run x section x band, the network-map store's columns
(``run_id``, ``line``, ``date``, ``run_time``, ``run_timestamp_s``, ``direction``,
``track``, ``vehicle``, ``channel``, ``recording``, ``chainage_source``,
``ingested_unix_s``, ``section``, ``start_m``, ``end_m``, ``speed_mps``,
``speed_min_mps``, ``speed_max_mps``, ``segments_used``, ``excluded_length_m``,
``foundation_stiffness``, ``foundation_damping``, ``track_source``, ``flags``,
``wavelength_m``, ``level_db``, ``limit_db``, ``exceedance_db``, ``exceeds_limit``) with
the same names, types and units, plus ``sleeper_passing`` and the section's chainage
``section_chainage_start_m`` / ``section_chainage_end_m`` (null without
``chainage_start_m``). ``section``, ``start_m``, ``end_m`` and every number of a band
are those of ``railrough derive --json`` on the run's samples (positions in the
recording's own ``position_m`` coordinate, sections from ``--start`` or the first
sample): the same numbers to the last digit.

``OUT/runs``: one row per run: ``run_id``, ``status`` (``"ok"`` or ``"failed"``),
``reason`` (the error message for a failed run, empty for a good one),
``warnings`` (metadata the store would refuse: a malformed date, an unknown direction,
two values in one run; such a run is still derived), ``samples``, ``sections``,
``sections_skipped``, ``faults``, ``skipped_json`` and ``faults_json`` (the
``skipped`` and ``faults`` lists of ``derive --json``, as JSON text), ``file`` (the input
file, for a run found unreadable) and the run metadata. A run fails when its data cannot
give one section (too short, never moving, all faults, time not increasing), when a
sample column is missing or is not a number, or when its file cannot be read; the other
runs complete.

``identify`` writes ``OUT/sections`` (one row per run x section: ``run_id``, the run
metadata, ``section``, ``start_m``, ``end_m``, ``speed_mps``, ``segments_used``,
``foundation_stiffness`` N/m^2, ``foundation_damping`` N s/m^2, their standard errors,
``ballast_*`` for the discrete track models, ``fitted_p2_hz``, ``detected_peak_hz``,
``residual_rms_db``, ``trustworthy``, ``converged``, ``termination``, ``flags`` (the true
ones, comma-separated), ``warnings`` and ``section_json``, the section of
``identify --json`` as it is). ``separate`` writes ``OUT/bands`` (one row per run x section
x component x band: ``component`` ``rail``, ``wheel``, ``combined`` or
``rail_psd_subtraction``, with ``wavelength_m``, ``level_db``, ``limit_db``,
``exceedance_db`` and the section's ``start_m``, ``end_m``, ``psd_end_m``, ``speed_mps``,
``revolutions``, ``circumference_m``). Both with ``OUT/runs`` as above.

Why ``applyInPandas``
---------------------
A run's analysis needs the whole run as contiguous arrays sorted by time (the Welch
sections are cut in metres along the run, and the fault scan looks at neighbouring
samples). ``groupBy(run).applyInPandas`` gives exactly that: Spark shuffles the samples so
that each run arrives whole at one Python worker, as Arrow columns converted to numpy
without a per-row Python object. Two alternatives were measured on pyspark 4.3 (3.07 M
samples, local[1], warm JVM, CPU seconds of the JVM and the Python workers together for the
shuffle and the grouped derivation): ``applyInPandas`` 6.3-7.9 s, ``applyInArrow`` (no
pandas step) 7.8-9.7 s, and packing each Arrow batch's samples into one binary row per run
with ``mapInArrow`` before the shuffle (a few rows per run to shuffle and sort instead of
every sample) 10.6 s: the row-to-Arrow conversion Spark does before any Python code runs
costs more than what they save. Nor did skipping the shuffle help: analysing each run
with ``mapInArrow`` in the partition that read its file (4 runs x 5 minutes in one file
each, local[1]) took 73.0 and 81.0 CPU-s against 71.5 and 80.0 s with the shuffle. Only
numeric columns and an integer run key (``xxhash64(run_id)``) travel through the shuffle;
the string metadata is counted once per distinct value (a hash aggregation, not a sort of
every row; the few combinations reduced on the driver) and joined back onto the (small)
result table. The worker builds its rows as one Arrow table. Peak memory of a
Python worker is about 200 bytes per sample of the largest run with position and time
(the Arrow buffers, the pandas frame, the sorted arrays and the core's own copy).

Nothing native crosses a process boundary: the model goes to the workers as TOML text
(``railrough.Model.from_toml_str``), the samples as numpy arrays, the results come back as
plain rows built from ``to_dict()``.
"""

from __future__ import annotations

import argparse
import json
import warnings
import math
import os
import posixpath
import sys
import time
import uuid
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple
from urllib.parse import unquote

import numpy as np
import pandas as pd

# pyspark warns on every pandas conversion with pandas 3; the job uses plain numeric
# columns, which it converts correctly.
warnings.filterwarnings("ignore", message="PySpark does not yet fully support pandas")

__all__ = [
    "derive_dataset",
    "identify_dataset",
    "separate_dataset",
    "run_dataset",
    "run_command",
    "derive_run",
    "DeriveOutput",
    "main",
    "SAMPLE_COLUMNS",
    "META_COLUMNS",
]

#: The sample columns read from the input (time s, acceleration m/s^2, position m, speed m/s).
SAMPLE_COLUMNS: Tuple[str, ...] = ("time_s", "accel_mps2", "position_m", "speed_mps")

#: Run metadata: output name -> accepted input names (first found wins).
META_COLUMNS: Dict[str, Tuple[str, ...]] = {
    "line": ("line",),
    "date": ("date",),
    "run_time": ("run_time", "time"),
    "direction": ("direction",),
    "chainage_start_m": ("chainage_start_m", "chainage_start"),
    "track": ("track",),
    "vehicle": ("vehicle",),
    "channel": ("channel",),
    "recording": ("recording",),
}

#: A section is flagged "speed_varies" when its segment speeds spread by more than this
#: fraction of the mean (the network-map store's rule).
SPEED_SPREAD_FLAG = 0.1

# What a worker returns for one run: one "run" row (its status), and the result rows of the
# command (derive and separate: one per section x band; identify: one per section).
_RUN_FIELDS: Tuple[Tuple[str, str], ...] = (
    ("run_key", "long"),
    ("kind", "string"),
    ("status", "string"),
    ("reason", "string"),
    ("samples", "long"),
    ("sections", "long"),
    ("sections_skipped", "long"),
    ("faults", "long"),
    ("skipped_json", "string"),
    ("faults_json", "string"),
    ("first_position_m", "double"),
)
_DERIVE_FIELDS: Tuple[Tuple[str, str], ...] = (
    ("section", "long"),
    ("start_m", "double"),
    ("end_m", "double"),
    ("speed_mps", "double"),
    ("speed_min_mps", "double"),
    ("speed_max_mps", "double"),
    ("segments_used", "long"),
    ("excluded_length_m", "double"),
    ("foundation_stiffness", "double"),
    ("foundation_damping", "double"),
    ("track_source", "string"),
    ("flags", "string"),
    ("wavelength_m", "double"),
    ("level_db", "double"),
    ("limit_db", "double"),
    ("exceedance_db", "double"),
    ("exceeds_limit", "boolean"),
    ("sleeper_passing", "boolean"),
)
_IDENTIFY_FIELDS: Tuple[Tuple[str, str], ...] = (
    ("section", "long"),
    ("start_m", "double"),
    ("end_m", "double"),
    ("speed_mps", "double"),
    ("segments_used", "long"),
    ("foundation_stiffness", "double"),
    ("foundation_damping", "double"),
    ("stiffness_std_error", "double"),
    ("damping_std_error", "double"),
    ("ballast_stiffness", "double"),
    ("ballast_damping", "double"),
    ("ballast_stiffness_std_error", "double"),
    ("fitted_p2_hz", "double"),
    ("detected_peak_hz", "double"),
    ("residual_rms_db", "double"),
    ("trustworthy", "boolean"),
    ("converged", "boolean"),
    ("termination", "string"),
    ("flags", "string"),
    ("warnings", "string"),
    ("section_json", "string"),
)
_SEPARATE_FIELDS: Tuple[Tuple[str, str], ...] = (
    ("section", "long"),
    ("start_m", "double"),
    ("end_m", "double"),
    ("psd_end_m", "double"),
    ("speed_mps", "double"),
    ("revolutions", "long"),
    ("circumference_m", "double"),
    ("component", "string"),
    ("wavelength_m", "double"),
    ("level_db", "double"),
    ("limit_db", "double"),
    ("exceedance_db", "double"),
)
#: The band lists of a `separate --json` section, in the order they are written.
SEPARATE_COMPONENTS: Tuple[str, ...] = ("rail", "wheel", "combined", "rail_psd_subtraction")

_RESULT_FIELDS: Dict[str, Tuple[Tuple[str, str], ...]] = {
    "derive": _DERIVE_FIELDS,
    "identify": _IDENTIFY_FIELDS,
    "separate": _SEPARATE_FIELDS,
}


def _worker_fields(command: str) -> Tuple[Tuple[str, str], ...]:
    """The worker's output columns for `command`: the run fields, then the result fields."""
    return _RUN_FIELDS + _RESULT_FIELDS[command]


def _worker_schema(command: str) -> str:
    """The worker's output as a Spark DDL schema."""
    return ", ".join(f"{n} {t}" for n, t in _worker_fields(command))


_WORKER_FIELDS = _worker_fields("derive")
_WORKER_SCHEMA = _worker_schema("derive")

#: Columns of OUT/bands, in order (the store's, then the extras).
BAND_COLUMNS: Tuple[str, ...] = (
    "run_id",
    "line",
    "date",
    "run_time",
    "run_timestamp_s",
    "direction",
    "track",
    "vehicle",
    "channel",
    "recording",
    "chainage_source",
    "ingested_unix_s",
    "section",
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
    "flags",
    "wavelength_m",
    "level_db",
    "limit_db",
    "exceedance_db",
    "exceeds_limit",
    "sleeper_passing",
    "section_chainage_start_m",
    "section_chainage_end_m",
)

#: Columns of OUT/runs, in order.
RUN_COLUMNS: Tuple[str, ...] = (
    "run_id",
    "status",
    "reason",
    "warnings",
    "samples",
    "sections",
    "sections_skipped",
    "faults",
    "skipped_json",
    "faults_json",
    "file",
    "line",
    "date",
    "run_time",
    "direction",
    "chainage_start_m",
    "track",
    "vehicle",
    "channel",
    "recording",
)

# Analysis options each command passes on (keyword names of railrough.derive/identify/separate,
# the CLI's long options in snake_case).
_OPTION_NAMES: Dict[str, Tuple[str, ...]] = {
    "derive": ("start", "segment_length", "segments", "overlap", "speed", "point_h"),
    "identify": (
        "start",
        "segment_length",
        "segments",
        "overlap",
        "speed",
        "roughness_order",
        "roughness_bands",
        "fmin",
        "fmax",
    ),
    "separate": (
        "start",
        "segment_length",
        "segments",
        "speed",
        "revolutions",
        "wheel_diameter",
        "no_estimate_circumference",
        "circumference_search",
        "no_leak_correction",
    ),
}


# --------------------------------------------------------------------------------------
# The worker: one run's samples in, plain rows out (no Spark needed; tested on its own).
# --------------------------------------------------------------------------------------

_MODELS: Dict[str, Any] = {}


def _model(model_toml: str) -> Any:
    """The model for `model_toml`, parsed once per worker process."""
    m = _MODELS.get(model_toml)
    if m is None:
        import railrough

        m = railrough.Model.from_toml_str(model_toml)
        _MODELS[model_toml] = m
    return m


def _arrow_column(table: Any, name: str) -> Optional[np.ndarray]:
    """An Arrow table's column as a float64 numpy array (nulls as NaN), None when absent.

    A float64 column without nulls in one chunk (what the job's grouped map hands over) is a
    view of the Arrow buffer, not a copy."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if name not in table.column_names:
        return None
    col = table.column(name)
    if col.type != pa.float64():
        try:
            col = pc.cast(col, pa.float64())
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            import railrough

            raise railrough.InputError(
                f"column {name} holds {col.type} values, not numbers"
            ) from None
    if isinstance(col, pa.ChunkedArray):  # a Table's column; a RecordBatch has Arrays
        col = col.chunk(0) if col.num_chunks == 1 else col.combine_chunks()
    return col.to_numpy(zero_copy_only=False)


def _sample_arrays(samples: Any) -> Dict[str, Optional[np.ndarray]]:
    """The sample columns of a run (a pyarrow Table, a pandas DataFrame or a mapping of
    arrays) as float64 numpy arrays with NaN for nulls (None where a column is absent)."""
    out: Dict[str, Optional[np.ndarray]] = {}
    if hasattr(samples, "column_names"):  # pyarrow.Table or RecordBatch
        for name in SAMPLE_COLUMNS:
            out[name] = _arrow_column(samples, name)
        return out
    cols = samples.columns if isinstance(samples, pd.DataFrame) else samples
    for name in SAMPLE_COLUMNS:
        if name not in cols:
            out[name] = None
            continue
        values = samples[name]
        if isinstance(values, pd.Series):
            values = pd.to_numeric(values, errors="coerce").to_numpy(
                dtype=np.float64, na_value=np.nan
            )
        out[name] = np.asarray(values, dtype=np.float64)
    return out


def _some(values: Optional[np.ndarray]) -> Optional[np.ndarray]:
    """`values`, or None when absent, empty or entirely NaN (a column a run does not use)."""
    if values is None or values.size == 0 or np.isnan(values).all():
        return None
    return values


def _prepare(
    command: str, samples: Any, options: Optional[Dict[str, Any]]
) -> Tuple[np.ndarray, Dict[str, Any]]:
    """The acceleration (m/s^2) and keyword arguments (time s, position m or speed m/s,
    the options) of one run for railrough.`command`, its rows sorted by time (stably)."""
    import railrough

    cols = _sample_arrays(samples)
    t, accel = cols["time_s"], cols["accel_mps2"]
    if t is None:
        raise railrough.InputError("the run has no time_s column")
    if accel is None:
        raise railrough.InputError("the run has no accel_mps2 column")
    missing = int(np.isnan(t).sum())
    if missing:
        raise railrough.InputError(
            f"{missing} of the run's {t.size} samples have no time_s (null or NaN)"
        )
    position, speed = _some(cols["position_m"]), _some(cols["speed_mps"])
    order = None
    if t.size > 1 and not bool(np.all(t[1:] >= t[:-1])):
        order = np.argsort(t, kind="stable")

    def arranged(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a if order is None else a[order])

    kwargs: Dict[str, Any] = {
        k: v for k, v in (options or {}).items() if v is not None and v is not False
    }
    unknown = sorted(set(kwargs) - set(_OPTION_NAMES[command]))
    if unknown:
        raise railrough.InputError(
            f"{command}: unknown option(s) {', '.join(unknown)} "
            f"(valid: {', '.join(_OPTION_NAMES[command])})"
        )
    if position is not None:
        kwargs["position"] = arranged(position)
    elif speed is not None:
        if "speed" in kwargs:
            raise railrough.InputError(
                "the run has a speed_mps column and a constant speed was given too"
            )
        kwargs["speed"] = arranged(speed)
    kwargs["time"] = arranged(t)
    return arranged(accel), kwargs


def run_command(
    command: str, samples: Any, model_toml: str, options: Optional[Dict[str, Any]] = None
) -> Dict[str, Any]:
    """Runs ``railrough COMMAND`` (derive, identify or separate) on one run's samples;
    returns the command's ``--json`` document as a dict.

    `samples` holds the run's rows in any order (a pyarrow Table, a pandas DataFrame or a
    mapping of arrays) with ``time_s`` (s), ``accel_mps2`` (m/s^2) and ``position_m`` (m)
    or ``speed_mps`` (m/s); `model_toml` is a model file's text; `options` the command's
    keyword options (see ``_OPTION_NAMES``; e.g. ``start`` m, ``segment_length`` m,
    ``segments``). Rows are sorted by time (stably) and handed to the core as arrays
    exactly as a CSV of the same rows in that order would be read, so the result equals
    the CLI's. Raises ``railrough.InputError`` (a ``ValueError``) for a run that cannot be
    analysed.
    """
    accel, kwargs = _prepare(command, samples, options)
    return _command_fn(command)(accel, model=_model(model_toml), **kwargs).to_dict()


def _command_fn(command: str) -> Callable[..., Any]:
    """railrough.derive, railrough.identify or railrough.separate."""
    import railrough

    return {
        "derive": railrough.derive,
        "identify": railrough.identify,
        "separate": railrough.separate,
    }[command]


def derive_run(
    samples: Any, model_toml: str, options: Optional[Dict[str, Any]] = None
) -> Dict[str, Any]:
    """``railrough derive --json`` of one run's samples (see :func:`run_command`)."""
    return run_command("derive", samples, model_toml, options)


def _flags(section: Dict[str, Any]) -> str:
    """The store's section flags: "segments_excluded", "speed_varies" (comma-separated)."""
    flags = []
    if section.get("segments_excluded"):
        flags.append("segments_excluded")
    v = section.get("speed_mps") or 0.0
    if v > 0.0 and (section["speed_max_mps"] - section["speed_min_mps"]) / v > SPEED_SPREAD_FLAG:
        flags.append("speed_varies")
    return ",".join(flags)


def _derive_rows(report: Dict[str, Any], add: Callable[..., None]) -> None:
    """One row per section x band of a derive document."""
    for s in report.get("sections", []):
        common = {
            "section": s["index"],
            "start_m": s["start_m"],
            "end_m": s["end_m"],
            "speed_mps": s["speed_mps"],
            "speed_min_mps": s["speed_min_mps"],
            "speed_max_mps": s["speed_max_mps"],
            "segments_used": s["segments_used"],
            "excluded_length_m": s["excluded_length_m"],
            "foundation_stiffness": s["foundation_stiffness"],
            "foundation_damping": s["foundation_damping"],
            "track_source": s["track_source"],
            "flags": _flags(s),
        }
        for b in s["bands"]:
            e = b.get("exceedance_db")
            add(
                common,
                wavelength_m=b["wavelength_m"],
                level_db=b["level_db"],
                limit_db=b.get("limit_db"),
                exceedance_db=e,
                exceeds_limit=bool(e is not None and e > 0.0),
                sleeper_passing=bool(b.get("sleeper_passing", False)),
            )


def _identify_rows(report: Dict[str, Any], add: Callable[..., None]) -> None:
    """One row per section of an identify document (all of it in section_json)."""
    for s in report.get("sections", []):
        row = {name: s.get(name) for name, _ in _IDENTIFY_FIELDS}
        row["section"] = s["index"]
        flags = s.get("flags") or {}
        row["flags"] = ",".join(k for k, v in flags.items() if v)
        row["warnings"] = "; ".join(str(w) for w in s.get("warnings") or [])
        row["section_json"] = json.dumps(s)
        add(row)


def _separate_rows(report: Dict[str, Any], add: Callable[..., None]) -> None:
    """One row per section x component (rail, wheel, combined, ...) x band of a separate
    document."""
    for s in report.get("sections", []):
        common = {
            "section": s["index"],
            "start_m": s["start_m"],
            "end_m": s["end_m"],
            "psd_end_m": s.get("psd_end_m"),
            "speed_mps": s["speed_mps"],
            "revolutions": s.get("revolutions"),
            "circumference_m": (s.get("circumference") or {}).get("used_m"),
        }
        for component in SEPARATE_COMPONENTS:
            part = s.get(component)
            if not isinstance(part, dict):
                continue
            for b in part.get("bands", []):
                add(
                    common,
                    component=component,
                    wavelength_m=b["wavelength_m"],
                    level_db=b["level_db"],
                    limit_db=b.get("limit_db"),
                    exceedance_db=b.get("exceedance_db"),
                )


_ROW_BUILDERS: Dict[str, Callable[[Dict[str, Any], Callable[..., None]], None]] = {
    "derive": _derive_rows,
    "identify": _identify_rows,
    "separate": _separate_rows,
}


class _Columns:
    """Output rows collected column by column and turned into one Arrow table (no pandas,
    no per-row objects handed to Spark)."""

    def __init__(self, command: str):
        self.fields = _worker_fields(command)
        self.data: Dict[str, List[Any]] = {name: [] for name, _ in self.fields}
        self.n = 0

    def add(self, *parts: Dict[str, Any], **values: Any) -> None:
        row: Dict[str, Any] = {}
        for p in parts:
            row.update(p)
        row.update(values)
        for name, col in self.data.items():
            col.append(row.get(name))
        self.n += 1

    def table(self) -> Any:
        import pyarrow as pa

        types = {"long": pa.int64(), "double": pa.float64(), "boolean": pa.bool_()}
        return pa.table(
            {
                name: pa.array(self.data[name], type=types.get(kind, pa.string()))
                for name, kind in self.fields
            }
        )


def _result_table(
    command: str, run_key: int, report: Dict[str, Any], samples: int, first_position_m: float
) -> Any:
    """The worker's Arrow table for an analysed run: its status row, then its result rows."""
    skipped = report.get("skipped", [])
    faults = report.get("faults", [])
    out = _Columns(command)
    out.add(
        run_key=run_key,
        kind="run",
        status="ok",
        reason="",
        samples=samples,
        sections=len(report.get("sections", [])),
        sections_skipped=len(skipped),
        faults=len(faults),
        skipped_json=json.dumps(skipped),
        faults_json=json.dumps(faults),
        first_position_m=first_position_m,
    )
    base = {"run_key": run_key, "kind": "band", "first_position_m": first_position_m}
    _ROW_BUILDERS[command](report, lambda *parts, **kw: out.add(base, *parts, **kw))
    return out.table()


def _failed_table(command: str, run_key: int, reason: str, samples: int) -> Any:
    out = _Columns(command)
    out.add(
        run_key=run_key,
        kind="run",
        status="failed",
        reason=reason,
        samples=samples,
        sections=0,
        sections_skipped=0,
        faults=0,
    )
    return out.table()


def _reason(err: BaseException) -> str:
    """The reason recorded for a failed run: an input error's own message (the CLI's), or
    the exception type and message of anything else."""
    import railrough

    msg = str(err).strip()
    if isinstance(err, railrough.InputError):
        return msg or type(err).__name__
    return f"{type(err).__name__}: {msg}" if msg else type(err).__name__


def _as_pandas(fn: Callable[[Tuple[Any, ...], Any], Any]) -> Callable[..., pd.DataFrame]:
    """A worker returning an Arrow table as a grouped-map function returning pandas, with
    nullable columns so that a null stays null (not NaN) in Spark."""

    def run(key: Tuple[Any, ...], pdf: pd.DataFrame) -> pd.DataFrame:
        import pyarrow as pa

        mapping = {
            pa.int64(): pd.Int64Dtype(),
            pa.float64(): pd.Float64Dtype(),
            pa.bool_(): pd.BooleanDtype(),
        }
        return fn(key, pdf).to_pandas(types_mapper=mapping.get)

    return run


def _row_count(samples: Any) -> int:
    """Samples (rows) of a run."""
    return int(samples.num_rows if hasattr(samples, "num_rows") else len(samples))


def _worker(
    model_toml: str, options: Dict[str, Any], command: str = "derive"
) -> Callable[[Tuple[Any, ...], Any], Any]:
    """The function applied to each run's group (a pandas DataFrame, or a pyarrow Table);
    returns a pyarrow Table of the worker schema and never raises for a bad run (the job
    runs it through :func:`_as_pandas` in ``groupBy().applyInPandas``)."""

    def analyse_group(key: Tuple[Any, ...], samples: Any) -> Any:
        k = key[0]
        run_key = int(k.as_py() if hasattr(k, "as_py") else k)
        try:
            accel, kwargs = _prepare(command, samples, options)
            n = int(accel.size)
            report = _command_fn(command)(accel, model=_model(model_toml), **kwargs).to_dict()
            pos = kwargs.get("position")
            first = float(pos[0]) if isinstance(pos, np.ndarray) and pos.size else 0.0
            return _result_table(command, run_key, report, n, first)
        except Exception as err:  # a bad run never stops the job: it is reported
            return _failed_table(command, run_key, _reason(err), _row_count(samples))

    return analyse_group


# --------------------------------------------------------------------------------------
# Run metadata: checked on the driver, once per run (the store's rules).
# --------------------------------------------------------------------------------------


def _days_from_civil(y: int, m: int, d: int) -> int:
    """Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's algorithm)."""
    y = y - 1 if m <= 2 else y
    era = y // 400
    yoe = y - era * 400
    mp = (m + 9) % 12
    doy = (153 * mp + 2) // 5 + d - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    return era * 146_097 + doe - 719_468


def run_timestamp_s(date: str, time_of_day: Optional[str]) -> float:
    """Seconds since 1970-01-01 UTC of a YYYY-MM-DD date and optional HH:MM[:SS] time, with
    the network-map store's rules and messages (ValueError on a malformed value)."""
    parts = date.split("-")
    bad = ValueError(f"date '{date}' is not a YYYY-MM-DD date")
    if len(parts) != 3 or [len(p) for p in parts] != [4, 2, 2]:
        raise bad
    try:
        y, m, d = (int(p) for p in parts)
    except ValueError:
        raise bad from None
    leap = (y % 4 == 0 and y % 100 != 0) or y % 400 == 0
    dim = [31, 29 if leap else 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31]
    if not 1 <= m <= 12 or d == 0 or d > dim[m - 1]:
        raise bad
    secs = float(_days_from_civil(y, m, d)) * 86_400.0
    if time_of_day:
        badt = ValueError(f"time '{time_of_day}' is not HH:MM or HH:MM:SS")
        q = time_of_day.split(":")
        if not 2 <= len(q) <= 3:
            raise badt
        try:
            h, mi = int(q[0]), int(q[1])
            s = float(q[2]) if len(q) == 3 else 0.0
        except ValueError:
            raise badt from None
        if h > 23 or mi > 59 or not 0.0 <= s < 61.0:
            raise badt
        secs += h * 3600.0 + mi * 60.0 + s
    return secs


def _rust_display(x: float) -> str:
    """A float as Rust's `{}` prints it: the shortest round-trip digits, no exponent, and no
    fraction for a whole number."""
    from decimal import Decimal

    text = format(Decimal(repr(float(x))), "f")
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return text


def check_meta(meta: Dict[str, Any]) -> Tuple[Dict[str, Any], List[str]]:
    """Normalises one run's metadata; returns it with warnings about values the store would
    refuse (a malformed date or time, an unknown direction, a chainage that is not finite).
    Metadata never fails a run (the derivation does not depend on it): a malformed value
    leaves ``run_timestamp_s`` or the chainage null. Adds ``run_timestamp_s`` and
    ``chainage_source``."""
    out = dict(meta)
    warns: List[str] = []
    date = out.get("date")
    out["run_timestamp_s"] = None
    if date:
        try:
            out["run_timestamp_s"] = run_timestamp_s(str(date), out.get("run_time") or None)
        except ValueError as e:
            warns.append(str(e))
    direction = out.get("direction")
    c0 = out.get("chainage_start_m")
    if direction in (None, ""):
        out["direction"] = "increasing"
    elif direction not in ("increasing", "decreasing"):
        warns.append(f"direction '{direction}' is neither 'increasing' nor 'decreasing'")
        c0 = None
    if c0 is not None and not (isinstance(c0, float) and math.isfinite(c0)):
        warns.append(f"chainage_start_m '{c0}' is not a finite number")
        c0 = None
    out["chainage_start_m"] = c0
    out["chainage_source"] = (
        f"position_m from {_rust_display(c0)} m, {out['direction']}" if c0 is not None else ""
    )
    return out, warns


# --------------------------------------------------------------------------------------
# The Spark job.
# --------------------------------------------------------------------------------------


@dataclass
class DeriveOutput:
    """What a job wrote: the two Parquet datasets and their run counts. `bands_path` is the
    result table (``OUT/bands`` of derive and separate, ``OUT/sections`` of identify) and
    `band_rows` its row count."""

    bands_path: str
    runs_path: str
    runs_ok: int
    runs_failed: int
    band_rows: int
    #: The OUT/runs table (one row per run), as pandas.
    runs: pd.DataFrame
    #: The command that ran: "derive", "identify" or "separate".
    command: str = "derive"


def _numeric(dt: Any) -> bool:
    from pyspark.sql import types as T

    return isinstance(
        dt,
        (
            T.DoubleType,
            T.FloatType,
            T.IntegerType,
            T.LongType,
            T.ShortType,
            T.ByteType,
            T.DecimalType,
        ),
    )


def _local_name(path: str) -> str:
    """A path without its URI scheme, percent-decoded (to compare Spark's file names)."""
    p = unquote(path)
    if p.startswith("file:"):
        p = p[len("file:") :]
        while p.startswith("//"):
            p = p[1:]
    return p


def _run_id_of_file(path: str) -> str:
    """The run a file stands for when it cannot be read: its Hive partition value
    ``run_id=...`` when it has one, else its name without the Parquet extension."""
    p = _local_name(path)
    for part in p.split("/"):
        if part.startswith("run_id="):
            return unquote(part[len("run_id=") :])
    name = posixpath.basename(p)
    for ext in (".snappy.parquet", ".parquet", ".parq", ".pq"):
        if name.endswith(ext):
            return name[: -len(ext)]
    return name


def _first_line(err: BaseException) -> str:
    msg = str(err).strip().splitlines()
    return msg[0] if msg else type(err).__name__


def _normalised(df: Any, problem: Optional[str] = None) -> Any:
    """The columns the job uses, with the job's types: run_id string, sample columns double
    (null where absent), metadata strings (chainage double); `_problem` names a sample
    column that is not a number."""
    from pyspark.sql import functions as F
    from pyspark.sql import types as T

    fields = {f.name: f.dataType for f in df.schema.fields}
    cols = (
        [F.col("run_id").cast("string").alias("run_id")]
        if "run_id" in fields
        else [F.lit(None).cast("string").alias("run_id")]
    )
    problems = [problem] if problem else []
    for c in SAMPLE_COLUMNS:
        if c in fields:
            if _numeric(fields[c]):
                cols.append(F.col(c).cast("double").alias(c))
            else:
                problems.append(f"column {c} holds {fields[c].simpleString()} values, not numbers")
                cols.append(F.lit(None).cast("double").alias(c))
        else:
            cols.append(F.lit(None).cast("double").alias(c))
    for out, names in META_COLUMNS.items():
        src = next((n for n in names if n in fields), None)
        kind = "double" if out == "chainage_start_m" else "string"
        if src is None:
            cols.append(F.lit(None).cast(kind).alias(out))
        elif kind == "double" and not _numeric(fields[src]):
            cols.append(F.col(src).cast("string").cast("double").alias(out))
        elif out == "date" and isinstance(fields[src], (T.DateType, T.TimestampType)):
            cols.append(F.date_format(F.col(src), "yyyy-MM-dd").alias(out))
        elif out == "run_time" and isinstance(fields[src], T.TimestampType):
            cols.append(F.date_format(F.col(src), "HH:mm:ss").alias(out))
        else:
            cols.append(F.col(src).cast(kind).alias(out))
    cols.append(F.lit("; ".join(problems) if problems else None).cast("string").alias("_problem"))
    cols.append(F.input_file_name().alias("_file"))
    return df.select(*cols)


def _footer_error(spark: Any, path: str) -> Optional[str]:
    """Why the Parquet footer of `path` cannot be read (None when it can), read on the driver
    through the Hadoop file system, without a Spark task."""
    jvm = spark.sparkContext._jvm
    conf = spark.sparkContext._jsc.hadoopConfiguration()
    try:
        hp = jvm.org.apache.hadoop.fs.Path(path)
        f = jvm.org.apache.parquet.hadoop.util.HadoopInputFile.fromPath(hp, conf)
        jvm.org.apache.parquet.hadoop.ParquetFileReader.open(f).close()
        return None
    except Exception as e:  # Py4JJavaError: the Java exception's message
        java = getattr(e, "java_exception", None)
        msg = str(java.getMessage()) if java is not None else _first_line(e)
        return msg


def _list_files(spark: Any, path: str) -> List[str]:
    """The data files of a dataset (Spark's listing: hidden and `_` files left out)."""
    listing = spark.read.format("binaryFile").load(path).select("path")
    return sorted(r[0] for r in listing.collect())


def _read_dataset(spark: Any, path: str) -> Tuple[Any, List[Tuple[str, str]], List[str]]:
    """Reads the samples; returns (normalised DataFrame, unreadable files with the error,
    the sample columns some file has with numbers).

    The fast path reads every file's footer in parallel and merges the schemas. When the
    schemas conflict (a column of strings in one file, of doubles in another), files are
    read one schema at a time, each group normalised on its own, so that a file of the wrong
    type fails its runs only.
    """
    from functools import reduce

    reader = spark.read.option("ignoreCorruptFiles", "true")
    unreadable: List[Tuple[str, str]] = []
    try:
        df = reader.option("mergeSchema", "true").parquet(path)
        groups = [_normalised(df)]
        schemas = [df.schema]
    except Exception as merge_err:  # conflicting schemas, or no readable footer at all
        files = _list_files(spark, path)
        if not files:
            raise ValueError(f"{path}: no data files ({_first_line(merge_err)})") from None
        by_schema: Dict[str, Tuple[Any, List[str]]] = {}
        for f in files:
            err = _footer_error(spark, f)
            if err is None:
                try:
                    schema = spark.read.option("basePath", path).parquet(f).schema
                except Exception as e:
                    err = _first_line(e)
            if err is not None:
                unreadable.append((f, err))
                continue
            key = schema.json()
            by_schema.setdefault(key, (schema, []))[1].append(f)
        if not by_schema:
            raise ValueError(f"{path}: no readable Parquet file") from None
        schemas = [schema for schema, _ in by_schema.values()]
        groups = [
            _normalised(
                spark.read.schema(schema)
                .option("basePath", path)
                .option("ignoreCorruptFiles", "true")
                .parquet(*fs)
            )
            for schema, fs in by_schema.values()
        ]
    df = reduce(lambda a, b: a.unionByName(b), groups)
    present = [
        c
        for c in SAMPLE_COLUMNS
        if any(f.name == c and _numeric(f.dataType) for s in schemas for f in s.fields)
    ]
    return df, unreadable, present


#: The most distinct metadata combinations per (file, run) that the driver reduces itself.
#: A dataset has a few per run; only a metadata column that varies from row to row (a
#: per-sample timestamp in a `time` column, say) makes more, and then the reduction stays in
#: Spark instead of collecting that many rows.
DRIVER_COMBINATIONS = 100_000


def _meta_frame(
    spark: Any, df: Any, driver_combinations: int = DRIVER_COMBINATIONS
) -> Tuple[pd.DataFrame, pd.DataFrame]:
    """Per (file, run) aggregates, collected: the run metadata (lowest and highest value of
    each column), sample counts, problems; and per file its row count."""
    from pyspark.sql import functions as F

    # First the distinct metadata combinations with their counts: a hash aggregation over
    # the sample rows (min/max of strings over every row would sort them all).
    keys = ["_file", "run_id", "_problem", *META_COLUMNS]
    combos = df.groupBy(*keys).agg(F.count(F.lit(1)).alias("samples"))
    combos = combos.withColumn("run_key", F.xxhash64("run_id"))
    # Then the lowest and highest value of each column per (file, run) over those few rows.
    # On the driver when they are few: Spark's min/max of strings is a sort aggregation
    # whose tasks cost more than the scan itself (measured on 4 runs x 1 min, local[1]:
    # 16-25 s for both stages in Spark against 4.6-6.5 s with this reduction on the driver).
    few = combos.limit(driver_combinations + 1).toPandas()
    if len(few) <= driver_combinations:
        per = _per_file_and_run(few)
    else:
        aggs = [
            F.sum("samples").alias("samples"),
            F.max("_problem").alias("_problem"),
            F.first("run_key").alias("run_key"),
        ]
        for c in META_COLUMNS:
            # The lowest and highest value: they differ when a run has two values.
            aggs.append(F.min(c).alias(c))
            aggs.append(F.max(c).alias(f"_max_{c}"))
        per = combos.groupBy("_file", "run_id").agg(*aggs).toPandas()
    return per, per.groupby("_file", dropna=False)["samples"].sum().reset_index()


def _per_file_and_run(combos: pd.DataFrame) -> pd.DataFrame:
    """The reduction Spark's ``groupBy("_file", "run_id").agg(sum, max, min, max, ...)``
    makes of the metadata combinations, done in pandas: per (file, run, with a missing run
    id a group of its own) the samples summed, the greatest problem text, and the lowest
    and highest value of each metadata column, nulls left out as Spark leaves them out."""

    def present(values: List[Any]) -> List[Any]:
        return [v for v in values if v is not None and not _isnan(v)]

    rows = []
    for (f, rid), g in combos.groupby(["_file", "run_id"], dropna=False, sort=False):
        row: Dict[str, Any] = {
            "_file": f,
            "run_id": None if _isnan(rid) else rid,
            "samples": int(g["samples"].sum()),
            "_problem": max(present(g["_problem"].tolist()), default=None),
            "run_key": g["run_key"].iloc[0],
        }
        for c in META_COLUMNS:
            vals = present(g[c].tolist())
            row[c] = min(vals, default=None)
            row[f"_max_{c}"] = max(vals, default=None)
        rows.append(row)
    columns = ["_file", "run_id", "samples", "_problem", "run_key"]
    for c in META_COLUMNS:
        columns += [c, f"_max_{c}"]
    per = pd.DataFrame(rows, columns=columns)
    for c in ("chainage_start_m", "_max_chainage_start_m"):
        per[c] = pd.to_numeric(per[c]).astype("float64")
    return per


def _runs_meta(per: pd.DataFrame) -> Tuple[pd.DataFrame, List[Dict[str, Any]]]:
    """One row per run from the per-(file, run) aggregates, with its problem (or None), and
    the failed rows for samples without a run_id."""
    no_id: List[Dict[str, Any]] = []
    rows = []
    for rid, g in per.groupby("run_id", dropna=True, sort=True):
        meta: Dict[str, Any] = {"run_id": str(rid)}
        problem = None
        warns: List[str] = []
        for c in META_COLUMNS:
            vals = {
                v
                for v in g[c].tolist() + g[f"_max_{c}"].tolist()
                if v is not None and not (isinstance(v, float) and math.isnan(v))
            }
            ordered = sorted(vals, key=str)
            if len(ordered) > 1:
                shown = ", ".join(repr(v) for v in ordered[:2])
                warns.append(
                    f"metadata column {c} has more than one value in the run ({shown}); "
                    f"the first is used"
                )
            v = ordered[0] if ordered else None
            meta[c] = (
                float(v)
                if c == "chainage_start_m" and v is not None
                else (None if v is None else str(v))
            )
        p = [x for x in g["_problem"].tolist() if isinstance(x, str) and x]
        if p:
            problem = p[0]
        meta, meta_warns = check_meta(meta)
        meta["samples"] = int(g["samples"].sum())
        meta["run_key"] = int(g["run_key"].iloc[0])
        meta["_problem"] = problem
        meta["warnings"] = "; ".join(warns + meta_warns)
        rows.append(meta)
    for _, r in per[per["run_id"].isna()].iterrows():
        f = str(r["_file"])
        no_id.append(
            {
                "run_id": _run_id_of_file(f),
                "status": "failed",
                "reason": f"{int(r['samples'])} samples in {_local_name(f)} have no run_id",
                "samples": int(r["samples"]),
                "file": _local_name(f),
            }
        )
    cols = [
        "run_id",
        "run_key",
        "samples",
        "_problem",
        "warnings",
        "run_timestamp_s",
        "chainage_source",
    ] + list(META_COLUMNS)
    return pd.DataFrame(rows, columns=cols), no_id


def _exists(spark: Any, path: str) -> bool:
    """Whether `path` exists (any Hadoop file system)."""
    jvm = spark.sparkContext._jvm
    p = jvm.org.apache.hadoop.fs.Path(path)
    return bool(p.getFileSystem(spark.sparkContext._jsc.hadoopConfiguration()).exists(p))


def _write_atomic(spark: Any, df: Any, final: str, overwrite: bool) -> None:
    """Writes `df` as Parquet under a hidden temporary name beside `final`, then renames it
    into place (one rename on the Hadoop file system; an older output is removed first when
    `overwrite`)."""
    jvm = spark.sparkContext._jvm
    conf = spark.sparkContext._jsc.hadoopConfiguration()
    parent, name = posixpath.split(final.rstrip("/"))
    tmp = posixpath.join(parent, f".{name}.tmp-{uuid.uuid4().hex}")
    df.write.mode("error").parquet(tmp)
    src = jvm.org.apache.hadoop.fs.Path(tmp)
    dst = jvm.org.apache.hadoop.fs.Path(final)
    fs = dst.getFileSystem(conf)
    if fs.exists(dst):
        if not overwrite:
            fs.delete(src, True)
            raise FileExistsError(f"{final} exists (use --overwrite to replace it)")
        fs.delete(dst, True)
    if not fs.rename(src, dst):
        raise OSError(f"cannot move {tmp} to {final}")


#: Rows per Arrow batch handed to the Python workers (Spark's default). 200 000 rows per batch
#: measured the same (4 runs x 1 min, local[1]: 49.4 CPU-s against 47.0 and 50.8 s).
ARROW_BATCH_ROWS = 10_000

#: The result table each command writes beside OUT/runs.
RESULT_NAMES: Dict[str, str] = {"derive": "bands", "identify": "sections", "separate": "bands"}


def _options_of(command: str, given: Dict[str, Any]) -> Dict[str, Any]:
    """The command's options that were given (None and False left out); ValueError naming
    an option the command does not take."""
    out = {k: v for k, v in given.items() if v is not None and v is not False}
    unknown = sorted(set(out) - set(_OPTION_NAMES[command]))
    if unknown:
        raise ValueError(
            f"{command}: unknown option(s) {', '.join(unknown)} "
            f"(valid: {', '.join(_OPTION_NAMES[command])})"
        )
    return out


def derive_dataset(
    spark: Any,
    input_path: str,
    model_toml: str,
    output: str,
    *,
    start: Optional[float] = None,
    segment_length: Optional[float] = None,
    segments: Optional[int] = None,
    overlap: Optional[float] = None,
    speed: Optional[float] = None,
    point_h: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    partitions: Optional[int] = None,
) -> DeriveOutput:
    """Derives every run of the Parquet sample dataset at `input_path` with the model
    `model_toml` (a model file's TOML text) and writes ``output/bands`` and
    ``output/runs`` (see the module documentation). Options as ``railrough derive``'s:
    `start` (m), `segment_length` (m), `segments`, `overlap` (fraction), `speed` (m/s,
    constant, for runs with neither positions nor speeds), `point_h`.

    Raises ValueError for a bad model or options and when no file of the dataset can be
    read, FileExistsError when an output exists and not `overwrite`; a bad run is reported
    in ``output/runs`` and does not stop the job. `progress` prints what is done to standard
    error. `partitions` bounds the number of partitions the runs are spread over (default:
    4 x the session's default parallelism; each partition holds whole runs).
    """
    options = dict(
        start=start,
        segment_length=segment_length,
        segments=segments,
        overlap=overlap,
        speed=speed,
        point_h=point_h,
    )
    return run_dataset(
        spark,
        "derive",
        input_path,
        model_toml,
        output,
        options,
        overwrite=overwrite,
        progress=progress,
        partitions=partitions,
    )


def identify_dataset(
    spark: Any,
    input_path: str,
    model_toml: str,
    output: str,
    *,
    overwrite: bool = False,
    progress: bool = True,
    partitions: Optional[int] = None,
    **options: Any,
) -> DeriveOutput:
    """``railrough identify`` on every run of the dataset: writes ``output/sections`` (one
    row per run x section: the identified ``foundation_stiffness`` N/m^2 and
    ``foundation_damping`` N s/m^2 with their standard errors, the P2 frequencies in Hz,
    flags and the whole section of ``identify --json`` as ``section_json``) and
    ``output/runs``. Options as ``identify``'s, in snake_case (`start` m,
    `segment_length` m, `segments`, `overlap`, `speed` m/s, `roughness_order`,
    `roughness_bands`, `fmin` Hz, `fmax` Hz). Errors as :func:`derive_dataset`."""
    return run_dataset(
        spark,
        "identify",
        input_path,
        model_toml,
        output,
        options,
        overwrite=overwrite,
        progress=progress,
        partitions=partitions,
    )


def separate_dataset(
    spark: Any,
    input_path: str,
    model_toml: str,
    output: str,
    *,
    overwrite: bool = False,
    progress: bool = True,
    partitions: Optional[int] = None,
    **options: Any,
) -> DeriveOutput:
    """``railrough separate`` on every run of the dataset: writes ``output/bands`` (one row
    per run x section x component x band; ``component`` is ``rail``, ``wheel``,
    ``combined`` or ``rail_psd_subtraction``, levels in dB re 1 um) and ``output/runs``.
    Options as ``separate``'s, in snake_case (`start` m, `segment_length` m, `segments`,
    `speed` m/s, `revolutions`, `wheel_diameter` m, `no_estimate_circumference`,
    `circumference_search` percent, `no_leak_correction`). Errors as
    :func:`derive_dataset`."""
    return run_dataset(
        spark,
        "separate",
        input_path,
        model_toml,
        output,
        options,
        overwrite=overwrite,
        progress=progress,
        partitions=partitions,
    )


def run_dataset(
    spark: Any,
    command: str,
    input_path: str,
    model_toml: str,
    output: str,
    options: Optional[Dict[str, Any]] = None,
    *,
    overwrite: bool = False,
    progress: bool = True,
    partitions: Optional[int] = None,
) -> DeriveOutput:
    """Runs `command` (``derive``, ``identify`` or ``separate``) on every run of the
    dataset; see :func:`derive_dataset`, :func:`identify_dataset`,
    :func:`separate_dataset`."""
    t0 = time.monotonic()

    def log(msg: str) -> None:
        if progress:
            print(f"railrough.spark: {msg} ({time.monotonic() - t0:.1f} s)", file=sys.stderr)

    if command not in RESULT_NAMES:
        raise ValueError(f"unknown command '{command}' (derive, identify or separate)")
    _model(model_toml)  # a bad model fails here, on the driver, with the file's message
    options = _options_of(command, dict(options or {}))
    results_path = posixpath.join(output.rstrip("/"), RESULT_NAMES[command])
    runs_path = posixpath.join(output.rstrip("/"), "runs")
    if not overwrite:
        for p in (results_path, runs_path):
            if _exists(spark, p):
                raise FileExistsError(f"{p} exists (use --overwrite to replace it)")
    conf_key = "spark.sql.execution.arrow.maxRecordsPerBatch"
    saved = spark.conf.get(conf_key, None)
    spark.conf.set(conf_key, str(ARROW_BATCH_ROWS))
    try:
        return _run_dataset(
            spark,
            command,
            input_path,
            model_toml,
            options,
            results_path,
            runs_path,
            overwrite,
            log,
            partitions,
        )
    finally:
        if saved is None:
            spark.conf.unset(conf_key)
        else:
            spark.conf.set(conf_key, saved)


def _run_dataset(
    spark: Any,
    command: str,
    input_path: str,
    model_toml: str,
    options: Dict[str, Any],
    results_path: str,
    runs_path: str,
    overwrite: bool,
    log: Callable[[str], None],
    partitions: Optional[int],
) -> DeriveOutput:
    from pyspark import StorageLevel
    from pyspark.sql import functions as F

    ingested = time.time()
    df, unreadable, present = _read_dataset(spark, input_path)
    per, files_seen = _meta_frame(spark, df)
    runs_meta, no_id = _runs_meta(per)
    log(
        f"read {len(files_seen)} file(s), {len(runs_meta)} run(s), "
        f"{int(per['samples'].sum())} samples"
    )

    # Files Spark skipped as corrupt on the fast path: listed but gave no row.
    if not unreadable:
        seen = {_local_name(f) for f in files_seen["_file"].tolist()}
        for f in _list_files(spark, input_path):
            if _local_name(f) not in seen:
                err = _footer_error(spark, f)
                if err is not None:
                    unreadable.append((f, err))
                elif spark.read.parquet(f).count() > 0:
                    unreadable.append((f, "its rows could not be read"))

    # Runs whose (part of a) file is unreadable fail as a whole.
    failed_files: Dict[str, Dict[str, Any]] = {}
    for f, err in unreadable:
        rid = _run_id_of_file(f)
        failed_files.setdefault(
            rid,
            {
                "run_id": rid,
                "status": "failed",
                "reason": f"unreadable Parquet file {_local_name(f)}: {err}",
                "file": _local_name(f),
            },
        )
    if unreadable:
        log(f"{len(unreadable)} unreadable file(s)")
    if len(runs_meta):
        hit = runs_meta["run_id"].isin(list(failed_files))
        for i in runs_meta.index[hit]:
            runs_meta.at[i, "_problem"] = failed_files[runs_meta.at[i, "run_id"]]["reason"]

    # Hash collisions of run keys (about n^2 / 2^65): such runs are grouped by run_id.
    dup = (
        runs_meta["run_key"].duplicated(keep=False) if len(runs_meta) else pd.Series([], dtype=bool)
    )
    problems = runs_meta[runs_meta["_problem"].notna()]
    good = runs_meta["_problem"].isna() & ~dup
    good_keys = runs_meta.loc[good, "run_key"].tolist()
    collided = runs_meta.loc[runs_meta["_problem"].isna() & dup, "run_id"].tolist()

    worker = _worker(model_toml, options, command)
    schema = _worker_schema(command)
    keyed = df.withColumn("run_key", F.xxhash64("run_id"))
    results = []
    if good_keys:
        if bool(good.all()) and not no_id:
            samples = keyed.select("run_key", *present)  # every row belongs to a good run
        else:
            keys_df = spark.createDataFrame([(int(k),) for k in good_keys], "run_key long")
            samples = keyed.join(F.broadcast(keys_df), "run_key", "inner").select(
                "run_key", *present
            )
        # One shuffle, into about one partition per run (at most `partitions`): the
        # grouping below reuses this partitioning. Each group reaches the worker as Arrow
        # record batches (no pandas conversion).
        n = max(1, min(len(good_keys), partitions or 4 * spark.sparkContext.defaultParallelism))
        samples = samples.repartition(n, "run_key")
        results.append(samples.groupBy("run_key").applyInPandas(_as_pandas(worker), schema))
    if collided:
        # Grouped by the string id; the key in the output is -1 - the run's index in `collided`.
        idx = {r: i for i, r in enumerate(collided)}
        sub = keyed.filter(F.col("run_id").isin(collided)).select("run_id", *present)
        sub = sub.repartition(len(collided), "run_id")

        def by_id(key: Tuple[Any, ...], pdf: pd.DataFrame) -> Any:
            import pyarrow as pa

            i = idx[key[0]]
            out = worker((-1 - i,), pdf.drop(columns=["run_id"]))
            return out.set_column(0, "run_key", pa.array([-1 - i] * out.num_rows, pa.int64()))

        results.append(sub.groupBy("run_id").applyInPandas(_as_pandas(by_id), schema))
        for r, i in idx.items():
            runs_meta.loc[runs_meta["run_id"] == r, "run_key"] = -1 - i

    meta_cols = ["run_key", "run_id", "run_timestamp_s", "chainage_source"] + [
        c for c in META_COLUMNS
    ]
    meta_sdf = spark.createDataFrame(
        runs_meta[meta_cols].astype(object).where(runs_meta[meta_cols].notna(), None),
        "run_key long, run_id string, run_timestamp_s double, chainage_source string, "
        + ", ".join(
            f"{c} {'double' if c == 'chainage_start_m' else 'string'}" for c in META_COLUMNS
        ),
    )
    run_rows: List[Dict[str, Any]] = []
    if results:
        from functools import reduce

        derived = reduce(lambda a, b: a.unionByName(b), results).persist(
            StorageLevel.MEMORY_AND_DISK
        )
        try:
            rows = derived.filter(F.col("kind") == "band")
            table = _results_out(command, rows, meta_sdf, ingested)
            _write_atomic(spark, table, results_path, overwrite)
            log(f"{'derived' if command == 'derive' else command} and wrote {results_path}")
            got = derived.filter(F.col("kind") == "run").select(*(n for n, _ in _RUN_FIELDS))
            got = got.toPandas()
        finally:
            derived.unpersist()
        key_to_id = dict(zip(runs_meta["run_key"].astype(int), runs_meta["run_id"]))
        for r in got.to_dict("records"):
            r = {k: (None if v is pd.NA or _isnan(v) else v) for k, v in r.items()}
            r["run_id"] = key_to_id[int(r["run_key"])]
            run_rows.append(r)
    else:
        empty = spark.createDataFrame([], schema)
        _write_atomic(
            spark, _results_out(command, empty, meta_sdf, ingested), results_path, overwrite
        )
    for _, m in problems.iterrows():
        run_rows.append(
            {
                "run_id": m["run_id"],
                "status": "failed",
                "reason": m["_problem"],
                "samples": int(m["samples"]),
                "sections": 0,
                "sections_skipped": 0,
                "faults": 0,
                "file": failed_files.get(m["run_id"], {}).get("file"),
            }
        )
    known = set(runs_meta["run_id"]) if len(runs_meta) else set()
    run_rows.extend(v for k, v in failed_files.items() if k not in known)
    run_rows.extend(no_id)
    runs = _runs_table(run_rows, runs_meta)
    _write_atomic(spark, _runs_sdf(spark, runs), runs_path, overwrite)
    result_rows = int(spark.read.parquet(results_path).count())
    log(f"wrote {runs_path}")
    ok = int((runs["status"] == "ok").sum())
    return DeriveOutput(
        results_path, runs_path, ok, int(len(runs) - ok), result_rows, runs, command
    )


def _isnan(v: Any) -> bool:
    return isinstance(v, float) and math.isnan(v)


def _results_out(command: str, rows: Any, meta_sdf: Any, ingested: float) -> Any:
    """The result table of `command` from the workers' result rows and the run metadata."""
    if command == "derive":
        return _bands(rows, meta_sdf, ingested)
    from pyspark.sql import functions as F

    j = rows.join(F.broadcast(meta_sdf), "run_key", "inner")
    sign = F.when(F.col("direction") == "decreasing", F.lit(-1.0)).otherwise(F.lit(1.0))
    c0 = F.col("chainage_start_m")
    ca = c0 + sign * (F.col("start_m") - F.col("first_position_m"))
    cb = c0 + sign * (F.col("end_m") - F.col("first_position_m"))
    cols = [F.col("run_id")]
    for c in ("line", "date", "run_time", "direction", "track", "vehicle", "channel", "recording"):
        cols.append(F.coalesce(F.col(c), F.lit("")).alias(c))
    cols += [F.col(n) for n, _ in _RESULT_FIELDS[command]]
    cols += [
        F.least(ca, cb).alias("section_chainage_start_m"),
        F.greatest(ca, cb).alias("section_chainage_end_m"),
    ]
    order = ["run_id", "section"]
    if command == "separate":
        order += ["component_order", "wavelength_order"]
        comp = F.lit(len(SEPARATE_COMPONENTS))
        for i, c in reversed(list(enumerate(SEPARATE_COMPONENTS))):
            comp = F.when(F.col("component") == c, F.lit(i)).otherwise(comp)
        j = j.withColumn("component_order", comp).withColumn(
            "wavelength_order", -F.col("wavelength_m")
        )
        cols += [F.col("component_order"), F.col("wavelength_order")]
        return (
            j.select(*cols).sortWithinPartitions(*order).drop("component_order", "wavelength_order")
        )
    return j.select(*cols).sortWithinPartitions(*order)


def _bands(band_rows: Any, meta_sdf: Any, ingested: float) -> Any:
    """OUT/bands from the workers' band rows and the run metadata."""
    from pyspark.sql import functions as F

    j = band_rows.join(F.broadcast(meta_sdf), "run_key", "inner")
    sign = F.when(F.col("direction") == "decreasing", F.lit(-1.0)).otherwise(F.lit(1.0))
    c0 = F.col("chainage_start_m")
    ca = c0 + sign * (F.col("start_m") - F.col("first_position_m"))
    cb = c0 + sign * (F.col("end_m") - F.col("first_position_m"))
    cols = []
    for c in BAND_COLUMNS:
        if c == "ingested_unix_s":
            cols.append(F.lit(float(ingested)).alias(c))
        elif c in ("line", "date", "run_time", "track", "vehicle", "channel", "recording"):
            cols.append(F.coalesce(F.col(c), F.lit("")).alias(c))
        elif c == "section_chainage_start_m":
            cols.append(F.least(ca, cb).alias(c))
        elif c == "section_chainage_end_m":
            cols.append(F.greatest(ca, cb).alias(c))
        else:
            cols.append(F.col(c))
    return j.select(*cols).sortWithinPartitions("run_id", "section", F.col("wavelength_m").desc())


def _runs_table(run_rows: List[Dict[str, Any]], runs_meta: pd.DataFrame) -> pd.DataFrame:
    """OUT/runs as pandas: the status rows with the run metadata."""
    meta = {r["run_id"]: r for r in runs_meta.to_dict("records")} if len(runs_meta) else {}
    out = []
    for r in run_rows:
        m = meta.get(r["run_id"], {})
        row = {c: r.get(c) for c in RUN_COLUMNS}
        for c in META_COLUMNS:
            v = m.get(c)
            row[c] = None if v is None or (isinstance(v, float) and math.isnan(v)) else v
        row["reason"] = row["reason"] or ""
        row["warnings"] = m.get("warnings") or ""
        for c in ("samples", "sections", "sections_skipped", "faults"):
            row[c] = None if row[c] is None else int(row[c])
        out.append(row)
    out.sort(key=lambda r: (str(r["run_id"]), r["status"]))
    return pd.DataFrame(out, columns=list(RUN_COLUMNS))


def _runs_sdf(spark: Any, runs: pd.DataFrame) -> Any:
    """OUT/runs as a one-partition Spark DataFrame (a few rows per run)."""
    schema = (
        "run_id string, status string, reason string, warnings string, samples long, "
        "sections long, "
        "sections_skipped long, faults long, skipped_json string, faults_json string, "
        "file string, line string, date string, run_time string, direction string, "
        "chainage_start_m double, track string, vehicle string, channel string, "
        "recording string"
    )
    ints = {"samples", "sections", "sections_skipped", "faults"}

    def value(name: str, v: Any) -> Any:
        if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
            return None
        if name in ints:
            return int(v)
        if name == "chainage_start_m":
            return float(v)
        return str(v)

    rows = [tuple(value(n, r[n]) for n in RUN_COLUMNS) for r in runs.to_dict("records")]
    return spark.createDataFrame(rows, schema).coalesce(1)


# --------------------------------------------------------------------------------------
# Command line.
# --------------------------------------------------------------------------------------


def _positive(s: str) -> float:
    v = float(s)
    if not (math.isfinite(v) and v > 0.0):
        raise argparse.ArgumentTypeError(f"'{s}' is not a positive finite number")
    return v


def _finite(s: str) -> float:
    v = float(s)
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"'{s}' is not a finite number")
    return v


def _count(s: str) -> int:
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{s}' is not a whole number") from None
    if not 1 <= v <= 1_000_000:
        raise argparse.ArgumentTypeError(f"'{s}' is not in 1..=1000000")
    return v


def _overlap(s: str) -> float:
    v = float(s)
    if not (0.0 <= v < 0.95):
        raise argparse.ArgumentTypeError(f"'{s}' is not a fraction in [0, 0.95)")
    return v


def _common_arguments(d: argparse.ArgumentParser) -> None:
    """The job options every subcommand takes (input, model, output, Spark)."""
    d.add_argument(
        "--input",
        required=True,
        metavar="DATASET",
        help="Parquet dataset (file or folder; any Spark/Hadoop path)",
    )
    d.add_argument(
        "--model", required=True, metavar="M.TOML", help="model file (TOML), read on the driver"
    )
    d.add_argument(
        "--output",
        required=True,
        metavar="OUT",
        help="output folder: the result table and OUT/runs are written",
    )
    d.add_argument(
        "--master",
        metavar="URL",
        help="Spark master, e.g. local[2] (default: spark-submit's, else local[*])",
    )
    d.add_argument(
        "--start",
        type=_finite,
        metavar="M",
        help="start of the first section, m of position (default: each run's first sample)",
    )
    d.add_argument(
        "--speed",
        type=_positive,
        metavar="M/S",
        help="constant speed for runs with neither position_m nor speed_mps",
    )
    d.add_argument("--overwrite", action="store_true", help="replace the outputs if they exist")
    d.add_argument(
        "--partitions",
        type=_count,
        metavar="N",
        help="spread the runs over at most N partitions (default: 4 x the default parallelism)",
    )
    d.add_argument(
        "--spark-log-level",
        default="FATAL",
        metavar="LEVEL",
        help="Spark's log level (default FATAL: the job reports bad files and runs itself)",
    )


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m railrough.spark",
        description="Rail roughness for a fleet of axle-box recordings on Apache Spark.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser(
        "derive",
        help="derive every run of a Parquet sample dataset (one row per sample)",
        description=(
            "Derives every run of a Parquet dataset of samples (run_id, time_s, accel_mps2, "
            "position_m or speed_mps, optional run metadata) as `railrough derive` does and "
            "writes OUT/bands (one row per run x section x band) and OUT/runs (one row per "
            "run: status ok/failed and the reason)."
        ),
    )
    _common_arguments(d)
    d.add_argument(
        "--segment-length", type=_positive, metavar="M", help="segment length, m (default 4)"
    )
    d.add_argument("--segments", type=_count, metavar="N", help="segments per section (default 30)")
    d.add_argument(
        "--overlap",
        type=_overlap,
        metavar="FRACTION",
        help="overlap of consecutive segments (default 0.5)",
    )
    d.add_argument(
        "--point-h",
        action="store_true",
        help="divide by |H|^2 at each line (the paper's Eq. (1) literally)",
    )
    i = sub.add_parser(
        "identify",
        help="identify the track foundation of every run (one row per run x section)",
        description=(
            "Identifies the track foundation stiffness and damping per section of every run "
            "as `railrough identify` does and writes OUT/sections (one row per run x section) "
            "and OUT/runs."
        ),
    )
    _common_arguments(i)
    i.add_argument(
        "--segment-length", type=_positive, metavar="M", help="segment length, m (default 8)"
    )
    i.add_argument("--segments", type=_count, metavar="N", help="segments per section (default 30)")
    i.add_argument(
        "--overlap",
        type=_overlap,
        metavar="FRACTION",
        help="overlap of consecutive segments (default 0.5)",
    )
    i.add_argument(
        "--roughness-order", type=int, metavar="N", help="fit one roughness model of this order"
    )
    i.add_argument("--roughness-bands", metavar="TERM", help="the roughness model's band term")
    i.add_argument("--fmin", type=_positive, metavar="HZ", help="lower edge of the fit window, Hz")
    i.add_argument("--fmax", type=_positive, metavar="HZ", help="upper edge of the fit window, Hz")
    s = sub.add_parser(
        "separate",
        help="separate wheel and rail roughness of every run (one row per run x section x band)",
        description=(
            "Separates wheel and rail roughness by synchronous averaging as `railrough "
            "separate` does and writes OUT/bands (one row per run x section x component x "
            "band) and OUT/runs."
        ),
    )
    _common_arguments(s)
    s.add_argument(
        "--revolutions", type=_count, metavar="N", help="wheel revolutions per section (18)"
    )
    s.add_argument(
        "--wheel-diameter", type=_positive, metavar="M", help="nominal wheel diameter, m"
    )
    s.add_argument(
        "--no-estimate-circumference",
        action="store_true",
        help="use the nominal circumference as it is",
    )
    s.add_argument(
        "--circumference-search",
        type=_positive,
        metavar="PERCENT",
        help="half-width of the circumference search, percent",
    )
    s.add_argument("--no-leak-correction", action="store_true", help="report the levels as derived")
    s.add_argument("--segment-length", type=_positive, metavar="M", help="segment length, m")
    s.add_argument("--segments", type=_count, metavar="N", help="segments per section")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The command line; returns the exit status (0 done, also with failed runs; 1 the job
    could not run: bad model, options or dataset; 2 usage error)."""
    args = _parser().parse_args(argv)
    try:
        with open(args.model, encoding="utf-8") as fh:
            model_toml = fh.read()
    except OSError as e:
        print(f"error: cannot read --model {args.model}: {e.strerror or e}", file=sys.stderr)
        return 1
    try:
        _model(model_toml)
    except Exception as e:
        print(f"error: --model {args.model}: {e}", file=sys.stderr)
        return 1
    from pyspark.sql import SparkSession

    # From a notebook or a test with a session running, the job runs in it (and leaves it).
    existing = SparkSession.getActiveSession()
    builder = SparkSession.builder.appName(f"railrough {args.command}")
    if args.master:
        builder = builder.master(args.master)
        if args.master.startswith("local"):
            # Local workers run this interpreter (where railrough is installed).
            os.environ.setdefault("PYSPARK_PYTHON", sys.executable)
    spark = existing or builder.getOrCreate()
    if existing is None:
        spark.sparkContext.setLogLevel(args.spark_log_level)
    options = {name: getattr(args, name, None) for name in _OPTION_NAMES[args.command]}
    try:
        out = run_dataset(
            spark,
            args.command,
            args.input,
            model_toml,
            args.output,
            options,
            overwrite=args.overwrite,
            partitions=args.partitions,
        )
    except (ValueError, FileExistsError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    finally:
        if existing is None:
            spark.stop()
    what = {"derive": "derived", "identify": "identified", "separate": "separated"}
    print(
        f"{out.runs_ok} run(s) {what[args.command]}, {out.runs_failed} failed; "
        f"{out.band_rows} rows in {out.bands_path}, run status in {out.runs_path}",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    # Run through the importable module so that the workers unpickle its functions by name.
    from railrough.spark import main as _main

    sys.exit(_main())
