"""Bad input raises railrough.InputError (a ValueError) with a message that says what is
wrong, never a crash; the message is the CLI's for the same input."""

from __future__ import annotations

import numpy as np
import pytest

import railrough

from conftest import MODEL_TOML, run_cli


@pytest.fixture(scope="module")
def model(model_path):
    return railrough.Model.from_toml(model_path)


def cli_error(*args) -> str:
    """The CLI's message for a failing command (stderr without the `error: ` prefix)."""
    out = run_cli(*args, check=False)
    assert out.returncode == 1, out.stderr
    text = out.stderr.strip()
    return text[len("error: "):] if text.startswith("error: ") else text


def test_input_error_is_a_value_error():
    assert issubclass(railrough.InputError, ValueError)


def test_missing_recording_file_has_the_cli_message(tmp_path, model, model_path):
    missing = tmp_path / "missing.csv"
    with pytest.raises(railrough.InputError) as caught:
        railrough.derive_file(missing, model=model)
    assert "missing.csv" in str(caught.value)
    assert str(caught.value) in cli_error("derive", missing, "--model", model_path)


def test_recording_too_short_has_the_cli_message(tmp_path, model, model_path):
    short = tmp_path / "short.csv"
    short.write_text("time_s,accel_mps2,position_m\n"
                     + "".join(f"{i / 25600.0!r},0.1,{i * 20.0 / 25600.0!r}\n" for i in range(500)))
    with pytest.raises(railrough.InputError) as caught:
        railrough.derive_file(short, model=model)
    assert str(caught.value) in cli_error("derive", short, "--model", model_path)


def test_missing_model_file(tmp_path):
    with pytest.raises(railrough.InputError, match="nowhere.toml"):
        railrough.Model.from_toml(tmp_path / "nowhere.toml")


def test_bad_model_file_has_the_cli_message(tmp_path, recording_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(MODEL_TOML.replace("wheel_mass = 600.0", "wheel_mass = -600.0"))
    with pytest.raises(railrough.InputError) as caught:
        railrough.Model.from_toml(bad)
    assert "wheel_mass" in str(caught.value)
    assert str(caught.value) in cli_error("derive", recording_path, "--model", bad)


def test_model_text_syntax_error():
    with pytest.raises(railrough.InputError, match="TOML"):
        railrough.Model.from_toml_str("[vehicle\nwheel_mass = 1")


def test_model_keys_unknown_missing_out_of_range_and_mistyped():
    keys = railrough.Model.from_toml_str(MODEL_TOML).to_dict()
    with pytest.raises(railrough.InputError, match="wheel_mas"):
        railrough.Model(**{**keys, "wheel_mas": 600.0})
    without = dict(keys)
    del without["rail_mass"]
    with pytest.raises(railrough.InputError, match="rail_mass"):
        railrough.Model(**without)
    with pytest.raises(railrough.InputError, match="foundation_damping"):
        railrough.Model(**{**keys, "foundation_damping": 0.0})
    with pytest.raises(railrough.InputError, match="bogie_mass"):
        railrough.Model(**{**keys, "bogie_mass": float("nan")})
    with pytest.raises(railrough.InputError, match="bogie_mass"):
        railrough.Model(**{**keys, "bogie_mass": [1000.0]})
    with pytest.raises(railrough.InputError, match="wheel_mass"):
        railrough.Model()


def test_unknown_option_is_named(recording_path, model):
    with pytest.raises(railrough.InputError, match="segment_lenght"):
        railrough.derive_file(recording_path, model=model, segment_lenght=4.0)
    with pytest.raises(railrough.InputError, match="revolution"):
        railrough.separate_file(recording_path, model=model, revolution=18)


def test_mistyped_and_non_finite_options_are_named(recording_path, model):
    with pytest.raises(railrough.InputError, match="segments"):
        railrough.derive_file(recording_path, model=model, segments="many")
    with pytest.raises(railrough.InputError, match="start"):
        railrough.derive_file(recording_path, model=model, start=float("nan"))
    with pytest.raises(railrough.InputError, match="segment_length"):
        railrough.derive_file(recording_path, model=model, segment_length=object())


def test_out_of_range_options(recording_path, model):
    for options in ({"segment_length": -4.0}, {"segments": 0}, {"overlap": 0.99}):
        name = next(iter(options))
        with pytest.raises(railrough.InputError, match=name.replace("_", "[-_]")):
            railrough.derive_file(recording_path, model=model, **options)


def test_nan_arrays(recording, model):
    accel = recording["accel_mps2"]
    time = recording["time_s"]
    position = recording["position_m"]
    with pytest.raises(railrough.InputError):
        railrough.derive(np.full_like(accel, np.nan), model=model, time=time, position=position)
    for name in ("time", "position"):
        arrays = {"time": time.copy(), "position": position.copy()}
        arrays[name][1000] = np.nan
        with pytest.raises(railrough.InputError):
            railrough.derive(accel, model=model, **arrays)


def test_mismatched_lengths_are_named(recording, model):
    accel = recording["accel_mps2"]
    time = recording["time_s"]
    position = recording["position_m"]
    with pytest.raises(railrough.InputError, match="time"):
        railrough.derive(accel, model=model, time=time[:-1], position=position)
    with pytest.raises(railrough.InputError, match="position"):
        railrough.identify(accel, model=model, time=time, position=position[:10])
    with pytest.raises(railrough.InputError, match="speed"):
        railrough.separate(accel, model=model, time=time, speed=np.full(5, 20.0))


def test_empty_and_misshapen_arrays(model):
    with pytest.raises(railrough.InputError, match="accel"):
        railrough.derive(np.array([]), model=model, fs=25600.0, speed=20.0)
    with pytest.raises(railrough.InputError, match="accel"):
        railrough.derive(np.zeros((100, 2)), model=model, fs=25600.0, speed=20.0)
    with pytest.raises(railrough.InputError, match="accel"):
        railrough.derive(np.array(["a", "b"]), model=model, fs=25600.0, speed=20.0)
    with pytest.raises(railrough.InputError, match="complex"):
        railrough.derive(np.ones(10, dtype=complex), model=model, fs=25600.0, speed=20.0)


def test_sample_rate_and_times(recording, model):
    accel = recording["accel_mps2"]
    with pytest.raises(railrough.InputError, match="fs"):
        railrough.derive(accel, model=model, speed=20.0)
    with pytest.raises(railrough.InputError, match="not both"):
        railrough.derive(accel, model=model, fs=25600.0, time=recording["time_s"], speed=20.0)
    for fs in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(railrough.InputError, match="fs"):
            railrough.derive(accel, model=model, fs=fs, speed=20.0)


def test_no_position_and_no_speed(recording, model):
    with pytest.raises(railrough.InputError, match="speed"):
        railrough.derive(recording["accel_mps2"], model=model, fs=25600.0)


def test_train_that_never_moves(recording, model):
    accel = recording["accel_mps2"]
    with pytest.raises(railrough.InputError):
        railrough.derive(accel, model=model, fs=25600.0, position=np.zeros_like(accel))


def test_model_argument_must_be_a_model_or_a_path(recording_path):
    with pytest.raises(railrough.InputError, match="Model"):
        railrough.derive_file(recording_path, model=42)
