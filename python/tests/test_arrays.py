"""The in-memory (numpy) path gives the same numbers as the file path, and reads float64
arrays without copying them."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict

import numpy as np
import pytest

import railrough

from conftest import IDENTIFY_OPTIONS, cli_json

# Report blocks that describe where the input came from rather than what was computed:
# an in-memory recording has no file path.
INPUT_DESCRIPTION = ("recording",)


def computed(report: Dict[str, Any]) -> Dict[str, Any]:
    return {k: v for k, v in report.items() if k not in INPUT_DESCRIPTION}


def write_csv(path: Path, columns: Dict[str, np.ndarray]) -> Path:
    """A recording CSV with every value in its shortest exact form (repr)."""
    names = list(columns)
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*(columns[n].tolist() for n in names)):
            f.write(",".join(repr(v) for v in row) + "\n")
    return path


@pytest.fixture(scope="module")
def model(model_path):
    return railrough.Model.from_toml(model_path)


def test_derive_arrays_equal_derive_file(recording, recording_path, model):
    from_arrays = railrough.derive(
        recording["accel_mps2"], model=model, time=recording["time_s"],
        position=recording["position_m"],
    )
    from_file = railrough.derive_file(recording_path, model=model)
    assert computed(from_arrays.to_dict()) == computed(from_file.to_dict())
    assert len(from_arrays) >= 1


def test_identify_arrays_equal_identify_file(recording, recording_path, model):
    from_arrays = railrough.identify(
        recording["accel_mps2"], model=model, time=recording["time_s"],
        position=recording["position_m"], **IDENTIFY_OPTIONS,
    )
    from_file = railrough.identify_file(recording_path, model=model, **IDENTIFY_OPTIONS)
    assert computed(from_arrays.to_dict()) == computed(from_file.to_dict())


def test_separate_arrays_equal_separate_file(recording, recording_path, model):
    from_arrays = railrough.separate(
        recording["accel_mps2"], model=model, time=recording["time_s"],
        position=recording["position_m"],
    )
    from_file = railrough.separate_file(recording_path, model=model)
    assert computed(from_arrays.to_dict()) == computed(from_file.to_dict())


def test_sample_rate_equals_the_times_it_implies(recording, model):
    n = len(recording["accel_mps2"])
    fs = 25600.0
    with_fs = railrough.derive(
        recording["accel_mps2"], model=model, fs=fs, position=recording["position_m"]
    )
    with_time = railrough.derive(
        recording["accel_mps2"], model=model, time=np.arange(n) / fs,
        position=recording["position_m"],
    )
    assert computed(with_fs.to_dict()) == computed(with_time.to_dict())


def test_speed_array_equals_cli_on_a_speed_column(recording, tmp_path, model_path, model):
    n = len(recording["accel_mps2"])
    speed = np.full(n, 20.0)
    csv = write_csv(tmp_path / "speed.csv", {"time_s": recording["time_s"],
                                             "accel_mps2": recording["accel_mps2"],
                                             "speed_mps": speed})
    from_arrays = railrough.derive(recording["accel_mps2"], model=model,
                                   time=recording["time_s"], speed=speed)
    expected = cli_json("derive", csv, model_path)
    assert computed(from_arrays.to_dict()) == computed(expected)


def test_constant_speed_equals_cli_speed_option(recording, tmp_path, model_path, model):
    csv = write_csv(tmp_path / "no-position.csv", {"time_s": recording["time_s"],
                                                   "accel_mps2": recording["accel_mps2"]})
    from_arrays = railrough.derive(recording["accel_mps2"], model=model,
                                   time=recording["time_s"], speed=20.0)
    expected = cli_json("derive", csv, model_path, speed=20.0)
    assert computed(from_arrays.to_dict()) == computed(expected)
    # The constant speed is the speed of every section.
    assert all(s["speed_mps"] == pytest.approx(20.0, abs=1e-9)
               for s in expected["sections"])


def test_converted_inputs_equal_float64_inputs(recording, model):
    """Lists, float32-exact values in another dtype and strided views are converted."""
    accel = recording["accel_mps2"]
    time = recording["time_s"]
    position = recording["position_m"]
    reference = railrough.derive(accel, model=model, time=time, position=position)
    # A strided view of a twice-as-long interleaved array holds the same values.
    interleaved = np.empty(2 * len(accel))
    interleaved[0::2] = accel
    strided = interleaved[0::2]
    assert not strided.flags["C_CONTIGUOUS"]
    converted = railrough.derive(strided, model=model, time=time.tolist(),
                                 position=position.astype(np.longdouble))
    assert converted.to_dict() == reference.to_dict()


def test_contiguous_float64_is_passed_without_a_copy(recording):
    from railrough._api import _array

    accel = recording["accel_mps2"]
    assert _array("accel", accel) is accel
    assert _array("accel", accel[::2]) is not accel
