"""The case file (TOML) shared by every command: reading and checking at the boundary.

A case holds one gear pair (``[pair]``) or a train (one ``[[stage]]`` table per stage, from the input shaft on; each
stage's pinion sits on the shaft of the previous stage's gear). ``[record]`` and the optional ``[baseline]`` (the
same machine in a known-good state) name measured records; their keys are checked here, the files are read by
``jgear.discovery``.

Errors raise :class:`~jgear.errors.CaseError` (or :class:`~jgear.errors.GeometryError`) with one line naming the
key (``pair.module``, ``stage[2].teeth``, ``record.tachometer.pulses_per_rev``) or the file and what is wrong.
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
_OPERATING_KEYS = ("pinion_speed_rpm", "pinion_torque", "input_speed_rpm", "input_torque", "mesh_damping_ratio",
                   "friction_coefficient", "half_backlash")
# the two spellings of the operating point: the pinion of stage 1 sits on the input shaft, so they are one quantity.
# The file may use either for either kind of case (not both); Case.operating holds the pinion_* name (what the
# single-pair code reads), the messages name the spelling of the case's kind (Case.speed_key).
OPERATING_ALIASES = {"input_speed_rpm": "pinion_speed_rpm", "input_torque": "pinion_torque"}
_RECORD_KEYS = ("file", "sample_rate", "channel", "columns", "locations", "sensitivity", "tachometer")
_TACHOMETER_KEYS = ("column", "pulses_per_rev", "shaft")
_SECTIONS = ("pair", "support", "operating", "fault", "record", "stage", "baseline")
_ARRAYS_OF_TABLES = ("fault", "stage")
# the largest tooth number the potential-energy and lumped models are meant for (a rack-like wheel beyond it)
MAX_TEETH = 1000


def shaft_names(n_stages: int) -> tuple[str, ...]:
    """The n + 1 shaft names of an n-stage train: ``input``, the intermediate ones (``idler`` when there is exactly
    one, else ``shaft2``, ``shaft3``, ...), ``output``. A single pair is the one-stage train ("input", "output")."""
    if isinstance(n_stages, bool) or not isinstance(n_stages, int) or n_stages < 1:
        raise CaseError(f"stage: a train needs at least one stage, got {n_stages!r}")
    if n_stages == 2:
        return ("input", "idler", "output")
    return ("input", *(f"shaft{k}" for k in range(2, n_stages + 1)), "output")


@dataclasses.dataclass(frozen=True)
class Case:
    """A parsed case: the gear pair (or the stages of a train) and the raw (checked) tables of the other sections.

    ``pair`` is the first stage (the pair of a ``[pair]`` case), so single-pair code reads stage 1 of a train;
    ``pair_table`` is its table. ``stages`` / ``stage_tables``: every stage from the input shaft on (one for a
    ``[pair]`` case). ``section``: ``"pair"`` or ``"stage"``, the table the gears came from (see :attr:`is_train`).
    ``operating`` holds the speed and torque as ``pinion_speed_rpm`` / ``pinion_torque`` whichever spelling the file
    used (``input_speed_rpm`` / ``input_torque`` are the same quantities: the pinion of stage 1 is on the input
    shaft); read them with :func:`nominal_input_speed_hz`. ``record`` / ``baseline``: the checked ``[record]`` /
    ``[baseline]`` tables as written (``None`` when absent).
    """

    pair: GearPair
    pair_table: dict[str, Any]
    support: dict[str, Any]
    operating: dict[str, Any]
    faults: list[dict[str, Any]]
    record: dict[str, Any] | None
    source: str
    stages: tuple[GearPair, ...] = ()
    stage_tables: tuple[dict[str, Any], ...] = ()
    baseline: dict[str, Any] | None = None
    section: str = "pair"

    def __post_init__(self):
        if not self.stages:
            object.__setattr__(self, "stages", (self.pair,))
        if not self.stage_tables:
            object.__setattr__(self, "stage_tables", (self.pair_table,))
        object.__setattr__(self, "stages", tuple(self.stages))
        object.__setattr__(self, "stage_tables", tuple(self.stage_tables))
        if self.section not in ("pair", "stage"):
            raise CaseError(f"Case.section: must be 'pair' or 'stage', got {self.section!r}")
        if len(self.stages) != len(self.stage_tables):
            raise CaseError(f"Case: {len(self.stages)} stages but {len(self.stage_tables)} stage tables")
        if self.section == "pair" and len(self.stages) != 1:
            raise CaseError(f"Case: a [pair] case has one stage, got {len(self.stages)}")

    @property
    def is_train(self) -> bool:
        """True when the file described the gears by ``[[stage]]`` tables (even a single one)."""
        return self.section == "stage"

    @property
    def shafts(self) -> tuple[str, ...]:
        """The shaft names, input first: n + 1 for n stages (:func:`shaft_names`)."""
        return shaft_names(len(self.stages))

    def stage_key(self, stage: int) -> str:
        """The case-file name of stage ``stage`` (0-based) for messages: ``pair`` or ``stage[k]`` (k 1-based)."""
        return "pair" if self.section == "pair" else f"stage[{stage + 1}]"

    @property
    def speed_ratios(self) -> tuple[float, ...]:
        """Each shaft's nominal speed relative to the input shaft, one per :attr:`shafts`: 1, then the product of the
        tooth ratios z_pinion / z_gear of the stages before it (e.g. 32/96 and 48/80: 1, 1/3, 1/5)."""
        ratios = [1.0]
        for p in self.stages:
            z1, z2 = p.teeth
            ratios.append(ratios[-1] * z1 / z2)
        return tuple(ratios)

    def speed_ratio(self, shaft: str) -> float:
        """The nominal speed of ``shaft`` (one of :attr:`shafts`) relative to the input shaft."""
        if shaft not in self.shafts:
            raise CaseError(f"{shaft!r}: not a shaft of this case (shafts: {', '.join(self.shafts)})")
        return self.speed_ratios[self.shafts.index(shaft)]

    @property
    def speed_key(self) -> str:
        """The case-file key of the nominal speed for messages: ``operating.input_speed_rpm`` for a train,
        ``operating.pinion_speed_rpm`` for a pair."""
        return "operating.input_speed_rpm" if self.is_train else "operating.pinion_speed_rpm"


def nominal_input_speed_hz(case: Case) -> float:
    """The nominal speed of the input shaft (Hz) from ``operating.input_speed_rpm`` / ``pinion_speed_rpm`` (rpm / 60).
    Raises :class:`CaseError` naming the key when it is missing or not a finite number > 0."""
    rpm = case.operating.get("pinion_speed_rpm")
    if rpm is None:
        rpm = case.operating.get("input_speed_rpm")  # a Case built by hand may hold the alias
    if rpm is None:
        raise CaseError(f"{case.speed_key}: missing key (the nominal input-shaft speed, rpm)")
    if isinstance(rpm, bool) or not isinstance(rpm, (int, float)) or not math.isfinite(rpm) or not rpm > 0:
        raise CaseError(f"{case.speed_key}: must be a number > 0 (rpm), got {rpm!r}")
    return float(rpm) / 60.0


def nominal_shaft_speeds_hz(case: Case) -> dict[str, float]:
    """The nominal speed (Hz) of every shaft of the case, input first: {shaft: f_input · ratio}."""
    f = nominal_input_speed_hz(case)
    return {name: f * r for name, r in zip(case.shafts, case.speed_ratios)}


def check_keys(table: dict, known, where: str) -> None:
    """Raise :class:`CaseError` naming the first key of ``table`` not in ``known`` (with the closest known one)."""
    import difflib

    known = tuple(known)
    for key in table:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            if key in _SECTIONS:  # TOML put a top-level key below the table before it
                hint = (f"a {f'[[{key}]] array of tables' if key in _ARRAYS_OF_TABLES else f'[{key}] table'} "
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


@dataclasses.dataclass(frozen=True)
class TachometerKeys:
    """The checked ``tachometer`` inline table of ``[record]`` / ``[baseline]``: the file column holding the
    tachometer voltage, its pulses per revolution (an integer >= 1) and the shaft it is on (default ``input``)."""

    column: str
    pulses_per_rev: int
    shaft: str


@dataclasses.dataclass(frozen=True)
class RecordKeys:
    """The checked keys of a ``[record]`` / ``[baseline]`` table (``where``), normalised: ``channels`` and
    ``locations`` as tuples; a key the table does not hold is ``None`` (the reader says which it needs)."""

    where: str
    file: str | None
    sample_rate: float | None
    channels: tuple[str, ...] | None
    columns: tuple[str, ...] | None
    locations: tuple[str, ...] | None
    sensitivity: float | None
    tachometer: TachometerKeys | None


def _positive_number(v, key: str, unit: str) -> float:
    """``v`` as a float, or the error naming ``key``: not a number, or not finite and > 0."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CaseError(f"{key}: expected a number ({unit}), got {v!r}")
    if not math.isfinite(v) or not v > 0:
        raise CaseError(f"{key}: must be a finite number > 0 ({unit}), got {v!r}")
    return float(v)


def _names(v, where: str, what: str, allow_single: bool = True) -> tuple[str, ...]:
    """A name or a non-empty list of distinct names (non-empty strings, stripped)."""
    items = [v] if isinstance(v, str) and allow_single else v
    if not isinstance(items, list) or not items or not all(isinstance(x, str) and x.strip() for x in items):
        single = "a name (string) or " if allow_single else ""
        raise CaseError(f"{where}: expected {single}a non-empty list of {what} (strings), got {v!r}")
    names = tuple(x.strip() for x in items)
    for x in names:
        if names.count(x) > 1:
            raise CaseError(f"{where}: names {x!r} twice")
    return names


def check_record_table(table: dict[str, Any], where: str = "record",
                       shafts: tuple[str, ...] = ("input", "output")) -> RecordKeys:
    """Check the keys of a ``[record]`` or ``[baseline]`` table (no file is opened) and return them normalised.

    Keys: ``file`` (a non-empty string), ``sample_rate`` (Hz, finite > 0), ``channel`` (a column name or a list of
    them), ``columns`` (the names of a headerless file's columns; every channel and the tachometer column must be
    one of them), ``locations`` (one shaft name of ``shafts`` per channel: the shaft whose bearing carries the
    sensor), ``sensitivity`` (volts per m/s², finite > 0: the file holds volts) and ``tachometer`` (an inline table
    ``{column, pulses_per_rev, shaft}``; ``pulses_per_rev`` an integer >= 1, ``shaft`` one of ``shafts``, default
    ``input``). Unknown keys are errors naming the known ones. Raises :class:`CaseError` naming ``where.key``.
    """
    if not isinstance(table, dict):
        raise CaseError(f"{where}: expected a table [{where}]")
    check_keys(table, _RECORD_KEYS, where)
    file = table.get("file")
    if file is not None and (not isinstance(file, str) or not file.strip()):
        raise CaseError(f"{where}.file: expected a file name (string), got {file!r}")
    fs = table.get("sample_rate")
    if fs is not None:
        fs = _positive_number(fs, f"{where}.sample_rate", "Hz")
    channels = None
    if "channel" in table:
        v = table["channel"]
        if not (isinstance(v, str) and v.strip()) and not isinstance(v, list):
            raise CaseError(f"{where}.channel: expected a channel name (string) or a list of channel names, "
                            f"got {v!r}")
        channels = _names(v, f"{where}.channel", "channel names")
    columns = None
    if "columns" in table:
        columns = _names(table["columns"], f"{where}.columns", "column names", allow_single=False)
        for c in channels or ():
            if c not in columns:
                raise CaseError(f"{where}.channel: {c!r} is not one of {where}.columns ({', '.join(columns)})")
    locations = None
    if "locations" in table:
        v = table["locations"]
        locations = _names(v, f"{where}.locations", "shaft names")
        for loc in locations:
            if loc not in shafts:
                raise CaseError(f"{where}.locations: {loc!r} is not a shaft of this case (shafts: "
                                f"{', '.join(shafts)})")
        if channels is None:
            raise CaseError(f"{where}.locations: given without {where}.channel (one location per channel)")
        if len(locations) != len(channels):
            raise CaseError(f"{where}.locations: {len(locations)} location(s) for {len(channels)} channel(s) "
                            f"({where}.channel); give one shaft per channel")
    sensitivity = None
    if "sensitivity" in table:
        sensitivity = _positive_number(table["sensitivity"], f"{where}.sensitivity", "volts per m/s^2")
    tachometer = None
    if "tachometer" in table:
        tachometer = _tachometer_keys(table["tachometer"], f"{where}.tachometer", shafts, columns, channels)
    return RecordKeys(where, None if file is None else file.strip(), fs, channels, columns, locations, sensitivity,
                      tachometer)


def _tachometer_keys(v, where: str, shafts, columns, channels) -> TachometerKeys:
    if not isinstance(v, dict):
        raise CaseError(f"{where}: expected an inline table {{ column = \"...\", pulses_per_rev = 1, "
                        f"shaft = \"input\" }}, got {v!r}")
    check_keys(v, _TACHOMETER_KEYS, where)
    for key, what in (("column", "the file column holding the tachometer signal"),
                      ("pulses_per_rev", "an integer >= 1")):
        if key not in v:
            raise CaseError(f"{where}.{key}: missing key ({what})")
    column = v["column"]
    if not isinstance(column, str) or not column.strip():
        raise CaseError(f"{where}.column: expected a column name (string), got {column!r}")
    column = column.strip()
    if columns is not None and column not in columns:
        raise CaseError(f"{where}.column: {column!r} is not one of {where.split('.')[0]}.columns "
                        f"({', '.join(columns)})")
    if channels is not None and column in channels:
        raise CaseError(f"{where}.column: {column!r} is also a vibration channel ({where.split('.')[0]}.channel)")
    ppr = v["pulses_per_rev"]
    if isinstance(ppr, bool) or not isinstance(ppr, int):
        raise CaseError(f"{where}.pulses_per_rev: expected an integer >= 1, got {ppr!r}")
    if ppr < 1:
        raise CaseError(f"{where}.pulses_per_rev: must be >= 1, got {ppr!r}")
    shaft = v.get("shaft", "input")
    if not isinstance(shaft, str) or shaft.strip() not in shafts:
        raise CaseError(f"{where}.shaft: {shaft!r} is not a shaft of this case (shafts: {', '.join(shafts)})")
    return TachometerKeys(column, int(ppr), shaft.strip())


def _operating(table: dict) -> dict:
    """``[operating]`` with the input_* spellings mapped to the pinion_* keys (both spellings at once: an error)."""
    op = dict(table)
    for alias, key in OPERATING_ALIASES.items():
        if alias in op:
            if key in op:
                raise CaseError(f"operating.{alias}: given together with operating.{key} (the same quantity: the "
                                f"pinion of stage 1 is on the input shaft); give one of them")
            op[key] = op.pop(alias)
    return op


def _stages(doc: dict, path: Path) -> tuple[str, list[dict]]:
    """The section the gears come from and their tables, one per stage."""
    has_pair, has_stage = "pair" in doc, "stage" in doc
    if has_pair and has_stage:
        raise CaseError(f"{path}: has both [pair] and [[stage]] tables; a case is one gear pair ([pair]) or a train "
                        f"([[stage]] tables, one per stage from the input shaft on), not both")
    if not has_pair and not has_stage:
        raise CaseError(f"{path}: missing table [pair] (or [[stage]] tables, one per stage of a train)")
    if has_pair:
        return "pair", [doc["pair"]]
    tables = doc["stage"]
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise CaseError("stage: expected an array of tables [[stage]] (double brackets), one per stage")
    if not tables:
        raise CaseError("stage: expected at least one [[stage]] table")
    return "stage", tables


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
    """Read and check a case file. Raises :class:`CaseError` / :class:`GeometryError` with a one-line message.

    The gears are one ``[pair]`` table or ``[[stage]]`` tables (a train, stage 1 on the input shaft; each stage's
    keys those of ``[pair]``, named ``stage[k].key`` in messages, k from 1); having both or neither is an error.
    ``[record]`` and ``[baseline]`` are checked by :func:`check_record_table` (their files are not opened here)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise CaseError(f"{path}: cannot read the case file ({e.strerror})") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CaseError(f"{path}: TOML syntax error: {e}") from None
    section, tables = _stages(doc, path)
    for key in doc:
        if key not in _SECTIONS:
            import difflib

            close = difflib.get_close_matches(key, _SECTIONS, n=1)
            hint = f"did you mean [{close[0]}]? " if close else ""
            raise CaseError(f"{key}: unknown table or key at the top level of {path.name} ({hint}known: "
                            f"{', '.join(_SECTIONS)})")
    where = ["pair"] if section == "pair" else [f"stage[{i}]" for i in range(1, len(tables) + 1)]
    stages = tuple(pair_from_table(t, where=w) for t, w in zip(tables, where))
    shafts = shaft_names(len(stages))
    faults = doc.get("fault", [])
    if not isinstance(faults, list) or not all(isinstance(f, dict) for f in faults):
        raise CaseError("fault: expected an array of tables [[fault]] (double brackets), one per fault")
    record, baseline = doc.get("record"), doc.get("baseline")
    if record is not None:
        record = _table(doc, "record", _RECORD_KEYS)
        check_record_table(record, "record", shafts)
    if baseline is not None:
        baseline = _table(doc, "baseline", _RECORD_KEYS)
        check_record_table(baseline, "baseline", shafts)
    operating = _operating(_table(doc, "operating", _OPERATING_KEYS))
    return Case(stages[0], tables[0], _table(doc, "support", _SUPPORT_KEYS), operating, faults, record, str(path),
                stages=stages, stage_tables=tuple(tables), baseline=baseline, section=section)


def example_case_path() -> Path:
    """The built-in example case (the 23/84 spur pair of the cylindrical-gear fault study)."""
    return Path(__file__).resolve().parent.parent / "data" / "example.toml"
