"""The measured record of a case's ``[record]`` table: read and checked at the boundary.

``[record]`` names a CSV file (``.csv`` or gzip-compressed ``.csv.gz``, relative to the case file's folder) whose
header is ``time,<channel>[,...]``, the sample rate and the channel to diagnose. Every problem raises
:class:`~jgear.errors.CaseError` with one line naming the key (``record.sample_rate``) or the file, and the bound:

- no ``[record]`` table; ``record.file`` / ``record.sample_rate`` / ``record.channel`` missing or of the wrong type;
- a file that cannot be read, is not CSV, has no ``time`` first column or no data rows;
- a channel that is not a column of the file, or that jgear's models cannot produce (the known ones are listed);
- a non-numeric, NaN or infinite cell in the time column or the channel (the first bad row is named);
- a time column that is not strictly increasing and evenly spaced;
- a file whose rate (the time column's step) disagrees with ``record.sample_rate`` by more than 1e-6 relative;
- a record shorter than ``min_revolutions`` pinion revolutions at ``operating.pinion_speed_rpm``.
"""

from __future__ import annotations

import dataclasses
import gzip
import io
import math
import zlib
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..errors import CaseError
from ..io import describe_text

RATE_TOLERANCE = 1e-6  # relative agreement of the file's rate with record.sample_rate
STEP_TOLERANCE = 1e-4  # relative irregularity of a time step allowed (beyond the rounding of the CSV text)
TEXT_DIGITS = 10  # significant digits of time values a CSV is expected to carry (jgear's own writer: %.10g)


@dataclasses.dataclass(frozen=True)
class Record:
    """A measured channel: ``time`` (s) and ``values`` (the channel's unit), both shape (n,)."""

    time: np.ndarray
    values: np.ndarray
    sample_rate: float  # Hz: the case's record.sample_rate, checked against the file's time column
    channel: str
    source: str  # the file path

    @property
    def duration(self) -> float:
        """n / sample_rate, s."""
        return self.values.size / self.sample_rate


@dataclasses.dataclass(frozen=True)
class RecordSettings:
    """The checked keys of ``[record]``: the resolved file path, the sample rate (Hz) and the channel name."""

    file: Path
    sample_rate: float
    channel: str


def record_settings(case) -> RecordSettings:
    """Check the keys of the case's ``[record]`` table (no file is opened). Cheap: run it before building a model."""
    table = case.record
    if table is None:
        raise CaseError("record: missing table [record] (diagnose needs a measured record)")
    if not isinstance(table, dict):
        raise CaseError("record: expected a table [record]")
    for key, what in (("file", "the CSV file of the measured record"), ("sample_rate", "Hz"),
                      ("channel", "the measured channel, e.g. \"pinion_y_acceleration\"")):
        if key not in table:
            raise CaseError(f"record.{key}: missing key ({what})")
    file = table["file"]
    if not isinstance(file, str) or not file.strip():
        raise CaseError(f"record.file: expected a file name (string), got {file!r}")
    name = file.strip()
    if not (name.lower().endswith(".csv") or name.lower().endswith(".csv.gz")):
        raise CaseError(f"record.file: expected a .csv or .csv.gz file, got {file!r}")
    fs = table["sample_rate"]
    if isinstance(fs, bool) or not isinstance(fs, (int, float)):
        raise CaseError(f"record.sample_rate: expected a number (Hz), got {fs!r}")
    if not math.isfinite(fs) or not fs > 0:
        raise CaseError(f"record.sample_rate: must be a finite number > 0 (Hz), got {fs!r}")
    channel = table["channel"]
    if not isinstance(channel, str) or not channel.strip():
        raise CaseError(f"record.channel: expected a channel name (string), got {channel!r}")
    path = Path(name)
    if not path.is_absolute():
        path = Path(case.source).parent / path
    return RecordSettings(path, float(fs), channel.strip())


def _pinion_speed(case) -> float:
    rpm = case.operating.get("pinion_speed_rpm")
    if rpm is None:
        raise CaseError("operating.pinion_speed_rpm: missing key (needed to check the record's length)")
    if isinstance(rpm, bool) or not isinstance(rpm, (int, float)) or not math.isfinite(rpm) or not rpm > 0:
        raise CaseError(f"operating.pinion_speed_rpm: must be a number > 0, got {rpm!r}")
    return float(rpm)


def _open_text(path: Path):
    """The file's text (decompressed for .gz): read whole, so that a corrupt archive fails here, before parsing."""
    try:
        if path.name.lower().endswith(".gz"):
            with gzip.open(path, "rt", encoding="utf-8", newline="") as fh:
                return fh.read()
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CaseError(f"{path}: cannot read the record file named by record.file (no such file)") from None
    except (gzip.BadGzipFile, EOFError, zlib.error):
        raise CaseError(f"{path}: not a valid gzip file (record.file ends in .gz)") from None
    except OSError as e:
        raise CaseError(f"{path}: cannot read the record file ({e.strerror or e})") from None
    except UnicodeDecodeError:
        raise CaseError(f"{path}: not a text CSV file (cannot decode it as UTF-8)") from None


def _header(path: Path, text: str) -> tuple[list[str], int]:
    """The column names of the first line after any leading ``#`` comment lines (``jgear simulate`` writes what
    filter was applied there) and the offset where the data begin."""
    begin = 0
    while text.startswith("#", begin + (1 if begin == 0 and text.startswith("\ufeff") else 0)):
        nl = text.find("\n", begin)
        begin = len(text) if nl < 0 else nl + 1
    end = text.find("\n", begin)
    line = text[begin:] if end < 0 else text[begin:end]
    names = [c.strip().strip('"').strip("'").strip() for c in line.lstrip("\ufeff").rstrip("\r").split(",")]
    if not names or names[0] != "time":
        # the file's content is not echoed (a wrong file named by mistake may hold anything): describe it instead
        raise CaseError(f"{path}: the first line must be the header time,<channel>[,...]; its first cell is not "
                        f"'time' ({describe_text(names[0] if names else '')})")
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise CaseError(f"{path}: the header names column {dup!r} twice")
    return names, (len(text) if end < 0 else end + 1)


def _first_bad_cell(path: Path, body: str, columns: dict[str, int], ncol: int) -> CaseError:
    """The error naming the first row whose time or channel cell is not a finite number (the slow path)."""
    for row, line in enumerate(body.splitlines(), start=1):
        if not line.strip():
            return CaseError(f"{path}: data row {row} (line {row + 1}) is empty")
        cells = line.split(",")
        if len(cells) != ncol:
            return CaseError(f"{path}: data row {row} (line {row + 1}) has {len(cells)} cells, the header "
                             f"{ncol}")
        for name, i in columns.items():
            cell = cells[i].strip()
            try:
                x = float(cell)
            except ValueError:
                return CaseError(f"{path}: column {name!r}, data row {row} (line {row + 1}): not a number "
                                 f"({describe_text(cell)})")
            if not math.isfinite(x):
                return CaseError(f"{path}: column {name!r}, data row {row} (line {row + 1}): {x!r} "
                                 f"(NaN and inf are not allowed)")
    return CaseError(f"{path}: cannot parse the CSV data")


def read_record(case, known_channels: Iterable[str], min_revolutions: float = 10.0) -> Record:
    """Read and check the measured record of ``case`` (a :class:`jgear.case.Case` with a ``[record]`` table).

    ``known_channels``: the channels jgear's models produce (``record.channel`` must be one of them and a column of
    the file). Raises :class:`~jgear.errors.CaseError` with one line naming the key or the file.
    """
    settings = record_settings(case)
    known = sorted(set(known_channels))
    path, fs, channel = settings.file, settings.sample_rate, settings.channel
    if channel not in known:
        raise CaseError(f"record.channel: {channel!r} is not a channel the models produce (known: "
                        f"{', '.join(known) or 'none'})")
    rpm = _pinion_speed(case)
    text = _open_text(path)
    names, start = _header(path, text)
    if channel not in names:
        others = ", ".join(names[1:]) or "none"
        raise CaseError(f"{path}: no column {channel!r} (record.channel); the file's columns after time: {others}")
    body = text[start:]
    if not body.strip():
        raise CaseError(f"{path}: no data rows after the header")
    columns = {"time": 0, channel: names.index(channel)}
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", usecols=tuple(columns.values()), ndmin=2,
                          dtype=np.float64, comments=None)
    except ValueError:
        raise _first_bad_cell(path, body, columns, len(names)) from None
    if data.shape[0] != body.strip().count("\n") + 1 or not np.all(np.isfinite(data)):
        raise _first_bad_cell(path, body, columns, len(names)) from None
    del text, body
    t, x = np.ascontiguousarray(data[:, 0]), np.ascontiguousarray(data[:, 1])
    n = t.size
    if n < 2:
        raise CaseError(f"{path}: {n} data row; a record needs at least two samples")

    dt = np.diff(t)
    if not np.all(dt > 0):
        row = int(np.argmax(~(dt > 0))) + 2
        raise CaseError(f"{path}: column 'time' must be strictly increasing; data row {row} (line {row + 1}) "
                        f"has {float(t[row - 1]):.10g} after {float(t[row - 2]):.10g}")
    # the step: least squares over the whole record (the rounding of the CSV text averages out)
    k = np.arange(n, dtype=np.float64) - (n - 1) / 2.0
    step = float(np.dot(k, t - t.mean()) / np.dot(k, k))
    tol = max(STEP_TOLERANCE * step, 2 * 0.5 * 10.0 ** (1 - TEXT_DIGITS) * float(np.max(np.abs(t))))
    dev = np.abs(dt - step)
    if float(dev.max()) > tol:
        row = int(np.argmax(dev > tol)) + 2
        raise CaseError(f"{path}: column 'time' is not evenly spaced: the step before data row {row} "
                        f"(line {row + 1}) is {dt[row - 2]:.6g} s, the record's step {step:.6g} s "
                        f"(tolerance {STEP_TOLERANCE:g} relative)")
    file_rate = 1.0 / step
    if abs(file_rate - fs) > RATE_TOLERANCE * fs:
        raise CaseError(f"record.sample_rate: {fs:g} Hz disagrees with the file's time column "
                        f"({file_rate:.10g} Hz) of {path}")
    duration = n / fs
    needed = min_revolutions * 60.0 / rpm
    if duration < needed:
        raise CaseError(f"{path}: the record holds {duration:.4g} s = {duration * rpm / 60.0:.3g} pinion revolutions "
                        f"at operating.pinion_speed_rpm = {rpm:g}; diagnose needs at least {min_revolutions:g} "
                        f"({needed:.4g} s)")
    return Record(t, x, fs, channel, str(path))
