"""Hidden-effect benchmark of ``jgear diagnose``.

Draws records from the independent truth of ``tests/discovery_truth.py`` (its own stiffness discretisation, RK4
integrator, anti-alias chain, perturbed nuisances, 20–35 dB noise), one hidden cause each, runs the diagnosis without
the answer and prints, per case, the truth, the diagnosis, the parameter error and the time split, then the score.

    python benchmarks/discovery.py --per-cause 3 --seed0 1000 [--duration 1.0] [--causes tooth_crack,none]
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


def run_case(cause: str, seed: int, duration: float, directory: Path, verbose: bool = False) -> dict:
    import jax

    from jgear.case import build_mesh, build_model, load_case
    from jgear.discovery import diagnose
    from jgear.discovery._record import read_record

    t0 = time.perf_counter()
    path, truth = truth_model.write_hidden_case(directory, cause, seed, duration=duration)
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
        err = abs(rep["parameters"][key] / truth["parameters"][key] - 1.0)
    return {"cause": cause, "seed": seed, "truth": truth, "report": rep, "correct": ok_cause, "located": ok_where,
            "error": err, "generate_s": t_gen}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-cause", type=int, default=3)
    ap.add_argument("--seed0", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--causes", default=",".join(truth_model.CAUSES))
    ap.add_argument("--verbose", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for cause in args.causes.split(","):
            for i in range(args.per_cause):
                seed = args.seed0 + i
                r = run_case(cause, seed, args.duration, Path(tmp) / f"{cause}_{seed}", args.verbose)
                rows.append(r)
                rep, tr, t = r["report"], r["truth"], r["report"]["timing"]
                print(f"{cause:18s} seed {seed}: truth {tr['member'] or '-'}/{tr['tooth']} {tr['parameters']} -> "
                      f"{rep['cause']} {rep['member'] or '-'}/{rep['tooth']} {rep['parameters']} "
                      f"gain {rep['gain']:.3f} "
                      f"err {r['error'] if r['error'] is None else round(r['error'], 3)} "
                      f"| cal {t['calibration']:.0f} s "
                      f"rank {t['ranking']:.0f} s fit {t['fitting']:.0f} s total {t['total']:.0f} s", flush=True)
    n = len(rows)
    correct = sum(r["correct"] for r in rows)
    located = sum(r["located"] for r in rows if r["truth"]["member"] is not None)
    with_member = sum(r["truth"]["member"] is not None for r in rows)
    errs = [r["error"] for r in rows if r["error"] is not None]
    named_gain = [r["report"]["gain"] for r in rows if r["report"]["cause"] != "none"]
    print(f"\ncorrect cause {correct}/{n} ({100 * correct / n:.0f} %); member and tooth {located}/{with_member}; "
          f"median parameter error {100 * np.median(errs) if errs else float('nan'):.1f} %; "
          f"every named cause with positive held-out gain: {all(g > 0 for g in named_gain)}")
    totals = [r["report"]["timing"]["total"] for r in rows]
    print(f"diagnosis time: median {np.median(totals):.0f} s, max {np.max(totals):.0f} s (first includes compilation)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
