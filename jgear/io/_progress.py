"""Progress lines for long work: one line per stage on stderr with the elapsed time.

Library code reports with :func:`stage`; it prints only inside a :func:`progress` block (the command line opens one
unless ``--quiet``), so the library stays silent when used from Python."""

from __future__ import annotations

import contextlib
import contextvars
import sys
import time
from typing import TextIO

_SINK: contextvars.ContextVar[tuple[TextIO, float] | None] = contextvars.ContextVar("jgear_progress", default=None)


@contextlib.contextmanager
def progress(enabled: bool = True, stream: TextIO | None = None):
    """Print the :func:`stage` lines reported inside this block to ``stream`` (default stderr)."""
    token = _SINK.set((stream or sys.stderr, time.perf_counter()) if enabled else None)
    try:
        yield
    finally:
        _SINK.reset(token)


def stage(message: str) -> None:
    """Report the start or end of a stage of long work: ``jgear: [  12.3 s] message``."""
    sink = _SINK.get()
    if sink is not None:
        stream, t0 = sink
        print(f"jgear: [{time.perf_counter() - t0:7.1f} s] {message}", file=stream, flush=True)
