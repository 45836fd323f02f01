"""Hidden-effect benchmark of ``jgear diagnose``.

Draws records from the independent truth of ``tests/discovery_truth.py`` (its own stiffness discretisation, RK4
integrator, anti-alias chain, perturbed nuisances, 20–35 dB noise), one hidden cause each, runs the diagnosis without
the answer and prints, per case, the truth, the diagnosis, the parameter error and the time split, then the score.

    python benchmarks/discovery.py --per-cause 3 --seed0 1000 [--duration 1.0] [--causes tooth_crack,none]
    python benchmarks/discovery.py --bands low,mid,high --per-cause 3 --seed0 6000   # the wider set, by speed band

With ``--bands`` the truths are the wider set (``draw_truth(..., band=...)``: speed in the band, torque 2–60 N m,
supports and gain perturbed) and the table is per band: the first diagnosis of each band's process is the cold one
(it compiles; the persistent compilation cache is off), the others are warm. Each band runs in a fresh process.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import discovery_truth as truth_model

MAIN_PARAMETER = {"tooth_crack": "depth", "tooth_pitting": "size", "gear_eccentricity": "amplitude",
                  "profile_error": "amplitude", "support_stiffness": "scale", "backlash": "clearance"}


def run_case(cause: str, seed: int, duration: float, directory: Path, verbose: bool = False,
             band: str | None = None) -> dict:
    import jax

    from jgear.case import build_mesh, build_model, load_case
    from jgear.discovery import diagnose
    from jgear.discovery._record import read_record

    t0 = time.perf_counter()
    path, truth = truth_model.write_hidden_case(directory, cause, seed, duration=duration, band=band)
    t_gen = time.perf_counter() - t0
    case = load_case(path)
    mesh, faults = build_mesh(case)
    model = build_model(case, mesh, faults)
    known = jax.eval_shape(model.channels, jax.numpy.zeros(1), jax.numpy.zeros((1, model.initial_state().size)))
    record = read_record(case, known)
    d = diagnose(case, record, progress=print if verbose else None)
    rep = d.report
    ok_cause = rep["cause"] == truth["cause"]
    ok_where = ok_cause and (truth["member"] is None or rep["member"] == truth["member"]) and (
        truth["tooth"] is None or rep["tooth"] == truth["tooth"])
    err = None
    key = MAIN_PARAMETER.get(truth["cause"])
    if ok_cause and key is not None:
        true = truth["parameters"][key]
        if truth["cause"] == "support_stiffness":  # the wider set's supports are off the case's values as well
            true *= truth["nuisance"].get("support_stiffness_factor", 1.0)
        err = abs(rep["parameters"][key] / true - 1.0)
    return {"cause": cause, "seed": seed, "truth": truth, "report": rep, "correct": ok_cause, "located": ok_where,
            "error": err, "generate_s": t_gen, "diagnose_s": time.perf_counter() - t0 - t_gen}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-cause", type=int, default=3)
    ap.add_argument("--seed0", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--causes", default=",".join(truth_model.CAUSES))
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--bands", default=None, help="comma-separated speed bands of the wider set (low, mid, high)")
    ap.add_argument("--band", default=None, help=argparse.SUPPRESS)  # one band, in this process (--bands' workers)
    ap.add_argument("--json", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.bands:
        return _bands(args)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for cause in args.causes.split(","):
            for i in range(args.per_cause):
                seed = args.seed0 + i
                r = run_case(cause, seed, args.duration, Path(tmp) / f"{cause}_{seed}", args.verbose, args.band)
                rows.append(r)
                rep, tr, t = r["report"], r["truth"], r["report"]["timing"]
                op = truth_model.operating(tr)
                print(f"{cause:18s} seed {seed} {op['pinion_speed_rpm']:6.0f} rpm {op['pinion_torque']:4.1f} N m: "
                      f"truth {tr['member'] or '-'}/{tr['tooth']} {_short(tr['parameters'])} -> "
                      f"{rep['cause']} {rep['member'] or '-'}/{rep['tooth']} {_short(rep['parameters'])} "
                      f"err {r['error'] if r['error'] is None else round(r['error'], 3)} "
                      f"| cal {t['calibration']:.0f} s rank {t['ranking']:.0f} s fit {t['fitting']:.0f} s "
                      f"diagnosis {r['diagnose_s']:.0f} s", flush=True)
    if args.json:
        import json

        Path(args.json).write_text(json.dumps([{k: r[k] for k in ("cause", "seed", "correct", "located", "error",
                                                                   "diagnose_s")} | {"truth_rpm": truth_model.operating(
            r["truth"])["pinion_speed_rpm"], "named": r["report"]["cause"]} for r in rows]))
    _summary(rows)
    return 0


def _short(params: dict) -> str:
    return "{" + ", ".join(f"{k}: {v:.4g}" for k, v in params.items() if isinstance(v, float)) + "}"


def _summary(rows) -> None:
    n = len(rows)
    correct = sum(r["correct"] for r in rows)
    located = sum(r["located"] for r in rows if r["truth"]["member"] is not None)
    with_member = sum(r["truth"]["member"] is not None for r in rows)
    errs = [r["error"] for r in rows if r["error"] is not None]
    named_gain = [r["report"]["gain"] for r in rows if r["report"]["cause"] != "none"]
    print(f"\ncorrect cause {correct}/{n} ({100 * correct / n:.0f} %); member and tooth {located}/{with_member}; "
          f"median parameter error {100 * np.median(errs) if errs else float('nan'):.1f} %; "
          f"every named cause with positive held-out gain: {all(g > 0 for g in named_gain)}")
    totals = [r["diagnose_s"] for r in rows]
    warm = np.median(totals[1:]) if n > 1 else float("nan")
    print(f"diagnosis time: first (cold) {totals[0]:.0f} s, warm median {warm:.0f} s, max {np.max(totals):.0f} s")


def _bands(args) -> int:
    """One fresh process per band (its first diagnosis is cold), then the table by band."""
    import json
    import os
    import subprocess

    table = []
    with tempfile.TemporaryDirectory() as tmp:
        for band in args.bands.split(","):
            out = Path(tmp) / f"{band}.json"
            cmd = [sys.executable, __file__, "--band", band, "--per-cause", str(args.per_cause), "--seed0",
                   str(args.seed0), "--duration", str(args.duration), "--causes", args.causes, "--json", str(out)]
            env = dict(os.environ, JAX_ENABLE_COMPILATION_CACHE="false")
            subprocess.run(cmd + (["--verbose"] if args.verbose else []), check=True, env=env)
            table.append((band, json.loads(out.read_text())))
    print("\n| band (rpm) | cases | correct cause | member/tooth | median param. error | cold s | warm median s "
          "| warm max s |\n|---|---|---|---|---|---|---|---|")
    for band, rows in table:
        lo, hi = truth_model.SPEED_BANDS[band]
        errs = [r["error"] for r in rows if r["error"] is not None]
        t = [r["diagnose_s"] for r in rows]
        print(f"| {band} {lo:.0f}–{hi:.0f} | {len(rows)} | {sum(r['correct'] for r in rows)} "
              f"| {sum(r['located'] for r in rows)} | {100 * np.median(errs) if errs else float('nan'):.1f} % "
              f"| {t[0]:.0f} | {np.median(t[1:]) if len(t) > 1 else float('nan'):.0f} "
              f"| {max(t[1:], default=t[0]):.0f} |")
    misses = [(band, r) for band, rows in table for r in rows if not r["correct"]]
    for band, r in misses:
        print(f"miss ({band}): {r['cause']} seed {r['seed']} at {r['truth_rpm']:.0f} rpm named {r['named']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
