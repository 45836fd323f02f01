"""The measured record of a case's ``[record]`` (and ``[baseline]``) table: read and checked at the boundary.

One reader for every record (:func:`read_measured`'s file reading): ``.csv`` / ``.csv.gz`` with the header
``time,<column>[,...]``, or headerless ``.txt`` / ``.dat`` files of whitespace- or comma-separated columns named by
``columns``, or a ``.zip`` holding one such file; paths relative to the case file's folder. Every problem raises
:class:`~jgear.errors.CaseError` with one line naming the key (``record.sample_rate``) or the file, and the bound:

- no ``[record]`` table; ``record.file`` / ``record.sample_rate`` / ``record.channel`` missing or of the wrong type;
- a file that cannot be read, of another kind, without a ``time`` first column (with a header) or without data rows;
- a channel that is not a column of the file, or (:func:`read_record`) that jgear's models cannot produce;
- a non-numeric, NaN or infinite cell in the time column or a channel (the first bad row is named);
- a time column that is not strictly increasing and evenly spaced, or whose rate disagrees with
  ``record.sample_rate`` by more than 1e-6 relative;
- a record shorter than ``min_revolutions`` revolutions.

:func:`read_record` gives the one channel the diagnosis of a pair compares with its model (the file's time kept);
:func:`read_measured` gives a real acquisition's record: several channels, volts scaled to m/s² by
``sensitivity``, a tachometer column turned into pulse times and shaft angles (:mod:`jgear.signals._tachometer`),
the record cropped to the pulses.
"""

from __future__ import annotations

import dataclasses
import gzip
import io
import math
import zipfile
import zlib
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..case import check_record_table, nominal_input_speed_hz
from ..errors import CaseError, JGearError
from ..io import describe_text
from ..signals import check_pulses, check_speed, detect_pulses, measured_speed_hz, tachometer_angle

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


def record_settings(case) -> "MeasuredSettings":
    """Check the keys of the case's ``[record]`` for the single-pair diagnosis (:func:`measured_settings`, one
    channel, no tachometer: the single pair runs at its nominal speed). No file is opened; cheap: run it before
    building a model."""
    if getattr(case, "record", None) is None:
        raise CaseError("record: missing table [record] (diagnose needs a measured record)")
    settings = measured_settings(case, "record")
    if len(settings.channels) != 1:
        raise CaseError(f"record.channel: the diagnosis of a pair reads one channel, got {len(settings.channels)} "
                        f"({', '.join(settings.channels)})")
    if settings.tachometer is not None:
        raise CaseError("record.tachometer: the diagnosis of a pair uses the nominal speed "
                        "(operating.pinion_speed_rpm); a tachometer needs a [baseline] record (the diagnosis of a "
                        "train)")
    return settings


def _pinion_speed(case) -> float:
    rpm = case.operating.get("pinion_speed_rpm")
    if rpm is None:
        raise CaseError("operating.pinion_speed_rpm: missing key (needed to check the record's length)")
    if isinstance(rpm, bool) or not isinstance(rpm, (int, float)) or not math.isfinite(rpm) or not rpm > 0:
        raise CaseError(f"operating.pinion_speed_rpm: must be a number > 0, got {rpm!r}")
    return float(rpm)


def _open_text(path: Path, where: str = "record"):
    """The file's text (decompressed for .gz): read whole, so that a corrupt archive fails here, before parsing."""
    try:
        if path.name.lower().endswith(".gz"):
            with gzip.open(path, "rt", encoding="utf-8", newline="") as fh:
                return fh.read()
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CaseError(f"{path}: cannot read the record file named by {where}.file (no such file)") from None
    except (gzip.BadGzipFile, EOFError, zlib.error):
        raise CaseError(f"{path}: not a valid gzip file ({where}.file ends in .gz)") from None
    except OSError as e:
        raise CaseError(f"{path}: cannot read the record file ({e.strerror or e})") from None
    except UnicodeDecodeError:
        raise CaseError(f"{path}: not a text {'CSV ' if '.csv' in path.name.lower() else ''}file (cannot decode it "
                        f"as UTF-8)") from None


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


def _first_bad_cell(path, body: str, columns: dict[str, int], ncol: int, delimiter: str | None = ",",
                    first_line: int = 2, counted_by: str = "the header") -> CaseError:
    """The error naming the first row whose time or channel cell is not a finite number (the slow path).
    ``delimiter`` None: whitespace; ``first_line``: the file's line number of data row 1."""
    for row, line in enumerate(body.splitlines(), start=1):
        at = f"data row {row} (line {row + first_line - 1})"
        if not line.strip():
            return CaseError(f"{path}: {at} is empty")
        cells = line.split(delimiter) if delimiter is not None else line.split()
        if len(cells) != ncol:
            return CaseError(f"{path}: {at} has {len(cells)} cells, {counted_by} {ncol}")
        for name, i in columns.items():
            cell = cells[i].strip()
            try:
                x = float(cell)
            except ValueError:
                return CaseError(f"{path}: column {name!r}, {at}: not a number ({describe_text(cell)})")
            if not math.isfinite(x):
                return CaseError(f"{path}: column {name!r}, {at}: {x!r} (NaN and inf are not allowed)")
    return CaseError(f"{path}: cannot parse the {'CSV ' if delimiter == ',' else ''}data")


def _check_time(path, t: np.ndarray, fs: float, where: str = "record") -> None:
    """The time column of a CSV record: strictly increasing, evenly spaced, at ``where.sample_rate``."""
    n = t.size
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
        raise CaseError(f"{where}.sample_rate: {fs:g} Hz disagrees with the file's time column "
                        f"({file_rate:.10g} Hz) of {path}")


def read_record(case, known_channels: Iterable[str], min_revolutions: float = 10.0) -> Record:
    """Read and check the measured record of ``case`` (a :class:`jgear.case.Case` with a ``[record]`` table) for the
    diagnosis of a pair: the file as :func:`read_measured` reads it (a CSV with its time column, or headerless
    columns named by ``record.columns``, or a zip of one), one channel, scaled by ``record.sensitivity`` if given;
    time from the file's time column (else from 0).

    ``known_channels``: the channels jgear's models produce (``record.channel`` must be one of them and a column of
    the file). The record must hold ``min_revolutions`` pinion revolutions at ``operating.pinion_speed_rpm``.
    Raises :class:`~jgear.errors.CaseError` with one line naming the key or the file.
    """
    settings = record_settings(case)
    known = sorted(set(known_channels))
    channel, fs = settings.channels[0], settings.sample_rate
    if channel not in known:
        raise CaseError(f"record.channel: {channel!r} is not a channel the models produce (known: "
                        f"{', '.join(known) or 'none'})")
    rpm = _pinion_speed(case)
    source, cols, t = _read_columns(settings, [channel])
    x = cols[channel]
    n = x.size
    if n < 2:
        raise CaseError(f"{source}: {n} data row; a record needs at least two samples")
    if settings.sensitivity is not None:
        x = x / settings.sensitivity
    duration = n / fs
    needed = min_revolutions * 60.0 / rpm
    if duration < needed:
        raise CaseError(f"{source}: the record holds {duration:.4g} s = {duration * rpm / 60.0:.3g} pinion "
                        f"revolutions at operating.pinion_speed_rpm = {rpm:g}; diagnose needs at least "
                        f"{min_revolutions:g} ({needed:.4g} s)")
    return Record(np.arange(n) / fs if t is None else t, x, fs, channel, source)


# --- records as they come: several channels, volts, headerless text, zip archives, a tachometer -------------------

#: the file suffixes read_measured accepts, and how: "header" (time,<column>... first line) or "plain" (no header)
SUFFIXES = {".csv": "header", ".csv.gz": "header", ".txt": "plain", ".dat": "plain", ".zip": "zip"}


@dataclasses.dataclass(frozen=True)
class MeasuredSettings:
    """The checked keys of ``[record]`` / ``[baseline]`` (``where``) with the file resolved against the case file's
    folder; see :func:`jgear.case.check_record_table` for the keys."""

    where: str
    file: Path
    sample_rate: float
    channels: tuple[str, ...]
    columns: tuple[str, ...] | None
    locations: tuple[str, ...] | None
    sensitivity: float | None
    tachometer: object | None  # jgear.case.TachometerKeys: column, pulses_per_rev, shaft


@dataclasses.dataclass(frozen=True, eq=False)
class MeasuredRecord:
    """A measured record as :func:`read_measured` gives it (NumPy arrays, read-only).

    ``values``: (n_channels, n), m/s² (volts / ``sensitivity`` where the case gives one, else the file's unit);
    ``channels`` their names, ``locations`` the shaft whose bearing carries each sensor (or ``None``);
    ``time``: (n,) s from 0 at the first sample kept. With a tachometer the record is cropped to the span of its
    pulses (from the first sample at or after the first pulse to the last at or before the last pulse) so that
    every sample has an interpolated, not extrapolated, shaft angle: ``pulse_times`` (P,) s on the clock of
    ``time`` (the first within one sample before 0), ``pulses_per_rev``, ``tachometer_shaft``; ``first_sample`` is
    the file's sample index of time 0. ``speed_ratios``: each shaft's nominal speed relative to the input shaft
    (the case's tooth ratios; gears do not slip, so the tachometer's angle gives every shaft's)."""

    values: np.ndarray
    channels: tuple[str, ...]
    locations: tuple[str, ...] | None
    sample_rate: float
    source: str
    time: np.ndarray
    pulse_times: np.ndarray | None
    pulses_per_rev: int | None
    tachometer_shaft: str | None
    speed_ratios: dict[str, float]
    first_sample: int = 0
    table: str = "record"

    @property
    def n(self) -> int:
        """Samples per channel."""
        return int(self.values.shape[-1])

    @property
    def duration(self) -> float:
        """n / sample_rate, s."""
        return self.n / self.sample_rate

    @property
    def shafts(self) -> tuple[str, ...]:
        """The case's shaft names, input first."""
        return tuple(self.speed_ratios)

    def channel(self, name: str) -> np.ndarray:
        """The samples (n,) of channel ``name``."""
        if name not in self.channels:
            raise CaseError(f"{self.table}.channel: no channel {name!r} in {self.source} (channels: "
                            f"{', '.join(self.channels)})")
        return self.values[self.channels.index(name)]

    def _ratio(self, shaft: str) -> float:
        if shaft not in self.speed_ratios:
            raise CaseError(f"{shaft!r}: not a shaft of this case (shafts: {', '.join(self.speed_ratios)})")
        return self.speed_ratios[shaft] / self.speed_ratios[self.tachometer_shaft]

    def _need_tachometer(self):
        if self.pulse_times is None:
            raise CaseError(f"{self.table}.tachometer: missing key ({self.source} has no tachometer; the shaft "
                            f"angles and the measured speed need one)")

    def shaft_speed_hz(self, shaft: str = "input") -> float:
        """The mean measured speed (Hz) of ``shaft`` over the record, from the tachometer."""
        self._need_tachometer()
        return measured_speed_hz(self.pulse_times, self.pulses_per_rev) * self._ratio(shaft)

    def angle(self, shaft: str = "input") -> np.ndarray:
        """The unwrapped angle (rad) of ``shaft`` at every sample, (n,): the tachometer's shaft angle
        (pulse k at 2πk / pulses_per_rev, monotone cubic between pulses: :func:`jgear.signals.tachometer_angle`)
        times the shaft's speed relative to the tachometer's. Angle 0 is the tachometer's first pulse."""
        self._need_tachometer()
        return tachometer_angle(self.pulse_times, self.time, self.pulses_per_rev) * self._ratio(shaft)


def measured_settings(case, table: str = "record") -> MeasuredSettings:
    """Check the keys of the case's ``[record]`` (or ``[baseline]``) table for :func:`read_measured` (no file is
    opened; cheap: run it before building a model). ``file``, ``sample_rate`` and ``channel`` are required."""
    if table not in ("record", "baseline"):
        raise ValueError(f"table: 'record' or 'baseline', got {table!r}")
    raw = getattr(case, table, None)
    if raw is None:
        raise CaseError(f"{table}: missing table [{table}]")
    keys = check_record_table(raw, table, tuple(case.shafts))
    for key, what in (("file", "the file of the measured record"), ("sample_rate", "Hz"),
                      ("channel", "the measured channel(s): a column name or a list of them")):
        if key not in raw:
            raise CaseError(f"{table}.{key}: missing key ({what})")
    name = keys.file
    suffix = _suffix(name)
    if suffix is None:
        raise CaseError(f"{table}.file: expected a {', '.join(SUFFIXES)} file, got {raw['file']!r}")
    if SUFFIXES[suffix] == "plain" and keys.columns is None:
        raise CaseError(f"{table}.columns: missing key (a {suffix} file has no header: name its columns, e.g. "
                        f"columns = [\"input_housing\", \"output_housing\", \"tachometer\"])")
    path = Path(name)
    if not path.is_absolute():
        path = Path(case.source).parent / path
    return MeasuredSettings(table, path, keys.sample_rate, keys.channels, keys.columns, keys.locations,
                            keys.sensitivity, keys.tachometer)


def _suffix(name: str) -> str | None:
    low = name.lower()
    return next((s for s in sorted(SUFFIXES, key=len, reverse=True) if low.endswith(s)), None)


def _zip_member(path: Path, where: str) -> tuple[str, str]:
    """The name and text of the one file in a zip archive (folders and macOS resource forks ignored)."""
    try:
        with zipfile.ZipFile(path) as z:
            members = [i for i in z.infolist() if not i.is_dir() and not i.filename.startswith("__MACOSX/")
                       and not Path(i.filename).name.startswith("._")]
            if len(members) != 1:
                names = ", ".join(repr(i.filename) for i in members[:5]) + (", ..." if len(members) > 5 else "")
                raise CaseError(f"{path}: the zip archive holds {len(members)} files ({names or 'none'}); "
                                f"{where}.file must name a zip of exactly one text file")
            member = members[0]
            raw = z.read(member)
    except FileNotFoundError:
        raise CaseError(f"{path}: cannot read the record file named by {where}.file (no such file)") from None
    except (zipfile.BadZipFile, zlib.error, EOFError):
        raise CaseError(f"{path}: not a valid zip file ({where}.file ends in .zip)") from None
    except OSError as e:
        raise CaseError(f"{path}: cannot read the record file ({e.strerror or e})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise CaseError(f"{path} ({member.filename}): not a text file (cannot decode it as UTF-8)") from None
    return member.filename, text


def _skip_comments(text: str) -> tuple[int, int]:
    """The offset after any leading ``#`` comment lines (and a byte-order mark) and how many lines they were."""
    begin = 1 if text.startswith("\ufeff") else 0
    lines = 0
    while text.startswith("#", begin):
        nl = text.find("\n", begin)
        begin = len(text) if nl < 0 else nl + 1
        lines += 1
    return begin, lines


def _parse(source: str, body: str, names: list[str], wanted: list[str], delimiter, first_line: int,
           counted_by: str) -> dict[str, np.ndarray]:
    """The ``wanted`` columns of ``body`` (data rows only) as float arrays; any non-numeric, NaN or infinite cell
    of them, an empty row or a row of the wrong length is an error naming the first bad row."""
    if not body.strip():
        raise CaseError(f"{source}: no data rows")
    columns = {c: names.index(c) for c in wanted}
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=delimiter, usecols=tuple(columns.values()), ndmin=2,
                          dtype=np.float64, comments=None)
    except ValueError:
        raise _first_bad_cell(source, body, columns, len(names), delimiter, first_line, counted_by) from None
    if data.shape[0] != body.strip().count("\n") + 1 or not np.all(np.isfinite(data)):
        raise _first_bad_cell(source, body, columns, len(names), delimiter, first_line, counted_by) from None
    return {c: np.ascontiguousarray(data[:, k]) for k, c in enumerate(columns)}


def _read_columns(settings: MeasuredSettings, wanted: list[str]) -> tuple[str, dict, np.ndarray | None]:
    """(source, {column: samples}, the time column) of the record file; the time column (checked) of a file with a
    header, None for headerless columns."""
    where, path = settings.where, settings.file
    kind = SUFFIXES[_suffix(path.name)]
    if kind == "zip":
        member, text = _zip_member(path, where)
        source = f"{path} ({member})"
        kind = "header" if member.lower().endswith(".csv") else "plain"
        if kind == "plain" and settings.columns is None:
            raise CaseError(f"{where}.columns: missing key ({member} in {path.name} has no header: name its "
                            f"columns)")
    else:
        text, source = _open_text(path, where), str(path)
    if kind == "header":
        names, start = _header(source, text)
        if settings.columns is not None and tuple(names[1:]) != settings.columns:
            raise CaseError(f"{where}.columns: {', '.join(settings.columns)} differ from the header of {source} "
                            f"(time, {', '.join(names[1:])}); omit {where}.columns for a file with a header")
        for c in wanted:
            if c not in names[1:]:
                key = (f"{where}.tachometer.column" if settings.tachometer is not None
                       and c == settings.tachometer.column else f"{where}.channel")
                raise CaseError(f"{source}: no column {c!r} ({key}); the file's columns after time: "
                                f"{', '.join(names[1:]) or 'none'}")
        first_line = text.count("\n", 0, start) + 1
        cols = _parse(source, text[start:], names, ["time", *wanted], ",", first_line, "the header")
        t = cols.pop("time")
        if t.size >= 2:
            _check_time(source, t, settings.sample_rate, where)
        return source, cols, t
    begin, comment_lines = _skip_comments(text)
    body = text[begin:]
    first = next((line for line in body.splitlines() if line.strip()), "")
    delimiter = "," if "," in first else None
    ncol = len(first.split(delimiter) if delimiter else first.split())
    names = list(settings.columns)
    if first and ncol != len(names):
        raise CaseError(f"{source}: {'too few' if ncol < len(names) else 'too many'} columns: the first data row "
                        f"has {ncol}, {where}.columns names {len(names)} ({', '.join(names)})")
    cols = _parse(source, body, names, wanted, delimiter, comment_lines + 1, f"{where}.columns names")
    return source, cols, None


def read_measured(case, table: str = "record", min_revolutions: float = 0.0) -> MeasuredRecord:
    """Read and check the measured record of ``case``'s ``[record]`` (or ``[baseline]``) table, as it comes.

    Files: ``.csv`` / ``.csv.gz`` with the header ``time,<column>[,...]`` (the time column checked as by
    :func:`read_record`), or ``.txt`` / ``.dat`` without a header, whitespace- or comma-separated columns named by
    ``columns`` (leading ``#`` lines skipped), or a ``.zip`` holding exactly one such file (a ``.csv`` member is
    read with its header). A relative ``file`` is relative to the case file's folder; names may contain spaces.

    Every ``channel`` is divided by ``sensitivity`` (V per m/s²) when given. With ``tachometer``, its column's pulses
    are detected and checked (:func:`jgear.signals.detect_pulses`, :func:`jgear.signals.check_pulses`: missing or
    extra pulses name the sample), the mean speed of its shaft is checked against the nominal one
    (``operating.input_speed_rpm`` / ``pinion_speed_rpm`` times the shaft's speed ratio; more than 10 % off is an
    error naming the key, the nominal and the measured speed), and the record is **cropped to the span of the
    pulses** (see :class:`MeasuredRecord`). ``min_revolutions`` > 0: the record must hold at least that many
    input-shaft revolutions (at the measured speed, else the nominal one).

    Raises :class:`~jgear.errors.CaseError` with one line naming the key or the file (and the first bad row).
    """
    s = measured_settings(case, table)
    where = s.where
    tach = s.tachometer
    wanted = [*s.channels, *([tach.column] if tach is not None else [])]
    source, cols, _ = _read_columns(s, wanted)
    fs = s.sample_rate
    values = np.stack([cols[c] for c in s.channels])
    if s.sensitivity is not None:
        values = values / s.sensitivity
    ratios = dict(zip(case.shafts, case.speed_ratios))
    pulses, first = None, 0
    if tach is not None:
        ratio = ratios[tach.shaft]
        nominal = nominal_input_speed_hz(case) * ratio
        try:
            pulses = detect_pulses(cols[tach.column], fs)
            check_pulses(pulses, fs, tach.pulses_per_rev)
        except JGearError as e:
            raise CaseError(f"{source}: {where}.tachometer (column {tach.column!r}): "
                            f"{str(e).removeprefix('tachometer: ')}") from None
        # The nominal speed is the record's: a [baseline] may be at another operating point (its tachometer says
        # at which), so only the record is checked against it.
        try:
            measured = measured_speed_hz(pulses, tach.pulses_per_rev)
            if table == "record":
                measured = check_speed(pulses, tach.pulses_per_rev, nominal, case.speed_key, ratio=ratio,
                            what=f"the tachometer of {source} ({where}.tachometer, on the {tach.shaft} shaft)")
        except JGearError as e:
            raise CaseError(str(e)) from None
        first = int(math.ceil(pulses[0] * fs - 1e-9))
        last = int(math.floor(pulses[-1] * fs + 1e-9))
        values = values[:, first:last + 1]
        pulses = pulses - first / fs
    n = values.shape[-1]
    if n < 2:
        raise CaseError(f"{source}: {n} sample(s){' between the first and last tachometer pulse' if tach else ''}; "
                        f"a record needs at least two")
    if min_revolutions > 0:
        f_in = (measured / ratios[tach.shaft]) if tach is not None else nominal_input_speed_hz(case)
        revs = n / fs * f_in
        if revs < min_revolutions:
            raise CaseError(f"{source}: the record holds {n / fs:.4g} s = {revs:.3g} input-shaft revolutions at "
                            f"{f_in * 60:.6g} rpm; at least {min_revolutions:g} are needed")
    values = np.ascontiguousarray(values)
    time = np.arange(n) / fs
    for a in (values, time, pulses):
        if a is not None:
            a.setflags(write=False)
    return MeasuredRecord(values, s.channels, s.locations, fs, source, time, pulses,
                          None if tach is None else tach.pulses_per_rev, None if tach is None else tach.shaft,
                          ratios, first, where)
