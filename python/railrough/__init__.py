"""railrough: rail roughness spectra from axle-box acceleration (ABA).

The Python face of the railrough library (Rust): the same derivation, identification and
separation as the ``railrough`` command-line tool, on numpy arrays or on recording files,
with the same numbers.

>>> import railrough
>>> model = railrough.Model.from_toml("model.toml")                     # doctest: +SKIP
>>> result = railrough.derive_file("run.csv", model=model, start=5.0)   # doctest: +SKIP
>>> result.bands()            # pandas: one row per section x band      # doctest: +SKIP

Units are SI throughout: m, s, m/s, m/s^2, kg, N; band levels in dB re 1 um.

- :class:`Model`: vehicle and track parameters (a model file, its text, or its keys).
- :func:`derive` / :func:`derive_file`: roughness spectra per section (:class:`DeriveResult`).
- :func:`identify` / :func:`identify_file`: track foundation per section (:class:`IdentifyResult`).
- :func:`separate` / :func:`separate_file`: wheel and rail roughness (:class:`SeparateResult`).
- :func:`simulate_file`: a simulated recording as numpy arrays.

Results have ``to_dict()`` (equal to the CLI's ``--json``), tables for pandas and pickle.
Bad input raises :class:`InputError` (a ``ValueError``) with the CLI's message; other
failures raise ``RuntimeError``.
"""

from ._native import InputError, Model, __version__
from ._api import (
    derive,
    derive_file,
    identify,
    identify_file,
    separate,
    separate_file,
    simulate_file,
)
from ._results import DeriveResult, IdentifyResult, SeparateResult

__all__ = [
    "InputError",
    "Model",
    "DeriveResult",
    "IdentifyResult",
    "SeparateResult",
    "derive",
    "derive_file",
    "identify",
    "identify_file",
    "separate",
    "separate_file",
    "simulate_file",
    "__version__",
]


def _model_from_toml_str(text: str, path=None) -> Model:
    """Unpickles a Model from its model-file text and the file it was read from (the target
    of ``Model.__reduce__``)."""
    return Model.from_toml_str(text, path)
