"""Shared fixtures: the railrough CLI, a model file and short simulated recordings.

The recordings are made by ``railrough simulate`` (the CLI under test beside the package),
so every comparison runs the package and the CLI on the same files. The CLI is
``$RAILROUGH_CLI`` or, by default, ``target/release/railrough`` of this repository (build it
with ``cargo build --release``).
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import pytest

REPO = Path(__file__).resolve().parents[2]

MODEL_TOML = """\
[vehicle]
wheel_mass = 600.0              # kg
bogie_mass = 1000.0             # kg
suspension_stiffness = 1.40e6   # N/m
suspension_damping = 30.0e3     # N s/m
wheel_diameter = 1.1            # m

[track]
contact_stiffness = 1.35e9        # N/m
rail_mass = 56.0                  # kg/m
rail_bending_stiffness = 4.86e6   # N m^2
foundation_stiffness = 77.0e6     # N/m^2
foundation_damping = 32.8e3       # N s/m^2
"""

# 67 m at 20 m/s and 25.6 kHz (85 760 samples, about 3.4 s of travel): one 62 m derive
# section (30 x 4 m at 50 %), 18 wheel revolutions (62.2 m) for separate, and, with
# 14 x 8 m segments, one 60 m identify section. Rail and wheel roughness both present, so
# that separate has a wheel to find.
SIMULATION_TOML = MODEL_TOML + """
[run]
speed = 20.0            # m/s
length = 67.0           # m
sample_rate = 25600.0   # Hz

[roughness]
rail_spectrum = "iso3095-2013"
seed = 11
corrugation = [{ wavelength = 0.05, level_db = 12.0 }]
wheel_spectrum = "cast-iron"
wheel_seed = 12
"""

# Options that make identify fit a section inside the short recording (8 m segments).
IDENTIFY_OPTIONS: Dict[str, Any] = {"segments": 14}


def cli_path() -> Path:
    path = Path(os.environ.get("RAILROUGH_CLI", REPO / "target" / "release" / "railrough"))
    if not path.is_file():
        pytest.fail(
            f"the railrough CLI is not at {path}: build it with `cargo build --release` "
            "or set RAILROUGH_CLI"
        )
    return path


def run_cli(*args: Any, check: bool = True) -> subprocess.CompletedProcess:
    """Runs the CLI with ``args`` (converted to str)."""
    result = subprocess.run(
        [str(cli_path()), *map(str, args)], capture_output=True, text=True, check=False
    )
    if check and result.returncode != 0:
        raise AssertionError(f"railrough {' '.join(map(str, args))} failed: {result.stderr}")
    return result


def cli_flags(options: Dict[str, Any]) -> List[str]:
    """Keyword options as the CLI's long options (snake_case -> --kebab-case)."""
    flags: List[str] = []
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is True:
            flags.append(flag)
        elif value is not False and value is not None:
            flags += [flag, str(value)]
    return flags


def cli_json(command: str, recording: Path, model: Path, **options: Any) -> Dict[str, Any]:
    """``railrough COMMAND RECORDING --model MODEL --json [options]``, parsed."""
    out = run_cli(command, recording, "--model", model, "--json", *cli_flags(options))
    return json.loads(out.stdout)


@pytest.fixture(scope="session")
def data_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("railrough-data")


@pytest.fixture(scope="session")
def model_path(data_dir: Path) -> Path:
    path = data_dir / "model.toml"
    path.write_text(MODEL_TOML)
    return path


@pytest.fixture(scope="session")
def simulation_path(data_dir: Path) -> Path:
    path = data_dir / "sim.toml"
    path.write_text(SIMULATION_TOML)
    return path


@pytest.fixture(scope="session")
def recording_path(data_dir: Path, simulation_path: Path) -> Path:
    """A simulated recording (CSV with time_s, position_m, accel_mps2)."""
    path = data_dir / "rec.csv"
    run_cli("simulate", "--config", simulation_path, "--out", path)
    return path


@pytest.fixture(scope="session")
def recording(recording_path: Path) -> Dict[str, Any]:
    """The recording's columns as float64 arrays, read with numpy (not with railrough)."""
    import numpy as np

    table = np.genfromtxt(recording_path, delimiter=",", names=True, dtype=np.float64)
    return {name: np.ascontiguousarray(table[name]) for name in table.dtype.names}
