"""Measured FRFs in the Universal File Format, dataset 58 ("function at nodal DOF"), through pyuff.

Reading: every type-58 record of function type 4 (frequency response function) is one channel A_ij: i from its
response direction, j from its reference direction (1 = +X, 2 = +Y; −1, −2 the negative axes, whose sign is
undone; other directions are an error). The ordinate's specific data type places the response quantity:
12 (acceleration) or 0 (unknown) as it is, 11 (velocity) and 8 (displacement) converted to accelerance by
jω and −ω². A type-58 record of function type 6 (coherence, γ²; the UFF function-type table numbers it 6 — type 9
is a power spectral density) for the same directions weighs that channel (:mod:`._measured`). All channels must
share one frequency axis (Hz, > 0). Units are taken as SI (m/s² per N).

Every dataset must be complete: pyuff pairs the ``    -1`` delimiter lines and silently drops an unterminated last
dataset (a truncated file), so the reader counts the delimited blocks and their type lines in the raw text itself
and compares them with what pyuff read; a dataset without its closing delimiter, without a type line, with text
outside any dataset or with fewer points than its header gives raises :class:`JGearError` naming the file and the
dataset ("dataset 3, the last, is not terminated"). Coherence records are for every FRF channel or none.

Writing (:func:`write_uff`) gives ASCII records with double-precision ordinates; the UFF ASCII abscissa is stored
to 6 significant digits (format E13.5), so a read-back frequency can differ from the written one by 5e-6 relative.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import JGearError
from ._measured import CHANNELS, INDEX, MeasuredFRF, assemble, atomic_write, check_axis, check_coherence
from ._support_frf import convert

_DIRECTION = {1: 0, 2: 1}
_QUANTITY = {0: "acceleration", 12: "acceleration", 11: "velocity", 8: "displacement"}
_FRF, _COHERENCE = 4, 6


def _pyuff():
    try:
        import pyuff
    except ImportError:  # the optional extra `uff`
        raise JGearError("UFF files need pyuff: pip install 'jgear[uff]' (or give the FRFs as CSV)") from None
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


def _is_delimiter(line: bytes) -> bool:
    """A dataset delimiter: the line ``    -1`` (I6), possibly padded with blanks."""
    return line.strip() == b"-1"


def dataset_blocks(src: str, raw: bytes) -> list[int]:
    """The dataset type of every delimited block of a UFF file's raw bytes, in order; raises :class:`JGearError`
    for an unterminated block, a block without a type line and text outside any block. A text with no delimiter at
    all gives [] (the caller says it holds no dataset)."""
    lines = raw.splitlines()
    starts, types, inside = [], [], False
    for n, line in enumerate(lines):
        if _is_delimiter(line):
            inside = not inside
            if inside:
                starts.append(n)
            continue
        if not inside and line.strip():
            if not starts:
                if any(_is_delimiter(x) for x in lines[n + 1:]):
                    raise JGearError(f"{src}: line {n + 1} lies before the first dataset (UFF datasets open with a "
                                     f"'    -1' line)")
                return []
            raise JGearError(f"{src}: line {n + 1} lies outside any dataset, after dataset {len(starts)} (a "
                             f"damaged or incomplete file?)")
    total = len(starts)
    if inside:
        raise JGearError(f"{src}: dataset {total}, the last (from line {starts[-1] + 1}), is not terminated (no "
                         f"closing '    -1' line): the file is truncated")
    for k, start in enumerate(starts):
        head = lines[start + 1]
        try:
            if _is_delimiter(head):
                raise ValueError("empty dataset")
            types.append(int(head[:6]))
        except ValueError:
            raise JGearError(f"{src}: dataset {k + 1} of {total} (line {start + 1}) has no dataset type on its "
                             f"first line") from None
    return types


def read_uff(path: str | Path, min_points: int = 8) -> MeasuredFRF:
    """Read the support FRFs (and coherences) of a UFF file (module docstring); ``min_points``: the fewest
    frequencies accepted (the number of parameters to fit)."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise JGearError(f"{src}: cannot read the FRF file (no such file)")
    try:
        blocks = dataset_blocks(src, path.read_bytes())
    except OSError as e:
        raise JGearError(f"{src}: cannot read the FRF file ({e.strerror or e})") from None
    pyuff = _pyuff()
    try:
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in uff.get_set_types()] if blocks else []
    except Exception as e:  # pyuff raises bare Exceptions on malformed files
        raise JGearError(f"{src}: not a readable Universal File Format file ({e})") from None
    if types != blocks:
        raise JGearError(f"{src}: holds {len(blocks)} datasets (types {', '.join(map(str, blocks))}), pyuff read "
                         f"{len(types)} (types {', '.join(map(str, types)) or 'none'}): a damaged file?")
    if 58 not in types:
        found = ", ".join(str(t) for t in sorted(set(types))) or "none"
        raise JGearError(f"{src}: no type-58 record (function at nodal DOF, the UFF FRF dataset); the file holds "
                         f"dataset types: {found}")
    try:
        sets = uff.read_sets()
    except Exception as e:
        raise JGearError(f"{src}: cannot read its UFF records ({e})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    if [int(rec.get("type", 0)) for rec in sets] != blocks:
        raise JGearError(f"{src}: holds {len(blocks)} datasets, pyuff returned {len(sets)} records: a damaged file?")
    frf, coh, axes = {}, {}, {}
    for k, rec in enumerate(sets):
        if int(rec.get("type", 0)) != 58:
            continue
        n_pts, got = rec.get("num_pts"), np.size(rec.get("x"))
        if n_pts is not None and int(n_pts) != got:
            raise JGearError(f"{src}: dataset {k + 1} of {len(sets)} (type 58) holds {got} points, its header "
                             f"gives {int(n_pts)}: an incomplete dataset")
        if int(rec.get("func_type", -1)) not in (_FRF, _COHERENCE):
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
    if coh and len(coh) != len(frf):
        lost = [ch for ch in CHANNELS if ch in frf and ch not in coh]
        raise JGearError(f"{src}: coherence records for {', '.join(ch for ch in CHANNELS if ch in coh)} but none for "
                         f"{', '.join(lost)}: give one for every FRF channel or none (a truncated file?)")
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
        a[:, INDEX[ch][0], INDEX[ch][1]] = data
    for ch, (_, data) in coh.items():
        g[:, INDEX[ch][0], INDEX[ch][1]] = check_coherence(src, ch, data)
    chans = [ch for ch in CHANNELS if ch in frf]
    return assemble(src, f, a, g if coh else None, chans, min_points)


def write_uff(path: str | Path, measured: MeasuredFRF, node: int = 1, name: str = "support") -> None:
    """Write the measured channels as type-58 accelerance records (function type 4, response and reference at
    ``node``, directions +X = 1, +Y = 2) and their coherences (function type 6), via a temporary file."""
    pyuff = _pyuff()
    path = Path(path)
    f, a = np.asarray(measured.frequency, dtype=float), np.asarray(measured.frf)
    g = None if measured.coherence is None else np.asarray(measured.coherence)
    records = []
    for ch in measured.channels:
        i, j = INDEX[ch]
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

    atomic_write(path, write)
