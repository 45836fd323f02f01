"""Measured FRFs in the Universal File Format, dataset 58 ("function at nodal DOF"), through pyuff.

Reading: every type-58 record of function type 4 (frequency response function) is one channel A_ij: i from its
response direction, j from its reference direction (1 = +X, 2 = +Y; −1, −2 the negative axes, whose sign is
undone; other directions are an error). The ordinate's specific data type places the response quantity:
12 (acceleration) or 0 (unknown) as it is, 11 (velocity) and 8 (displacement) converted to accelerance by
jω and −ω². A type-58 record of function type 6 (coherence, γ²; the UFF function-type table numbers it 6 — type 9
is a power spectral density) for the same directions weighs that channel (:mod:`._measured`). All channels must
share one frequency axis (Hz, > 0). Units are taken as SI (m/s² per N).

Writing (:func:`write_uff`) gives ASCII records with double-precision ordinates; the UFF ASCII abscissa is stored
to 6 significant digits (format E13.5), so a read-back frequency can differ from the written one by 5e-6 relative.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import JGearError
from ._measured import CHANNELS, MeasuredFRF, _assemble, _atomic, _check_coherence, _INDEX, check_axis
from ._support_frf import convert

_DIRECTION = {1: 0, 2: 1}
_QUANTITY = {0: "acceleration", 12: "acceleration", 11: "velocity", 8: "displacement"}
_FRF, _COHERENCE = 4, 6


def _pyuff():
    try:
        import pyuff
    except ImportError:  # pragma: no cover - a core dependency
        raise JGearError("reading UFF files needs pyuff (pip install pyuff)") from None
    return pyuff


def _channel(src, k, rec) -> tuple[str, float]:
    """(channel name, sign) of record k from its response and reference directions."""
    out = []
    for key in ("rsp_dir", "ref_dir"):
        d = int(rec.get(key, 0))
        if abs(d) not in _DIRECTION:
            raise JGearError(f"{src}: record {k} ({key} = {d}): only the x (±1) and y (±2) translations can be "
                             f"placed in the 2×2 support FRF")
        out.append(d)
    ch = "xy"[_DIRECTION[abs(out[0])]] + "xy"[_DIRECTION[abs(out[1])]]
    return ch, float(np.sign(out[0]) * np.sign(out[1]))


def read_uff(path: str | Path, min_points: int = 8) -> MeasuredFRF:
    """Read the support FRFs (and coherences) of a UFF file (module docstring); ``min_points``: the fewest
    frequencies accepted (the number of parameters to fit)."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise JGearError(f"{src}: cannot read the FRF file (no such file)")
    pyuff = _pyuff()
    try:
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in uff.get_set_types()]
    except Exception as e:  # pyuff raises bare Exceptions on malformed files
        raise JGearError(f"{src}: not a readable Universal File Format file ({e})") from None
    if 58 not in types:
        found = ", ".join(str(t) for t in sorted(set(types))) or "none"
        raise JGearError(f"{src}: no type-58 record (function at nodal DOF, the UFF FRF dataset); the file holds "
                         f"dataset types: {found}")
    try:
        sets = uff.read_sets()
    except Exception as e:
        raise JGearError(f"{src}: cannot read its UFF records ({e})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    frf, coh, axes = {}, {}, {}
    for k, rec in enumerate(sets):
        if int(rec.get("type", 0)) != 58 or int(rec.get("func_type", -1)) not in (_FRF, _COHERENCE):
            continue
        ch, sign = _channel(src, k, rec)
        kind = int(rec["func_type"])
        store = frf if kind == _FRF else coh
        label = "FRF" if kind == _FRF else "coherence"
        if ch in store:
            raise JGearError(f"{src}: two {label} records for channel {ch} (records {store[ch][0]} and {k}); "
                             f"keep one response/reference node pair per file")
        x = np.asarray(rec["x"], dtype=float)
        data = np.asarray(rec["data"])
        if data.shape != x.shape:
            raise JGearError(f"{src}: record {k}: {data.size} values for {x.size} frequencies")
        if kind == _FRF:
            if not np.iscomplexobj(data):
                raise JGearError(f"{src}: record {k} (channel {ch}): an FRF must be complex (ordinate data type 5 "
                                 f"or 6), got real values")
            q = int(rec.get("ordinate_spec_data_type", 0))
            if q not in _QUANTITY:
                raise JGearError(f"{src}: record {k} (channel {ch}): ordinate specific data type {q}; expected "
                                 f"12 (acceleration), 11 (velocity) or 8 (displacement)")
            with np.errstate(all="ignore"):
                data = sign * np.asarray(convert(data, x, _QUANTITY[q], "acceleration"))
        else:
            data = np.real(data)
        store[ch] = (k, data)
        axes[(label, ch)] = x
    if not frf:
        raise JGearError(f"{src}: no type-58 record of function type 4 (frequency response function)")
    for ch in coh:
        if ch not in frf:
            raise JGearError(f"{src}: a coherence record for channel {ch} without its FRF record")
    (label0, ch0), f = next(iter(axes.items()))
    for (label, ch), x in axes.items():
        if x.shape != f.shape or not np.allclose(x, f, rtol=1e-6, atol=0.0):
            raise JGearError(f"{src}: the frequency axes differ between channels: {label0} {ch0} has {f.size} "
                             f"points, {f.min():g}–{f.max():g} Hz, {label} {ch} has {x.size} points, "
                             f"{x.min():g}–{x.max():g} Hz")
    check_axis(src, f)
    a = np.zeros((f.size, 2, 2), complex)
    g = np.full((f.size, 2, 2), np.nan)
    for ch, (_, data) in frf.items():
        a[:, _INDEX[ch][0], _INDEX[ch][1]] = data
    for ch, (_, data) in coh.items():
        g[:, _INDEX[ch][0], _INDEX[ch][1]] = _check_coherence(src, ch, data)
    chans = [ch for ch in CHANNELS if ch in frf]
    return _assemble(src, f, a, g if coh else None, chans, min_points)


def write_uff(path: str | Path, measured: MeasuredFRF, node: int = 1, name: str = "support") -> None:
    """Write the measured channels as type-58 accelerance records (function type 4, response and reference at
    ``node``, directions +X = 1, +Y = 2) and their coherences (function type 6), via a temporary file."""
    pyuff = _pyuff()
    path = Path(path)
    f, a = np.asarray(measured.frequency, dtype=float), np.asarray(measured.frf)
    g = None if measured.coherence is None else np.asarray(measured.coherence)
    records = []
    for ch in measured.channels:
        i, j = _INDEX[ch]
        common = dict(binary=0, rsp_node=node, rsp_dir=i + 1, ref_node=node, ref_dir=j + 1, rsp_ent_name=name,
                      ref_ent_name=name, x=f, abscissa_spacing=0, abscissa_spec_data_type=18)
        records.append(pyuff.prepare_58(func_type=_FRF, id1=f"accelerance {ch}", data=a[:, i, j].astype(complex),
                                        ordinate_spec_data_type=12, orddenom_spec_data_type=13, **common))
        if g is not None and np.all(np.isfinite(g[:, i, j])):
            records.append(pyuff.prepare_58(func_type=_COHERENCE, id1=f"coherence {ch}", data=g[:, i, j].astype(float),
                                            ordinate_spec_data_type=0, orddenom_spec_data_type=0, **common))

    def write(tmp):
        tmp.unlink()
        pyuff.UFF(str(tmp)).write_sets(records, mode="add")

    _atomic(path, write)
