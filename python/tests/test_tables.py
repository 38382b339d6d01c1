"""bands() / to_pandas(): one row per section x band (x component), the report's numbers."""

from __future__ import annotations

import pytest

import railrough

from conftest import IDENTIFY_OPTIONS


@pytest.fixture(scope="module")
def model(model_path):
    return railrough.Model.from_toml(model_path)


def test_derive_bands_table_holds_every_band_of_every_section(recording_path, model):
    result = railrough.derive_file(recording_path, model=model, segment_length=2.0)
    table = result.bands()
    report = result.to_dict()
    assert list(table.columns[:6]) == ["section", "start_m", "end_m", "speed_mps",
                                       "wavelength_m", "level_db"]
    assert {"limit_db", "exceedance_db"} <= set(table.columns)
    rows = [(i, s, b) for i, s in enumerate(report["sections"]) for b in s["bands"]]
    assert len(table) == len(rows) > 0
    for (i, section, band), row in zip(rows, table.itertuples(index=False)):
        assert row.section == section["index"]
        assert row.start_m == section["start_m"]
        assert row.end_m == section["end_m"]
        assert row.wavelength_m == band["wavelength_m"]
        assert row.level_db == band["level_db"]
    assert result.to_pandas().equals(table)


def test_separate_bands_table_has_a_row_per_component(recording_path, model):
    result = railrough.separate_file(recording_path, model=model)
    table = result.bands()
    report = result.to_dict()
    assert list(table.columns[:3]) == ["section", "component", "start_m"]
    for component in ("rail", "wheel", "combined"):
        expected = [b for s in report["sections"] for b in s[component]["bands"]]
        rows = table[table.component == component]
        assert len(rows) == len(expected) > 0
        assert rows.level_db.tolist() == [b["level_db"] for b in expected]
        assert rows.wavelength_m.tolist() == [b["wavelength_m"] for b in expected]


def test_identify_table_has_a_row_per_section(recording_path, model):
    result = railrough.identify_file(recording_path, model=model, **IDENTIFY_OPTIONS)
    table = result.to_pandas()
    report = result.to_dict()
    assert len(table) == len(report["sections"]) > 0
    assert table.foundation_stiffness.tolist() == [
        s["foundation_stiffness"] for s in report["sections"]]
    assert table.foundation_damping.tolist() == [
        s["foundation_damping"] for s in report["sections"]]


def test_results_print_what_they_hold(recording_path, model):
    result = railrough.derive_file(recording_path, model=model)
    text = repr(result)
    assert text.startswith("<railrough.DeriveResult: ")
    assert f"{len(result)} section" in text
    assert "bands 1-" in text


def test_to_dict_is_a_copy(recording_path, model):
    result = railrough.derive_file(recording_path, model=model)
    report = result.to_dict()
    report["sections"].clear()
    assert len(result.to_dict()["sections"]) == len(result) > 0
