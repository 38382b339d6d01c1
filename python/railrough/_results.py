"""Result objects of derive, identify and separate.

Each wraps the JSON document that ``railrough <command> --json`` prints for the same input:
``to_dict()`` returns it as plain Python data, ``to_json()`` as text, and the tables
(``bands()``, ``to_pandas()``) flatten it for pandas. Results pickle as their JSON, so they
cross process boundaries (multiprocessing, Dask, Spark) unchanged.

Units are the report's: positions and lengths in m, speeds in m/s, band levels in dB re 1 um,
foundation stiffness in N/m^2 and damping in N s/m^2 (per rail seat, N/m and N s/m, for the
layered track models).
"""

from __future__ import annotations

import json
from typing import Any, ClassVar, Dict, Iterable, List, Optional, Sequence

__all__ = ["DeriveResult", "IdentifyResult", "SeparateResult"]

# Columns that come first in the band tables, in this order, when the report has them.
_LEADING_BAND_COLUMNS = (
    "section",
    "component",
    "start_m",
    "end_m",
    "speed_mps",
    "wavelength_m",
    "level_db",
)


def _is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, (bool, int, float, str))


def _rebuild(cls: type, json_text: str) -> "_Report":
    """Unpickles a result from its JSON (the target of ``__reduce__``)."""
    return cls.from_json(json_text)


def _frame(rows: List[Dict[str, Any]], leading: Sequence[str]):
    """A DataFrame of ``rows`` with the ``leading`` columns first (those present), then the
    others in the order they first appear; with no rows, the leading columns only."""
    import pandas as pd

    seen: Dict[str, None] = {}
    for row in rows:
        for key in row:
            seen.setdefault(key, None)
    if not rows:
        return pd.DataFrame({name: [] for name in leading})
    columns = [c for c in leading if c in seen] + [c for c in seen if c not in leading]
    return pd.DataFrame(rows, columns=columns)


def _section_fields(index: int, section: Dict[str, Any]) -> Dict[str, Any]:
    fields: Dict[str, Any] = {"section": section.get("index", index)}
    for key in ("start_m", "end_m", "speed_mps"):
        if key in section:
            fields[key] = section[key]
    return fields


def _band_rows(
    sections: Iterable[Dict[str, Any]], components: Optional[Sequence[str]] = None
) -> List[Dict[str, Any]]:
    """One row per section x band (x component): the section's index, start_m, end_m and
    speed_mps, then every scalar field of the band (wavelength_m, level_db, limit_db,
    exceedance_db and the per-band flags the report carries)."""
    rows: List[Dict[str, Any]] = []
    for i, section in enumerate(sections):
        base = _section_fields(i, section)
        if components is None:
            groups = [(None, section.get("bands") or [])]
        else:
            groups = [
                (name, (section.get(name) or {}).get("bands") or [])
                for name in components
                if isinstance(section.get(name), dict)
            ]
        for component, bands in groups:
            for band in bands:
                row = dict(base)
                if component is not None:
                    row["component"] = component
                row.update((k, v) for k, v in band.items() if _is_scalar(v))
                rows.append(row)
    return rows


class _Report:
    """The JSON report of one analysis, with tables and pickling."""

    __slots__ = ("_json", "_data")
    #: The CLI command whose ``--json`` this report equals.
    command: ClassVar[str] = ""

    def __init__(self, json_text: str) -> None:
        self._json = json_text
        self._data: Dict[str, Any] = json.loads(json_text)

    @classmethod
    def from_json(cls, json_text: str):
        """Rebuilds a result from the JSON of ``to_json()`` or of the CLI's ``--json``."""
        return cls(json_text)

    def to_json(self, indent: Optional[int] = None) -> str:
        """The report as JSON text (compact, or indented by ``indent`` spaces)."""
        if indent is None:
            return self._json
        return json.dumps(self._data, indent=indent)

    def to_dict(self) -> Dict[str, Any]:
        """The report as plain Python data: equal to ``json.loads`` of what
        ``railrough <command> --json`` prints for the same input and options. A new copy on
        every call."""
        return json.loads(self._json)

    @property
    def sections(self) -> List[Dict[str, Any]]:
        """The processed sections, in track order (a copy of ``to_dict()["sections"]``)."""
        return self.to_dict().get("sections", [])

    @property
    def skipped(self) -> List[Dict[str, Any]]:
        """Stretches of the recording that are not in ``sections``, each with its start and
        end (m) and the reason."""
        return self.to_dict().get("skipped", [])

    def __len__(self) -> int:
        return len(self._data.get("sections", []))

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._data == other._data  # type: ignore[attr-defined]

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self):
        return (_rebuild, (type(self), self._json))

    def _span(self) -> str:
        sections = self._data.get("sections", [])
        if not sections:
            return "no sections"
        first, last = sections[0], sections[-1]
        count = f"{len(sections)} section{'s' if len(sections) != 1 else ''}"
        return f"{count}, {first.get('start_m', 0.0):g}-{last.get('end_m', 0.0):g} m"

    def _skipped_text(self) -> str:
        skipped = self._data.get("skipped", [])
        return f", {len(skipped)} skipped" if skipped else ""

    def __repr__(self) -> str:
        return f"<railrough.{type(self).__name__}: {self._span()}{self._skipped_text()}>"


def _wavelength_range(bands: Sequence[Dict[str, Any]]) -> str:
    wavelengths = [b["wavelength_m"] for b in bands if "wavelength_m" in b]
    if not wavelengths:
        return "no bands"
    return f"{len(wavelengths)} bands {max(wavelengths):g}-{min(wavelengths):g} m"


class DeriveResult(_Report):
    """Rail roughness spectra per section (``railrough derive --json``).

    ``to_dict()["sections"]`` holds per section ``start_m``, ``end_m`` (m), ``speed_mps``
    (m/s) and ``bands``: one-third-octave bands with ``wavelength_m`` (nominal centre
    wavelength, m), ``level_db`` (dB re 1 um), ``limit_db`` and ``exceedance_db`` (ISO
    3095:2013, dB) and the band's flags. ``bands()`` is the same as a table.
    """

    __slots__ = ()
    command = "derive"

    def bands(self):
        """A pandas DataFrame with one row per section x band: ``section`` (index),
        ``start_m``, ``end_m`` (m), ``speed_mps`` (m/s), ``wavelength_m`` (m), ``level_db``
        (dB re 1 um), then the band's other fields (``limit_db``, ``exceedance_db`` in dB,
        flags such as ``sleeper_passing``)."""
        return _frame(_band_rows(self._data.get("sections", [])), _LEADING_BAND_COLUMNS)

    def to_pandas(self):
        """The same table as ``bands()``."""
        return self.bands()

    def __repr__(self) -> str:
        sections = self._data.get("sections", [])
        bands = _wavelength_range(sections[0].get("bands", [])) if sections else ""
        detail = f", {bands}" if bands else ""
        return f"<railrough.DeriveResult: {self._span()}{detail}{self._skipped_text()}>"


class IdentifyResult(_Report):
    """Track foundation per section, fitted to the P2 resonance (``railrough identify
    --json``).

    Per section: ``start_m``, ``end_m`` (m), ``foundation_stiffness`` (N/m^2),
    ``foundation_damping`` (N s/m^2) with their standard errors and the fit's quality flags
    (for the layered track models ``ballast_stiffness`` in N/m and ``ballast_damping`` in
    N s/m, per rail seat). ``to_pandas()`` is one row per section.
    """

    __slots__ = ()
    command = "identify"

    def to_pandas(self):
        """A pandas DataFrame with one row per section: ``section`` (index), ``start_m``,
        ``end_m`` (m) and every scalar field of the section (foundation stiffness in N/m^2,
        damping in N s/m^2, their standard errors, P2 frequency in Hz, flags such as
        ``trustworthy``)."""
        rows = []
        for i, section in enumerate(self._data.get("sections", [])):
            row = _section_fields(i, section)
            row.update((k, v) for k, v in section.items() if _is_scalar(v) and k != "index")
            rows.append(row)
        return _frame(rows, ("section", "start_m", "end_m"))

    def __repr__(self) -> str:
        sections = self._data.get("sections", [])
        detail = ""
        if sections:
            s = sections[0]
            for stiffness, damping, unit in (
                ("foundation_stiffness", "foundation_damping", "N/m^2"),
                ("ballast_stiffness", "ballast_damping", "N/m"),
            ):
                if isinstance(s.get(stiffness), (int, float)):
                    detail = f", first: {stiffness} {s[stiffness]:.4g} {unit}"
                    if isinstance(s.get(damping), (int, float)):
                        detail += f", {damping} {s[damping]:.4g}"
                    break
        return f"<railrough.IdentifyResult: {self._span()}{detail}{self._skipped_text()}>"


class SeparateResult(_Report):
    """Wheel and rail roughness per section by synchronous averaging over whole wheel
    revolutions (``railrough separate --json``).

    Per section: ``start_m``, ``end_m`` (m) and the ``rail``, ``wheel`` and ``combined``
    spectra, each with ``bands`` of ``wavelength_m`` (m) and ``level_db`` (dB re 1 um).
    ``bands()`` is one row per section x component x band.
    """

    __slots__ = ()
    command = "separate"

    #: The spectra of a section, in table order.
    components: ClassVar[Sequence[str]] = ("rail", "wheel", "combined")

    def _components(self) -> List[str]:
        names = list(self.components)
        for section in self._data.get("sections", []):
            for key, value in section.items():
                if key not in names and isinstance(value, dict) and "bands" in value:
                    names.append(key)
        return names

    def bands(self):
        """A pandas DataFrame with one row per section x component x band: ``section``
        (index), ``component`` ("rail", "wheel", "combined", ...), ``start_m``, ``end_m``
        (m), ``wavelength_m`` (m), ``level_db`` (dB re 1 um) and the band's other fields."""
        rows = _band_rows(self._data.get("sections", []), self._components())
        return _frame(rows, _LEADING_BAND_COLUMNS)

    def to_pandas(self):
        """The same table as ``bands()``."""
        return self.bands()
