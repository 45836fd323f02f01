"""Measured support FRFs from a file, the reader chosen by the file's suffix, checked for the support fit."""

from __future__ import annotations

from pathlib import Path

from ..errors import JGearError
from ._measured import MeasuredFRF, check_support_channels, read_csv
from ._uff import read_uff

UFF_SUFFIXES = (".uff", ".unv", ".uf")


def read_frf(path: str | Path, min_points: int = 8, support_fit: bool = True) -> MeasuredFRF:
    """Read measured support FRFs by file suffix: .uff/.unv/.uf (UFF dataset 58, :func:`read_uff`) or .csv
    (:func:`read_csv`). ``min_points``: the fewest frequencies accepted (the number of parameters to fit);
    ``support_fit``: also check that the file holds the channels the 2×2 support fit needs (xx, yy and xy or yx,
    :func:`check_support_channels`). Bad input raises :class:`JGearError` naming the file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in UFF_SUFFIXES:
        measured = read_uff(path, min_points)
    elif suffix == ".csv":
        measured = read_csv(path, min_points)
    else:
        raise JGearError(f"{path}: unknown FRF file type {path.suffix!r} (expected .uff, .unv, .uf or .csv)")
    if support_fit:
        check_support_channels(measured)
    return measured
