"""Writing files atomically and all-or-nothing: every output of a command is checked before the work, written to a
temporary file beside its final name and renamed into place together with the others; an error leaves none of them
(and no folder that was made for them)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path

from ..errors import JGearError


def _mode_for(path: Path) -> int:
    """The permissions ``path`` should get: those of the file it replaces, else what the umask gives a new file."""
    try:
        return os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def temporary_beside(path: Path) -> Path:
    """An empty temporary file next to ``path`` (same file system, so the rename is atomic) with the permissions the
    final file should have (mkstemp's own are 0600). The parent folder must exist."""
    # the final suffix kept (``.name.xxxx.png``): writers that infer the format from the name still work
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix or ".tmp")
    os.close(fd)
    os.chmod(tmp, _mode_for(path))
    return Path(tmp)


def _missing_parents(path: Path) -> list[Path]:
    """The folders above ``path`` that do not exist yet, deepest first."""
    return [p for p in [path.parent, *path.parent.parents] if not p.exists()]


class Outputs:
    """The files one command writes, named up front and committed together.

    ``outputs``: {what (e.g. ``"--out"``): path}; ``inputs``: {what: path} that no output may overwrite. The checks
    run in the constructor, before any expensive work: an output that is an existing folder, the same path as an
    input or as another output, or below an existing file raises :class:`JGearError` naming the option. Missing
    folders are made (for every output alike) and removed again if the command fails.

    Use as a context manager: ``with outputs: write(outputs.path("--out"))``; on leaving without an error every
    temporary file is renamed into place, on an error all are removed.
    """

    def __init__(self, outputs: Mapping[str, str | Path], inputs: Mapping[str, str | Path] | None = None):
        self.final = {what: Path(p) for what, p in outputs.items()}
        taken = {Path(p).resolve(): what for what, p in (inputs or {}).items()}
        for what, path in self.final.items():
            if path.is_dir():
                raise JGearError(f"{what}: {path} is a folder; give a file name")
            blocked = next((p for p in [path.parent, *path.parent.parents] if p.exists() and not p.is_dir()), None)
            if blocked is not None:
                raise JGearError(f"{what}: cannot write {path}: {blocked} is a file, not a folder")
            key = path.resolve()
            if key in taken:
                raise JGearError(f"{what}: {path} would overwrite {taken[key]}")
            taken[key] = what
        self._temps: dict[str, Path] = {}
        self._made: list[Path] = []

    def path(self, what: str) -> Path:
        """The temporary path to write the output ``what`` to (made on first call)."""
        if what not in self._temps:
            final = self.final[what]
            for folder in reversed(_missing_parents(final)):
                folder.mkdir()
                self._made.append(folder)
            self._temps[what] = temporary_beside(final)
        return self._temps[what]

    def commit(self) -> None:
        for what, tmp in self._temps.items():
            os.replace(tmp, self.final[what])
        self._temps, self._made = {}, []

    def discard(self) -> None:
        for tmp in self._temps.values():
            if tmp.exists():
                tmp.unlink()
        for folder in reversed(self._made):  # made outermost first: remove the deepest first
            if folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()
        self._temps, self._made = {}, []

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.commit()
        else:
            self.discard()


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` and rename the temporary file into ``path``: a reader sees the old file or the whole new
    one; nothing is left behind on failure. Missing folders are made."""
    path = Path(path)
    with Outputs({str(path): path}) as out:
        write(out.path(str(path)))
