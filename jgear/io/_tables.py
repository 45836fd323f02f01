"""Writing result tables atomically: a failed run leaves nothing partial behind."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np


def write_csv(path: str | Path, columns: dict[str, np.ndarray], formats: dict[str, str] | None = None) -> None:
    """Write equal-length ``columns`` as CSV with a header, via a temporary file renamed into place."""
    path = Path(path)
    formats = formats or {}
    arrays = {k: np.asarray(v) for k, v in columns.items()}
    n = {len(v) for v in arrays.values()}
    if len(n) != 1:
        raise ValueError(f"columns have different lengths: { {k: len(v) for k, v in arrays.items()} }")
    for k, v in arrays.items():
        if not np.all(np.isfinite(v)):
            raise ValueError(f"column {k!r} holds non-finite values; nothing written")
    fmt = [formats.get(k, "%.10g") for k in arrays]
    data = np.column_stack(list(arrays.values()))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            np.savetxt(fh, data, delimiter=",", header=",".join(arrays), comments="", fmt=fmt)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
