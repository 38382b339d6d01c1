"""Type stubs of railrough._native, the compiled part of the package (Rust, PyO3).

The functions take the options as a JSON object (the Python layer in railrough._api builds
it from keyword arguments) and return the report as JSON text; use the functions of the
``railrough`` package instead.
"""

from os import PathLike
from typing import Any, Dict, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

class InputError(ValueError):
    """Bad input (recording, model, option, arrays); the message is the CLI's."""

_Path = Union[str, PathLike[str]]
_F64 = npt.NDArray[np.float64]

class Model:
    """Vehicle and track parameters, SI units: the ``[vehicle]`` and ``[track]`` tables of a
    model file.

    Keys: ``wheel_mass`` (kg), ``bogie_mass`` (kg), ``suspension_stiffness`` (N/m),
    ``suspension_damping`` (N s/m), ``wheel_diameter`` (m); ``model`` (rail model name,
    default "euler-winkler"), ``contact_stiffness`` (N/m), ``rail_mass`` (kg/m),
    ``rail_bending_stiffness`` (N m^2), ``foundation_stiffness`` (N/m^2),
    ``foundation_damping`` (N s/m^2); for "discrete" and "two-layer" the support keys
    ``sleeper_spacing`` (m), ``pad_stiffness`` (N/m), ``pad_damping`` (N s/m),
    ``sleeper_mass`` (kg), ``ballast_stiffness`` (N/m), ``ballast_damping`` (N s/m) and
    optionally ``rail_shear_stiffness`` (N) with ``rail_rotary_inertia`` (kg m).
    """

    def __init__(self, **keys: Union[float, int, str]) -> None: ...
    @staticmethod
    def from_toml(path: _Path) -> "Model":
        """Reads a model file (or the model tables of a simulation file)."""
    @staticmethod
    def from_toml_str(text: str, path: Optional[_Path] = None) -> "Model":
        """Parses model-file text; ``path`` names the file it came from, if any."""
    @property
    def path(self) -> Optional[str]:
        """The model file it was read from (None for text or keys)."""
    def to_toml(self) -> str:
        """The model as model-file text."""
    def to_dict(self) -> Dict[str, Union[float, str]]:
        """The model file's keys and values."""
    def __eq__(self, other: object) -> bool: ...
    def __reduce__(self) -> Any: ...

def derive(
    model: Model,
    options: str,
    accel: _F64,
    fs: Optional[float] = None,
    time: Optional[_F64] = None,
    position: Optional[_F64] = None,
    speed: Optional[_F64] = None,
) -> str: ...
def derive_file(model: Model, options: str, path: _Path) -> str: ...
def identify(
    model: Model,
    options: str,
    accel: _F64,
    fs: Optional[float] = None,
    time: Optional[_F64] = None,
    position: Optional[_F64] = None,
    speed: Optional[_F64] = None,
) -> str: ...
def identify_file(model: Model, options: str, path: _Path) -> str: ...
def separate(
    model: Model,
    options: str,
    accel: _F64,
    fs: Optional[float] = None,
    time: Optional[_F64] = None,
    position: Optional[_F64] = None,
    speed: Optional[_F64] = None,
) -> str: ...
def separate_file(model: Model, options: str, path: _Path) -> str: ...
def simulate_file(config: _Path) -> Dict[str, _F64]: ...
