"""Hidden-effect cases of the discovery: records from the independent truth of tests/discovery_truth.py (its own
stiffness discretisation, RK4 solver, anti-alias chain, perturbed nuisances, 20–35 dB noise) with one cause drawn at
random from a seed; the diagnosis runs on the written case and record, without the answer, and must name the cause, its
member and tooth, and size it.

The default suite runs none of them (a diagnosis takes minutes; the demo's test diagnoses a hidden crack through
``jgear diagnose``); ``JGEAR_HIDDEN_SMOKE=1`` runs a ``none`` case (seed 7: no cause may be named);
``JGEAR_HIDDEN_PER_CAUSE=3`` runs three per cause from seed 5000 on (never used while the method was built; the
acceptance set, about 25 minutes here), and
``benchmarks/discovery.py`` prints the same evaluation as a table with timings.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import discovery_truth as truth_model

PER_CAUSE = int(os.environ.get("JGEAR_HIDDEN_PER_CAUSE", "0"))
SEED0 = 5000
if PER_CAUSE:
    CASES = [(c, SEED0 + i) for c in truth_model.CAUSES for i in range(PER_CAUSE)]
else:
    # a diagnosis takes minutes: the suite's 15 minutes hold the demo's (a hidden crack through `jgear diagnose`);
    # these run with JGEAR_HIDDEN_PER_CAUSE=n (the acceptance set) or JGEAR_HIDDEN_SMOKE=1 (a "none", seed 7)
    CASES = [("none", 7)] if os.environ.get("JGEAR_HIDDEN_SMOKE") else []
MAIN = {"tooth_crack": "depth", "tooth_pitting": "size", "gear_eccentricity": "amplitude",
        "profile_error": "amplitude", "support_stiffness": "scale", "backlash": "clearance"}
RESULTS: list[dict] = []


def _diagnose(directory: Path, cause: str, seed: int, duration: float):
    import jax
    import jax.numpy as jnp

    from jgear.case import build_mesh, build_model, load_case
    from jgear.discovery import diagnose
    from jgear.discovery._record import read_record

    path, truth = truth_model.write_hidden_case(directory, cause, seed, duration=duration)
    case = load_case(path)
    model = build_model(case, *build_mesh(case))
    known = jax.eval_shape(model.channels, jnp.zeros(1), jnp.zeros((1, model.initial_state().size)))
    return diagnose(case, read_record(case, known)).report, truth


@pytest.mark.parametrize("cause,seed", CASES)
def test_hidden_effect(tmp_path, cause, seed):
    report, truth = _diagnose(tmp_path, cause, seed, duration=1.0)
    row = {"truth": truth, "report": report}
    RESULTS.append(row)
    if not PER_CAUSE:  # the suite's few cases must each be right
        assert report["cause"] == truth["cause"], (truth, report["cause"], report["candidates"][:3])
        if truth["member"] is not None:
            assert report["member"] == truth["member"]
        if truth["tooth"] is not None:
            assert report["tooth"] == truth["tooth"]
        if truth["cause"] != "none":
            key = MAIN[truth["cause"]]
            assert report["parameters"][key] == pytest.approx(truth["parameters"][key], rel=0.2)
            assert report["gain"] > 0


@pytest.mark.skipif(not PER_CAUSE, reason="the acceptance set: JGEAR_HIDDEN_PER_CAUSE=3")
def test_hidden_effect_acceptance():
    """≥ 90 % correct causes, member and tooth where they exist, median parameter error ≤ 20 %, positive held-out
    gain for every named cause, no cause named in ≥ 2 of 3 ``none`` cases."""
    rows = RESULTS
    assert len(rows) == len(CASES)
    correct = [r["report"]["cause"] == r["truth"]["cause"] for r in rows]
    assert np.mean(correct) >= 0.9
    for r, ok in zip(rows, correct):
        if ok and r["truth"]["member"] is not None:
            assert r["report"]["member"] == r["truth"]["member"]
        if ok and r["truth"]["tooth"] is not None:
            assert r["report"]["tooth"] == r["truth"]["tooth"]
    errors = [abs(r["report"]["parameters"][MAIN[r["truth"]["cause"]]]
                  / r["truth"]["parameters"][MAIN[r["truth"]["cause"]]] - 1)
              for r, ok in zip(rows, correct) if ok and r["truth"]["cause"] != "none"]
    assert np.median(errors) <= 0.2
    assert all(r["report"]["gain"] > 0 for r in rows if r["report"]["cause"] != "none")
    nones = [r for r in rows if r["truth"]["cause"] == "none"]
    assert sum(r["report"]["cause"] != "none" for r in nones) < 2
