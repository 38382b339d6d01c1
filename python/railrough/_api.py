"""The analysis functions: arguments checked and converted here, the work done in
``railrough._native`` (Rust, with the GIL released)."""

from __future__ import annotations

import json
import math
import numbers
import os
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _native
from ._native import InputError, Model
from ._results import DeriveResult, IdentifyResult, SeparateResult

__all__ = [
    "derive",
    "derive_file",
    "identify",
    "identify_file",
    "separate",
    "separate_file",
    "simulate_file",
]

PathLike = Union[str, "os.PathLike[str]"]
ModelLike = Union[Model, PathLike]


def _model(model: Any) -> Model:
    """A Model, or the path of a model file read into one."""
    if isinstance(model, Model):
        return model
    if isinstance(model, (str, os.PathLike)):
        return Model.from_toml(os.fspath(model))
    raise InputError(
        "model must be a railrough.Model or the path of a model file, "
        f"found {type(model).__name__}"
    )


def _path(what: str, path: Any) -> str:
    if isinstance(path, (str, os.PathLike)):
        return os.fspath(path)
    raise InputError(f"{what} must be a path (str or os.PathLike), found {type(path).__name__}")


def _option_value(command: str, name: str, value: Any) -> Any:
    """An option value as JSON: bools, numbers (finite), strings and paths."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        x = float(value)
        if not math.isfinite(x):
            raise InputError(f"{command}: option `{name}` = {x}: it must be a finite number")
        return x
    raise InputError(
        f"{command}: option `{name}` must be a number, a string, a path or a bool, "
        f"found {type(value).__name__}"
    )


def _options(command: str, options: Dict[str, Any]) -> str:
    """Keyword options as the JSON object the native module reads (None means the
    default, so it is left out)."""
    clean = {
        name: _option_value(command, name, value)
        for name, value in options.items()
        if value is not None
    }
    return json.dumps(clean, allow_nan=False)


def _array(name: str, values: Any) -> Optional[np.ndarray]:
    """A 1-D contiguous float64 array: the input itself when it already is one (no copy),
    a converted copy otherwise."""
    if values is None:
        return None
    try:
        raw = np.asarray(values)
        if raw.dtype.kind == "c":
            raise InputError(f"`{name}` is complex; it must hold real numbers")
        if raw.ndim != 1:
            raise InputError(f"`{name}` must be one-dimensional, found shape {raw.shape}")
        array = np.ascontiguousarray(raw, dtype=np.float64)
    except (TypeError, ValueError) as error:
        if isinstance(error, InputError):
            raise
        raise InputError(f"`{name}` must be an array of numbers: {error}") from None
    return array


def _samples(
    command: str,
    accel: Any,
    fs: Any,
    time: Any,
    position: Any,
    speed: Any,
    options: Dict[str, Any],
) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """The native call's array arguments, and the options with a constant speed added."""
    if fs is not None and time is not None:
        raise InputError("give the sample rate fs (Hz) or the sample times time (s), not both")
    if fs is None and time is None:
        raise InputError("give the sample rate fs (Hz) or the sample times time (s)")
    rate = None
    if fs is not None:
        if isinstance(fs, np.generic):
            fs = fs.item()
        if isinstance(fs, bool) or not isinstance(fs, numbers.Real):
            raise InputError(f"fs must be a number (the sample rate in Hz), found {type(fs).__name__}")
        rate = float(fs)
        if not (math.isfinite(rate) and rate > 0.0):
            raise InputError(f"fs = {rate} Hz: the sample rate must be positive and finite")
    options = dict(options)
    speed_array = None
    if speed is not None:
        if np.ndim(speed) == 0:
            # A number is the constant speed of the CLI's --speed, in m/s.
            options["speed"] = speed
        else:
            speed_array = _array("speed", speed)
    arrays = {
        "accel": _array("accel", accel),
        "fs": rate,
        "time": _array("time", time),
        "position": _array("position", position),
        "speed": speed_array,
    }
    if arrays["accel"] is None:
        raise InputError(f"{command}: accel (m/s^2) is required")
    return arrays, options


def _on_samples(
    command: str,
    result: Any,
    accel: Any,
    model: Any,
    arrays: Tuple[Any, Any, Any, Any],
    options: Dict[str, Any],
) -> Any:
    """Runs `command` on in-memory samples (`arrays`: fs, time, position, speed) and wraps
    the report JSON in `result`."""
    native_arrays, options = _samples(command, accel, *arrays, options)
    native = getattr(_native, command)
    return result(native(_model(model), _options(command, options), **native_arrays))


def _on_file(command: str, result: Any, path: Any, model: Any, options: Dict[str, Any]) -> Any:
    """Runs `command` on a recording file and wraps the report JSON in `result`."""
    native = getattr(_native, f"{command}_file")
    return result(
        native(_model(model), _options(command, options), _path("the recording", path))
    )


def derive(
    accel: Any,
    *,
    model: ModelLike,
    fs: Optional[float] = None,
    time: Any = None,
    position: Any = None,
    speed: Any = None,
    **options: Any,
) -> DeriveResult:
    """Rail roughness spectra of an in-memory recording, section after section (the paper's
    Section 2.1; ``railrough derive``).

    Parameters
    ----------
    accel:
        Vertical axle-box acceleration per sample, m/s^2 (either sign convention; NaN marks
        a fault, and the segments it touches are left out).
    model:
        A :class:`Model`, or the path of a model file.
    fs, time:
        The sample rate in Hz, or the sample times in s (strictly increasing, uniform).
    position, speed:
        Distance travelled per sample in m (non-decreasing), or the speed: a number is a
        constant speed in m/s (the CLI's ``--speed``), an array the speed per sample in m/s.
    **options:
        The CLI's long options in snake_case, same units and defaults:
        ``segment_length`` (m, 4), ``segments`` (30), ``overlap`` (fraction, 0.5),
        ``start`` (m), ``track`` (path of ``identify`` JSON), ``wheel_spectrum`` (path),
        ``narrowband``, ``point_h``, ...

    Returns
    -------
    DeriveResult
        ``to_dict()`` equals ``railrough derive --json`` on a file of the same samples.

    Raises
    ------
    InputError
        Bad input: arrays of mismatched lengths or empty, an unknown option, a recording too
        short for one section, a train that never moves, ...
    RuntimeError
        Any other failure.
    """
    arrays = (fs, time, position, speed)
    return _on_samples("derive", DeriveResult, accel, model, arrays, options)


def derive_file(path: PathLike, *, model: ModelLike, **options: Any) -> DeriveResult:
    """Rail roughness spectra of a recording file (CSV, or Parquet when named .parquet or
    .pq), read in chunks; the same as ``railrough derive PATH --model ... --json``.

    ``options`` are the CLI's long options in snake_case (``segment_length`` in m,
    ``segments``, ``overlap``, ``start`` in m, ``speed`` in m/s for a file with neither
    ``position_m`` nor ``speed_mps``, ``track``, ``wheel_spectrum``, ...). Raises
    :class:`InputError` for bad input (a missing or invalid file, an unknown option) with
    the CLI's message.
    """
    return _on_file("derive", DeriveResult, path, model, options)


def identify(
    accel: Any,
    *,
    model: ModelLike,
    fs: Optional[float] = None,
    time: Any = None,
    position: Any = None,
    speed: Any = None,
    **options: Any,
) -> IdentifyResult:
    """Track foundation stiffness (N/m^2) and damping (N s/m^2) per section of an in-memory
    recording, fitted to the P2 resonance (the paper's Section 4; ``railrough identify``).

    The arrays are as for :func:`derive`; the model's foundation values are only a starting
    point. ``options``: ``segment_length`` (m, 8), ``segments`` (30), ``overlap``,
    ``start`` (m), ``roughness_order``, ``roughness_bands``, ``fmin`` and ``fmax`` (Hz), ...
    """
    arrays = (fs, time, position, speed)
    return _on_samples("identify", IdentifyResult, accel, model, arrays, options)


def identify_file(path: PathLike, *, model: ModelLike, **options: Any) -> IdentifyResult:
    """Track foundation per section of a recording file; the same as
    ``railrough identify PATH --model ... --json`` (options as for :func:`identify`)."""
    return _on_file("identify", IdentifyResult, path, model, options)


def separate(
    accel: Any,
    *,
    model: ModelLike,
    fs: Optional[float] = None,
    time: Any = None,
    position: Any = None,
    speed: Any = None,
    **options: Any,
) -> SeparateResult:
    """Wheel and rail roughness (dB re 1 um) per section of an in-memory recording, by
    synchronous averaging over whole wheel revolutions (the paper's Section 5;
    ``railrough separate``).

    The arrays are as for :func:`derive`. ``options``: ``revolutions`` (18),
    ``wheel_diameter`` (m, default the model's; the circumference is pi times it),
    ``segment_length`` (m, 4), ``segments`` (30), ``start`` (m), ...
    """
    arrays = (fs, time, position, speed)
    return _on_samples("separate", SeparateResult, accel, model, arrays, options)


def separate_file(path: PathLike, *, model: ModelLike, **options: Any) -> SeparateResult:
    """Wheel and rail roughness per section of a recording file; the same as
    ``railrough separate PATH --model ... --json`` (options as for :func:`separate`)."""
    return _on_file("separate", SeparateResult, path, model, options)


def simulate_file(config: PathLike) -> Dict[str, np.ndarray]:
    """A recording simulated from a simulation file (``railrough simulate --config``): the
    model's ``[vehicle]`` and ``[track]`` tables plus ``[run]`` (speed in m/s, length in m,
    sample_rate in Hz) and ``[roughness]``.

    Returns a dict of float64 arrays ``time_s`` (s), ``position_m`` (m) and ``accel_mps2``
    (m/s^2), the columns ``railrough simulate --out`` writes.
    """
    return _native.simulate_file(_path("the simulation file", config))
