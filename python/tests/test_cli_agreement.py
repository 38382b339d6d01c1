"""derive, identify and separate through Python give the CLI's --json on the same files."""

from __future__ import annotations

import railrough

from conftest import IDENTIFY_OPTIONS, cli_json


def test_derive_file_equals_cli_json(recording_path, model_path):
    model = railrough.Model.from_toml(model_path)
    result = railrough.derive_file(recording_path, model=model)
    assert result.to_dict() == cli_json("derive", recording_path, model_path)


def test_derive_file_options_equal_cli_long_options(recording_path, model_path):
    options = {"start": 2.5, "segment_length": 2.0, "segments": 20, "overlap": 0.25,
               "point_h": True}
    result = railrough.derive_file(recording_path, model=model_path, **options)
    expected = cli_json("derive", recording_path, model_path, **options)
    assert result.to_dict() == expected
    # The options took effect (not only both sides ignoring them): 2 m segments report
    # bands from 0.5 m down, and the first section starts at 2.5 m.
    section = expected["sections"][0]
    assert section["start_m"] == 2.5
    assert max(b["wavelength_m"] for b in section["bands"]) == 0.5


def test_identify_file_equals_cli_json(recording_path, model_path):
    model = railrough.Model.from_toml(model_path)
    result = railrough.identify_file(recording_path, model=model, **IDENTIFY_OPTIONS)
    expected = cli_json("identify", recording_path, model_path, **IDENTIFY_OPTIONS)
    assert result.to_dict() == expected
    assert len(expected["sections"]) >= 1


def test_separate_file_equals_cli_json(recording_path, model_path):
    model = railrough.Model.from_toml(model_path)
    result = railrough.separate_file(recording_path, model=model)
    expected = cli_json("separate", recording_path, model_path)
    assert result.to_dict() == expected
    assert len(expected["sections"]) >= 1


def test_separate_file_revolutions_option_equals_cli(recording_path, model_path):
    result = railrough.separate_file(recording_path, model=model_path, revolutions=12)
    expected = cli_json("separate", recording_path, model_path, revolutions=12)
    assert result.to_dict() == expected
    assert result.to_dict() != railrough.separate_file(recording_path, model=model_path).to_dict()
