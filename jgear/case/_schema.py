"""The case file (TOML) shared by every command: reading and checking at the boundary.

Errors raise :class:`~jgear.errors.CaseError` (or :class:`~jgear.errors.GeometryError`) with one line naming the
key (``pair.module``) or the file and what is wrong.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

from ..errors import CaseError
from ..geometry import GearPair

_PAIR_REQUIRED = ("teeth", "module", "pressure_angle_deg", "face_width", "young", "poisson", "bore_radius")
_PAIR_OPTIONAL = {
    "helix_angle_deg": 0.0,
    "addendum_coeff": 1.0,
    "clearance_coeff": 0.25,
    "profile_shift": [0.0, 0.0],
    "tip_radius_coeff": None,
    "mass": None,
    "inertia": None,
    "slices": None,  # transverse slices across the face (jgear.cli.build_mesh: 1 for spur, 20 for helical)
}
# The keys every table may hold (defaults applied where they are read). An unknown key is an error naming it and
# the known ones: a misspelled optional key would otherwise silently keep its default.
_SUPPORT_KEYS = ("stiffness", "damping")
_OPERATING_KEYS = ("pinion_speed_rpm", "pinion_torque", "mesh_damping_ratio", "friction_coefficient", "half_backlash")
_RECORD_KEYS = ("file", "sample_rate", "channel")
_SECTIONS = ("pair", "support", "operating", "fault", "record")
# the largest tooth number the potential-energy and lumped models are meant for (a rack-like wheel beyond it)
MAX_TEETH = 1000


@dataclasses.dataclass(frozen=True)
class Case:
    """A parsed case: the gear pair and the raw (checked) tables of the other sections."""

    pair: GearPair
    pair_table: dict[str, Any]
    support: dict[str, Any]
    operating: dict[str, Any]
    faults: list[dict[str, Any]]
    record: dict[str, Any] | None
    source: str


def check_keys(table: dict, known, where: str) -> None:
    """Raise :class:`CaseError` naming the first key of ``table`` not in ``known`` (with the closest known one)."""
    import difflib

    known = tuple(known)
    for key in table:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            if key in _SECTIONS:  # TOML put a top-level key below the table before it
                hint = (f"a {'[[fault]] array of tables' if key == 'fault' else f'[{key}] table'} "
                        "goes at the top level; ")
            raise CaseError(f"{where}.{key}: unknown key ({hint}known: {', '.join(known)})")


def _number(table: dict, key: str, where: str) -> float:
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CaseError(f"{where}.{key}: expected a number, got {v!r}")
    if not math.isfinite(v):
        raise CaseError(f"{where}.{key}: must be finite, got {v!r}")
    return float(v)


def _numbers(table: dict, key: str, where: str, length: int | None = 2, allow_scalar: bool = True):
    v = table[key]
    if isinstance(v, (int, float)) and not isinstance(v, bool) and allow_scalar:
        return _number(table, key, where)
    if not isinstance(v, list) or (length is not None and len(v) != length):
        raise CaseError(f"{where}.{key}: expected a list of {length} numbers [pinion, gear], got {v!r}")
    return [_number({key: x}, key, where) for x in v]


def pair_from_table(table: dict[str, Any], where: str = "pair") -> GearPair:
    """Build and check a :class:`GearPair` from a ``[pair]`` table (case-file keys, SI units, ``_deg`` angles)."""
    if not isinstance(table, dict):
        raise CaseError(f"{where}: expected a table")
    for key in _PAIR_REQUIRED:
        if key not in table:
            raise CaseError(f"{where}.{key}: missing key (required: {', '.join(_PAIR_REQUIRED)})")
    check_keys(table, (*_PAIR_REQUIRED, *_PAIR_OPTIONAL), where)
    t = {**_PAIR_OPTIONAL, **table}
    teeth = t["teeth"]
    if not isinstance(teeth, list) or len(teeth) != 2:
        raise CaseError(f"{where}.teeth: expected [pinion, gear] tooth numbers, got {teeth!r}")
    for z in teeth:
        if isinstance(z, bool) or not isinstance(z, (int, float)) or not float(z).is_integer():
            raise CaseError(f"{where}.teeth: tooth numbers must be integers, got {z!r}")
        if z <= 0:
            raise CaseError(f"{where}.teeth: tooth numbers must be > 0, got {z!r}")
        if z > MAX_TEETH:
            raise CaseError(f"{where}.teeth: tooth numbers must be <= {MAX_TEETH} (the models are built for "
                            f"cylindrical gears, not racks), got {z!r}")
    for key in ("module", "face_width", "young"):
        if _number(t, key, where) <= 0:
            raise CaseError(f"{where}.{key}: must be > 0, got {t[key]!r}")
    for key in ("mass", "inertia"):
        if t[key] is not None:
            vals = _numbers(t, key, where, allow_scalar=False)
            if min(vals) <= 0:
                raise CaseError(f"{where}.{key}: must be > 0, got {t[key]!r}")
    tip = t["tip_radius_coeff"]
    return GearPair(
        teeth=[int(z) for z in teeth],
        module=_number(t, "module", where),
        pressure_angle=math.radians(_number(t, "pressure_angle_deg", where)),
        face_width=_number(t, "face_width", where),
        helix_angle=math.radians(_number(t, "helix_angle_deg", where)),
        profile_shift=_numbers(t, "profile_shift", where),
        addendum_coeff=_number(t, "addendum_coeff", where),
        clearance_coeff=_number(t, "clearance_coeff", where),
        tip_radius_coeff=None if tip is None else _number(t, "tip_radius_coeff", where),
        young=_number(t, "young", where),
        poisson=_number(t, "poisson", where),
        bore_radius=_numbers(t, "bore_radius", where),
    )


def _table(doc: dict, key: str, known) -> dict:
    v = doc.get(key, {})
    if not isinstance(v, dict):
        raise CaseError(f"{key}: expected a table [{key}]")
    check_keys(v, known, key)
    for k, x in v.items():
        if isinstance(x, (int, float)) and not isinstance(x, bool) and not math.isfinite(x):
            raise CaseError(f"{key}.{k}: must be finite, got {x!r}")
    return v


def load_case(path: str | Path) -> Case:
    """Read and check a case file. Raises :class:`CaseError` / :class:`GeometryError` with a one-line message."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise CaseError(f"{path}: cannot read the case file ({e.strerror})") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CaseError(f"{path}: TOML syntax error: {e}") from None
    if "pair" not in doc:
        raise CaseError(f"{path}: missing table [pair]")
    for key in doc:
        if key not in _SECTIONS:
            import difflib

            close = difflib.get_close_matches(key, _SECTIONS, n=1)
            hint = f"did you mean [{close[0]}]? " if close else ""
            raise CaseError(f"{key}: unknown table or key at the top level of {path.name} ({hint}known: "
                            f"{', '.join(_SECTIONS)})")
    pair = pair_from_table(doc["pair"])
    faults = doc.get("fault", [])
    if not isinstance(faults, list) or not all(isinstance(f, dict) for f in faults):
        raise CaseError("fault: expected an array of tables [[fault]] (double brackets), one per fault")
    record = doc.get("record")
    if record is not None:
        record = _table(doc, "record", _RECORD_KEYS)
    return Case(pair, doc["pair"], _table(doc, "support", _SUPPORT_KEYS), _table(doc, "operating", _OPERATING_KEYS),
                faults, record, str(path))


def example_case_path() -> Path:
    """The built-in example case (the 23/84 spur pair of the cylindrical-gear fault study)."""
    return Path(__file__).resolve().parent.parent / "data" / "example.toml"
