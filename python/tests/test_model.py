"""Model: from a file, from its text, from keyword arguments; printing and round trips."""

from __future__ import annotations

from pathlib import Path

import pytest

import railrough

from conftest import MODEL_TOML, REPO

TABLE1_KEYS = {
    "wheel_mass": 600.0,
    "bogie_mass": 1000.0,
    "suspension_stiffness": 1.40e6,
    "suspension_damping": 30.0e3,
    "wheel_diameter": 1.1,
    "contact_stiffness": 1.35e9,
    "rail_mass": 56.0,
    "rail_bending_stiffness": 4.86e6,
    "foundation_stiffness": 77.0e6,
    "foundation_damping": 32.8e3,
}


def test_file_text_and_keys_give_the_same_model(model_path):
    from_file = railrough.Model.from_toml(model_path)
    assert railrough.Model.from_toml_str(MODEL_TOML) == from_file
    assert railrough.Model(**TABLE1_KEYS) == from_file
    # Integers are accepted where numbers are expected, as in the file.
    assert railrough.Model(**{**TABLE1_KEYS, "wheel_mass": 600}) == from_file


def test_to_dict_holds_the_file_keys(model_path):
    keys = railrough.Model.from_toml(model_path).to_dict()
    assert keys == {**TABLE1_KEYS, "model": "euler-winkler"}


def test_a_different_key_gives_a_different_model():
    assert railrough.Model(**{**TABLE1_KEYS, "wheel_mass": 720.0}) != railrough.Model(**TABLE1_KEYS)


def test_to_toml_and_repr_rebuild_the_model():
    model = railrough.Model(**{**TABLE1_KEYS, "foundation_damping": 0.1 + 0.2})
    assert railrough.Model.from_toml_str(model.to_toml()) == model
    assert eval(repr(model), {"railrough": railrough}) == model
    assert repr(model).startswith("railrough.Model(wheel_mass=600.0, ")


@pytest.mark.parametrize("name", ["discrete-uic60.toml", "sim-discrete.toml", "sim-table1.toml"])
def test_example_models_round_trip(name):
    path: Path = REPO / "examples" / name
    model = railrough.Model.from_toml(path)
    assert railrough.Model.from_toml_str(model.to_toml()) == model
    assert railrough.Model(**model.to_dict()) == model


def test_layered_model_keys(tmp_path):
    model = railrough.Model.from_toml(REPO / "examples" / "discrete-uic60.toml")
    keys = model.to_dict()
    assert keys["model"] == "discrete"
    assert {"sleeper_spacing", "ballast_stiffness", "ballast_damping"} <= set(keys)
    assert "foundation_stiffness" not in keys
