"""Writing result tables atomically: a failed run leaves nothing partial behind."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._outputs import atomic_write

_BLOCK_ROWS = 4096  # rows formatted by one % operation


def write_csv(path: str | Path, columns: dict[str, np.ndarray], formats: dict[str, str] | None = None,
              comment: str | None = None) -> None:
    """Write equal-length ``columns`` as CSV with a header, via a temporary file renamed into place.

    ``comment``: text written above the header, each of its lines as a ``# `` line (jgear's CSV readers skip lines
    that start with ``#``). The file gets the permissions of the file it replaces, else those the umask gives a new
    file (not mkstemp's 0600)."""
    lines = [] if comment is None else str(comment).splitlines() or [""]
    formats = formats or {}
    arrays = {k: np.asarray(v) for k, v in columns.items()}
    n = {len(v) for v in arrays.values()}
    if len(n) != 1:
        raise ValueError(f"columns have different lengths: { {k: len(v) for k, v in arrays.items()} }")
    for k, v in arrays.items():
        if not np.all(np.isfinite(v)):
            raise ValueError(f"column {k!r} holds non-finite values; nothing written")
    row = ",".join(formats.get(k, "%.10g") for k in arrays) + "\n"
    data = np.column_stack(list(arrays.values()))

    def write(tmp: Path) -> None:
        with open(tmp, "w") as fh:
            for line in lines:
                fh.write(f"# {line}".rstrip() + "\n")
            fh.write(",".join(arrays) + "\n")
            # what np.savetxt writes (each row ``row % tuple(values)``), formatted a block of rows at a time
            for i in range(0, data.shape[0], _BLOCK_ROWS):
                block = data[i: i + _BLOCK_ROWS]
                fh.write((row * block.shape[0]) % tuple(block.ravel().tolist()))

    atomic_write(path, write)  # the mode of the file it replaces, or the umask's; nothing left on failure
