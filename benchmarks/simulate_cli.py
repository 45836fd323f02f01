"""``jgear simulate`` on the built-in example, 1 s at 51.2 kHz, timed as a user runs it: a fresh process each time.

* cold: ``--no-compile-cache`` and an empty ``JGEAR_CACHE_DIR`` (every program traced and compiled by XLA);
* cold, cache on: an empty ``JGEAR_CACHE_DIR`` with the cache on (compiled as cold, and every program written);
* warm: JAX's persistent compilation cache in the folder the last of those filled.

Prints one table (min, median and max wall time of each, and the user + system CPU time of the fastest run) and the
load average of the machine before and after (``os.getloadavg``: the timings of a shared machine are noisy; compare
minima taken at similar loads). The record of each run is written to a temporary folder and removed.

Run:  python benchmarks/simulate_cli.py [--runs N] [--duration S] [--case CASE.toml] [-- extra jgear options]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def example_case() -> str:
    out = subprocess.run([sys.executable, "-c", "from jgear.case import example_case_path; print(example_case_path())"],
                         check=True, capture_output=True, text=True)
    return out.stdout.strip()


def run_once(case: str, duration: float, out: Path, cache: Path, cold: bool, extra: list[str]) -> tuple[float, float]:
    """(wall s, user + system CPU s) of one ``jgear simulate`` in a fresh Python process."""
    env = dict(os.environ, JGEAR_CACHE_DIR=str(cache))
    cmd = [sys.executable, "-m", "jgear.cli", "simulate", case, "--duration", repr(duration), "--out", str(out),
           "--quiet", *(["--no-compile-cache"] if cold else []), *extra]
    before = os.times()
    t = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = os.times()
    if proc.returncode != 0:
        raise SystemExit(f"jgear simulate failed ({proc.returncode}):\n{proc.stderr}")
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="timed runs of each (default 3)")
    ap.add_argument("--duration", type=float, default=1.0, help="record length, s (default 1)")
    ap.add_argument("--case", default=None, help="case file (default: the built-in example)")
    ap.add_argument("extra", nargs="*", help="more jgear simulate options (after --)")
    args = ap.parse_args()
    case = args.case or example_case()
    load0 = os.getloadavg()
    rows = {}
    with tempfile.TemporaryDirectory(prefix="jgear-bench-") as tmp:
        tmp = Path(tmp)
        out = tmp / "record.csv"
        for mode in ("cold", "cold, cache on", "warm"):
            times = []
            for i in range(args.runs):
                if mode == "warm":  # the folder the last cold run with the cache on filled
                    cache = tmp / "filled" / str(args.runs - 1)
                else:  # a new, empty folder each time
                    cache = tmp / ("cold" if mode == "cold" else "filled") / str(i)
                times.append(run_once(case, args.duration, out, cache, cold=mode == "cold", extra=args.extra))
            rows[mode] = times
    load1 = os.getloadavg()
    print(f"jgear simulate {Path(case).name} --duration {args.duration:g} ({args.runs} runs each, {os.cpu_count()} "
          f"CPUs; load average {load0[0]:.2f} before, {load1[0]:.2f} after)")
    print(f"{'':15} {'min s':>8} {'median s':>9} {'max s':>8} {'CPU s (min run)':>16}")
    for mode, times in rows.items():
        walls = [w for w, _ in times]
        best = min(times)
        print(f"{mode:15} {min(walls):8.2f} {statistics.median(walls):9.2f} {max(walls):8.2f} {best[1]:16.2f}")


if __name__ == "__main__":
    main()
