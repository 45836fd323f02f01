"""The sweep file (TOML): fault kinds × severity × speed × torque, on a grid or a Latin hypercube.

```toml
case = "case.toml"              # optional, relative to this file; default: jgear's built-in example

[sweep]
design = "grid"                 # grid | latin_hypercube
# samples = 32                  # latin_hypercube only: cases per fault kind (an error on a grid)
seed = 0                        # the Latin hypercube draw and the sensor noise
speed_rpm = [1000.0, 2000.0]    # grid: the levels (or {min, max, num}); latin_hypercube: [min, max]
torque = [10.0, 30.0]           # N m, likewise
duration = 1.0                  # s of record per case (after the transient)
transient = 0.05                # s simulated and dropped
sample_rate = 51200.0           # Hz
channel = "pinion_y_acceleration"
noise_snr_db = 30.0             # sensor noise: white, this SNR against the case's own signal RMS ("inf": none)
batch_size = 16                 # cases per jitted batch (the unit of work and of a store chunk)
oversampling = "auto"           # the model is sampled at R × sample_rate, then decimated by a linear-phase
                                # anti-alias FIR (an acceleration from the sampled displacement:
                                # signals._acquisition); "auto": the smallest power of two >= 2 with
                                # R × sample_rate >= 4 × the model's highest natural frequency (what the solution
                                # holds above the internal Nyquist frequency folds onto the record's orders)
steps_per_sample = "auto"       # the jump-aligned fixed-step solver: steps per output sample, a multiple of R
                                # ("auto": R, one step per internal sample)

[[kind]]
name = "healthy"                # no fault: severity 0

[[kind]]
name = "crack"
fault = {kind = "crack", member = "pinion", tooth = 0, angle_deg = 45.0}   # a case-file [[fault]] table
severity = "depth"              # the key of that table that is swept
levels = [0.5e-3, 1.0e-3, 2.0e-3, 3.0e-3]   # grid: levels (or {min, max, num}); latin_hypercube: [min, max]
```

Everything is checked before anything is computed or written. Here: unknown or misspelled keys and tables
anywhere (the error names the key and lists the known ones), keys the design does not read (``samples`` on a grid,
``num`` in a Latin-hypercube range), empty ranges, a grid level given twice (``sweep.speed_rpm``, ``sweep.torque``,
``kind[i].levels``: duplicate cases in the store) and two kinds that would give the same cases. When the sweep's
model is built (:class:`~jgear.sweep.SweepModel`), still before the store is made: the fault tables (their keys
too), a severity key the fault does not have, a severity the fault model rejects (e.g. a crack deeper than the
tooth), a record shorter than three revolutions of the slowest shaft.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CaseError

_SWEEP_KEYS = {
    "design": "grid", "samples": 16, "seed": 0, "speed_rpm": None, "torque": None, "duration": 1.0,
    "transient": 0.05, "sample_rate": 51200.0, "channel": "pinion_y_acceleration", "noise_snr_db": 30.0,
    "batch_size": 16, "steps_per_sample": "auto", "oversampling": "auto",
}
_KIND_KEYS = ("name", "fault", "severity", "levels")
_TOP_KEYS = ("case", "sweep", "kind")
_RANGE_KEYS = ("min", "max", "num")


def _unknown(where: str, key: str, known, noun: str = "key") -> CaseError:
    """The error for an unknown key: names it, lists the known ones and suggests the closest."""
    known = tuple(known)
    close = difflib.get_close_matches(str(key), known, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return CaseError(f"{where}: unknown {noun} (known: {', '.join(known)}){hint}")


@dataclass(frozen=True)
class Kind:
    """One fault kind of a sweep: its name, the case-file fault table (None: healthy), the swept key and its
    levels (grid) or range (Latin hypercube)."""

    name: str
    fault: dict | None
    severity: str | None
    levels: tuple[float, ...]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, checked sweep file. ``cases()`` gives the case table; ``digest`` identifies the sweep (with the
    case file's text), so a store knows which sweep it holds."""

    source: str
    case_path: Path | None
    case_text: str
    settings: dict
    kinds: tuple[Kind, ...]
    text: str = field(repr=False)

    def __getattr__(self, key):
        try:
            return self.__dict__["settings"][key]
        except KeyError:
            raise AttributeError(key) from None

    @property
    def digest(self) -> str:
        blob = json.dumps({"settings": self.settings, "kinds": [k.__dict__ for k in self.kinds],
                           "case": self.case_text}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def cases(self) -> dict[str, np.ndarray]:
        """The case table: ``kind`` (index into ``kinds``), ``severity`` (the kind's key, SI), ``speed_rpm``,
        ``torque`` (N m): one array each, in the order the store holds them."""
        rows = []
        if self.design == "grid":
            for i, k in enumerate(self.kinds):
                for s in (k.levels if k.fault is not None else (0.0,)):
                    for v in self.speed_rpm:
                        for t in self.torque:
                            rows.append((i, s, v, t))
        else:
            rng = np.random.default_rng(self.seed)
            n = self.samples
            for i, k in enumerate(self.kinds):
                u = (rng.permuted(np.tile(np.arange(n), (3, 1)), axis=1) + rng.random((3, n))) / n
                lo = [k.levels[0] if k.fault is not None else 0.0, self.speed_rpm[0], self.torque[0]]
                hi = [k.levels[1] if k.fault is not None else 0.0, self.speed_rpm[1], self.torque[1]]
                vals = np.asarray(lo)[:, None] + u * (np.asarray(hi) - np.asarray(lo))[:, None]
                rows += [(i, *vals[:, j]) for j in range(n)]
        a = np.asarray(rows, dtype=float)
        return {"kind": a[:, 0].astype(np.int32), "severity": a[:, 1], "speed_rpm": a[:, 2], "torque": a[:, 3]}


def _levels(value, where: str, design: str, positive: bool) -> tuple[float, ...]:
    if isinstance(value, dict):
        for key in value:
            if key not in _RANGE_KEYS:
                raise _unknown(f"{where}.{key}", key, _RANGE_KEYS)
        if design != "grid" and "num" in value:
            raise CaseError(f"{where}.num: only read by design = 'grid' (a Latin hypercube draws sweep.samples values "
                            f"from [min, max])")
        for key in ("min", "max"):
            if key not in value:
                raise CaseError(f"{where}.{key}: missing key")
        num = value.get("num", 2)
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise CaseError(f"{where}.num: must be an integer >= 1, got {num!r}")
        vals = [value["min"], value["max"]] if design != "grid" else None
        if vals is None:
            lo, hi = value["min"], value["max"]
            if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (lo, hi)):
                raise CaseError(f"{where}: min and max must be numbers")
            vals = list(np.linspace(lo, hi, num)) if num > 1 else [lo]
    elif isinstance(value, list):
        vals = value
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        vals = [value]
    else:
        raise CaseError(f"{where}: expected a list of numbers or a {{min, max, num}} table, got {value!r}")
    if len(vals) == 0:
        raise CaseError(f"{where}: empty range")
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in vals):
        raise CaseError(f"{where}: every value must be a finite number, got {vals!r}")
    if positive and any(x <= 0 for x in vals):
        raise CaseError(f"{where}: values must be > 0, got {vals!r}")
    if any(x < 0 for x in vals):
        raise CaseError(f"{where}: values must be >= 0, got {vals!r}")
    if design == "grid":
        seen = set()
        for x in vals:
            if float(x) in seen:
                how = " (min = max with num > 1)" if isinstance(value, dict) else ""
                raise CaseError(f"{where}: repeated value {float(x)!r}{how}; each level gives its own cases, so a "
                                f"repeated one would give duplicate cases")
            seen.add(float(x))
    else:
        if len(vals) == 1:
            vals = [vals[0], vals[0]]
        if len(vals) != 2 or vals[1] < vals[0]:
            raise CaseError(f"{where}: a Latin hypercube needs a range [min, max] with min <= max, got {vals!r}")
    return tuple(float(x) for x in vals)


def _positive(t: dict, key: str, integer: bool = False, allow_inf: bool = False):
    v = t[key]
    if isinstance(v, str) and allow_inf and v.lower() in ("inf", "none"):
        return math.inf
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or not (v > 0 or (key == "transient" and v == 0)):
        kind = "an integer" if integer else "a number"
        extra = ' (or "inf")' if allow_inf else ""
        raise CaseError(f"sweep.{key}: must be {kind} > 0{extra}, got {v!r}")
    return v


def parse_sweep(text: str, source: str = "<sweep>", base: Path | None = None) -> SweepSpec:
    """Parse and check a sweep file's text (``base``: the folder relative case paths start from)."""
    from ..case import example_case_path

    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CaseError(f"{source}: not valid TOML ({e})") from None
    for key in doc:
        if key not in _TOP_KEYS:
            raise _unknown(f"{source}: {key}", key, _TOP_KEYS, "top-level key or table")
    case = doc.get("case")
    if case is not None and not isinstance(case, str):
        raise CaseError(f"case: expected a file name, got {case!r}")
    case_path = example_case_path() if case is None else (Path(base or ".") / case)
    if not case_path.is_file():
        raise CaseError(f"case: no such file {str(case_path)!r}")
    sweep = doc.get("sweep")
    if sweep is None:
        raise CaseError(f"{source}: missing [sweep] table")
    if not isinstance(sweep, dict):
        raise CaseError(f"sweep: expected one [sweep] table, got {type(sweep).__name__}")
    for key in sweep:
        if key not in _SWEEP_KEYS:
            raise _unknown(f"sweep.{key}", key, _SWEEP_KEYS, "parameter")
    s = {**_SWEEP_KEYS, **sweep}
    if s["design"] not in ("grid", "latin_hypercube"):
        raise CaseError(f"sweep.design: must be 'grid' or 'latin_hypercube', got {s['design']!r}")
    if s["design"] == "grid" and "samples" in sweep:
        raise CaseError("sweep.samples: only read by design = 'latin_hypercube' (a grid runs every level of every "
                        "axis); remove it or set design")
    for key in ("speed_rpm", "torque"):
        if s[key] is None:
            raise CaseError(f"sweep.{key}: missing key")
        s[key] = _levels(s[key], f"sweep.{key}", s["design"], positive=True)
    for key in ("duration", "sample_rate", "transient"):
        _positive(s, key)
        s[key] = float(s[key])
    for key in ("samples", "batch_size", "steps_per_sample", "oversampling"):
        if key in ("steps_per_sample", "oversampling") and s[key] == "auto":
            continue
        _positive(s, key, integer=True)
    s["noise_snr_db"] = float(_positive(s, "noise_snr_db", allow_inf=True))
    if isinstance(s["seed"], bool) or not isinstance(s["seed"], int) or s["seed"] < 0:
        raise CaseError(f"sweep.seed: must be an integer >= 0, got {s['seed']!r}")
    if "auto" not in (s["steps_per_sample"], s["oversampling"]) and s["steps_per_sample"] % s["oversampling"]:
        raise CaseError(f"sweep.steps_per_sample: must be a multiple of sweep.oversampling ({s['oversampling']}), "
                        f"got {s['steps_per_sample']}")
    if not isinstance(s["channel"], str):
        raise CaseError(f"sweep.channel: expected a channel name, got {s['channel']!r}")
    kinds_doc = doc.get("kind")
    if kinds_doc is None or (isinstance(kinds_doc, list) and not kinds_doc):
        raise CaseError(f"{source}: no [[kind]] tables (at least one fault kind, e.g. name = \"healthy\")")
    if not isinstance(kinds_doc, list):
        raise CaseError(f"kind: expected an array of tables [[kind]], got {type(kinds_doc).__name__}")
    kinds, names = [], set()
    for i, kt in enumerate(kinds_doc):
        where = f"kind[{i}]"
        if not isinstance(kt, dict):
            raise CaseError(f"{where}: expected a [[kind]] table, got {kt!r}")
        for key in kt:
            if key not in _KIND_KEYS:
                raise _unknown(f"{where}.{key}", key, _KIND_KEYS)
        name = kt.get("name")
        if not isinstance(name, str) or not name:
            raise CaseError(f"{where}.name: missing key")
        if name in names:
            raise CaseError(f"{where}.name: {name!r} given twice")
        names.add(name)
        fault = kt.get("fault")
        if fault is None:
            if "severity" in kt or "levels" in kt:
                raise CaseError(f"{where}: severity and levels need a fault table")
            kinds.append(Kind(name, None, None, ()))
            continue
        if not isinstance(fault, dict):
            raise CaseError(f"{where}.fault: expected a fault table")
        key = kt.get("severity")
        if not isinstance(key, str):
            raise CaseError(f"{where}.severity: missing key (the fault table's key that is swept)")
        if "levels" not in kt:
            raise CaseError(f"{where}.levels: missing key")
        levels = _levels(kt["levels"], f"{where}.levels", s["design"], positive=False)
        kinds.append(Kind(name, dict(fault), key, levels))
    if s["design"] == "grid":
        _no_repeated_kinds(kinds)
    return SweepSpec(source, None if case is None else case_path, case_path.read_text(), s, tuple(kinds), text)


def _no_repeated_kinds(kinds: list[Kind]) -> None:
    """On a grid, two kinds with the same fault table and swept key that share a level (or two healthy kinds) would
    give the same cases twice."""
    seen: dict[str, list[int]] = {}
    for i, k in enumerate(kinds):
        ident = json.dumps([k.fault, k.severity], sort_keys=True, default=str)
        for j in seen.get(ident, []):
            other = kinds[j]
            if k.fault is None:
                raise CaseError(f"kind[{i}]: a second healthy kind (kind[{j}] {other.name!r} is healthy too): the "
                                f"same cases twice")
            common = sorted(set(k.levels) & set(other.levels))
            if common:
                raise CaseError(f"kind[{i}].levels: {k.severity} = {common[0]!r} repeats kind[{j}] {other.name!r} "
                                f"(the same fault table): the same cases twice")
        seen.setdefault(ident, []).append(i)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file."""
    path = Path(path)
    if not path.is_file():
        raise CaseError(f"{path}: no such sweep file")
    return parse_sweep(path.read_text(), str(path), path.parent)


def spec_to_dict(spec: SweepSpec) -> dict[str, Any]:
    """What a worker needs to rebuild the spec (plain data, picklable)."""
    return {"text": spec.text, "source": spec.source,
            "base": str(spec.case_path.parent) if spec.case_path is not None else None}
