"""simulate_file returns the columns `railrough simulate --out` writes."""

from __future__ import annotations

import numpy as np
import pytest

import railrough


def test_simulate_file_equals_cli_recording(simulation_path, recording):
    simulated = railrough.simulate_file(simulation_path)
    assert set(simulated) >= {"time_s", "position_m", "accel_mps2"}
    for name in ("time_s", "position_m", "accel_mps2"):
        array = simulated[name]
        assert array.dtype == np.float64 and array.ndim == 1
        # The CLI writes each value in its shortest exact form, so the file read back holds
        # the same doubles.
        np.testing.assert_array_equal(array, recording[name])
    # 67 m at 20 m/s sampled at 25.6 kHz: 3.35 s, positions up to 67 m.
    assert simulated["time_s"][1] == 1.0 / 25600.0
    assert simulated["time_s"][-1] == pytest.approx(67.0 / 20.0, abs=1.0 / 25600.0)
    assert simulated["position_m"][-1] == pytest.approx(67.0, abs=20.0 / 25600.0)


def test_simulated_arrays_feed_derive(simulation_path, model_path, recording_path):
    simulated = railrough.simulate_file(simulation_path)
    model = railrough.Model.from_toml(model_path)
    from_arrays = railrough.derive(simulated["accel_mps2"], model=model,
                                   time=simulated["time_s"], position=simulated["position_m"])
    from_file = railrough.derive_file(recording_path, model=model)
    assert from_arrays.to_dict()["sections"] == from_file.to_dict()["sections"]


def test_missing_simulation_file(tmp_path):
    with pytest.raises(railrough.InputError, match="absent.toml"):
        railrough.simulate_file(tmp_path / "absent.toml")
