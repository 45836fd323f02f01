"""Sanity of the hidden-effect truth generator (tests/discovery_truth.py): convergence, the acquisition chain,
agreement with jgear's own 6-DOF model on a healthy pair, visibility of every cause, noise and reproducibility."""

from __future__ import annotations

import dataclasses
import math

import discovery_truth as dt
import numpy as np
import pytest

DURATION = 0.1  # s: 5.5 pinion revolutions at 3300 rpm, 126.5 mesh periods, 5120 samples at 51.2 kHz
FS = 51200.0
N = int(round(DURATION * FS))
CHANNEL = "pinion_y_acceleration"
# per cause: a seed and the least relative RMS change against "none" (same nuisances, no noise) it must show
SEED = 0  # one seed for every cause: the same nuisances, one "none" record
VISIBLE = {"tooth_crack": 0.05, "tooth_pitting": 0.03, "gear_eccentricity": 0.3, "profile_error": 0.3,
           "support_stiffness": 0.05}


def rel(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2)))


def harmonic_amplitudes(x, fm, harmonics=10):
    """Amplitudes at k·f_m, k = 1 … harmonics: Hann-windowed DFT at the exact frequencies (the record need not hold
    whole mesh periods; the neighbouring harmonics lie 126 bins away)."""
    t = np.arange(x.size) / FS
    w = np.hanning(x.size)
    k = np.arange(1, harmonics + 1)[:, None]
    return 2.0 * np.abs(np.exp(-2j * np.pi * k * fm * t) @ (w * x)) / w.sum()


@pytest.fixture(scope="module")
def runs():
    """Internal runs of truths (cached) and their clean records (generate(..., noise=False) from the same run)."""
    cache = {}

    def internal(truth, **kw):
        key = (repr(truth), repr(sorted(kw.items())))
        if key not in cache:
            cache[key] = dt.simulate_internal(truth, DURATION, FS, **kw)
        return cache[key]

    def record(truth, **kw):
        _, out, start = internal(truth, **kw)
        return truth["nuisance"]["gain"] * dt.acquire(out["acceleration"][:, 0], start, N)

    record.internal = internal
    return record


def test_chain_is_flat_and_rejects_aliases():
    f = np.linspace(0.0, 0.4, 2001)
    assert np.max(np.abs(dt.chain_response(dt.OVERSAMPLE, f) - 1.0)) < 1e-3
    stop = np.linspace(0.5, dt.OVERSAMPLE / 2.0, 20001)
    assert 20 * np.log10(np.max(dt.chain_response(dt.OVERSAMPLE, stop))) < -60.0


def soft_truth():
    """Healthy with the lightest allowed mesh damping (ξ = 0.03), the other nuisances nominal."""
    truth = dt.nominal_truth()
    truth["nuisance"]["damping_ratio"] = dt.RANGES["damping_ratio"][0]
    return truth


def test_rk4_step_converged(runs):
    """Halving the RK4 step (R = 8 → 16 with the same chain: the R = 16 interval means averaged in pairs are the
    R = 8 interval means) changes a healthy record by < 0.5 % (measured 0.03 % over 0.025 s at ξ = 0.03; 0.05 %
    over 0.2 s with separate runs at R = 8 and 16)."""
    truth = soft_truth()
    _, out8, start = runs.internal(truth)
    steps = out8["acceleration"].shape[0]
    _, out16, start16 = dt.simulate_internal(truth, DURATION, FS, oversample=16, n_steps=steps)
    assert start16 == 2 * start
    acc = out16["acceleration"][:, 0]
    pairs = acc[: acc.size // 2 * 2].reshape(-1, 2).mean(1)
    n = (pairs.size - start - dt.anti_alias_filter(dt.OVERSAMPLE).size // 2) // dt.OVERSAMPLE
    assert n > 0.02 * FS  # the R = 16 run covers 0.025 s past the transient
    assert rel(dt.acquire(pairs, start, n), runs(truth)[:n]) < 5e-3


def test_agrees_with_jgear_at_the_mesh_harmonics(runs):
    """Healthy, nominal nuisances: the amplitudes of mesh harmonics 1–10 agree with jgear.dynamics.simulate of
    jgear.cli.build_model at the same operating point within 0.5 % (measured: ≤ 0.18 % on all ten, 2.7–682 m/s²)."""
    import equinox as eqx

    from jgear.case import build_mesh, build_model, example_case_path, load_case
    from jgear.dynamics import simulate

    case = dataclasses.replace(load_case(example_case_path()), operating=dict(dt.OPERATING))
    model = build_model(case, *build_mesh(case))
    response = eqx.filter_jit(lambda m: simulate(m, 0.2, FS, 0.05, channels=(CHANNEL,)))(model)
    theirs = np.asarray(response.channels[CHANNEL])
    # jgear samples ÿ without an anti-alias filter; its aliases fall on multiples of 5 Hz, off the mesh harmonics, so
    # a rectangular window over the 0.2 s (253 mesh periods, bins of 5 Hz) keeps them out of the harmonic bins
    fm = dt.OPERATING["pinion_speed_rpm"] / 60.0 * 23
    bins = [int(round(k * fm * 0.2)) for k in range(1, 11)]
    b = 2.0 * np.abs(np.fft.rfft(theirs))[bins] / theirs.size
    a = harmonic_amplitudes(runs(dt.nominal_truth()), fm)
    assert np.all(np.abs(a - b) <= 5e-3 * b), (a, b)


def test_every_cause_is_visible(runs):
    for cause, least in VISIBLE.items():
        truth = dt.draw_truth(cause, SEED)
        change = rel(runs(truth), runs(dt.with_cause(truth)))
        assert change > least, (cause, truth, change)


def test_backlash_needs_separation(runs):
    """Without tooth separation a dead zone only shifts the static deflection: the record is unchanged. The healthy
    mesh force at the operating point stays above 10 % of F_m even at ξ = 0.03, so the brief's backlash is
    invisible; the centre-distance variant (BACKLASH_MODEL = "centre_distance") shows."""
    truth = dt.draw_truth("backlash", SEED)
    none = runs(dt.with_cause(truth))
    assert rel(runs(truth, backlash_model="dead_zone"), none) < 1e-6
    assert rel(runs(truth, backlash_model="centre_distance"), none) > 0.3
    _, out, start = runs.internal(soft_truth())
    ratio = out["force"][start:].min() / (dt.OPERATING["pinion_torque"] / dt._design().rb[0])
    assert 0.05 < ratio < 0.3


def test_hidden_case_noise_and_seed(tmp_path, runs):
    from jgear.case import load_case

    path, truth = dt.write_hidden_case(tmp_path, "tooth_crack", SEED, duration=DURATION, sample_rate=FS)
    assert truth == dt.draw_truth("tooth_crack", SEED) and truth != dt.draw_truth("tooth_crack", SEED + 1)
    case = load_case(path)
    text = path.read_text().lower()
    assert case.faults == [] and case.operating == dt.OPERATING
    assert case.pair_table == dt._design().case.pair_table and case.support == dt._design().case.support
    assert case.record == {"file": "record.csv", "sample_rate": FS, "channel": CHANNEL}
    assert "crack" not in text and "tooth" not in text and "fault" not in text
    csv = tmp_path / "record.csv"
    assert csv.read_text().splitlines()[0] == f"time,{CHANNEL}"
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert table.shape == (N, 2)
    np.testing.assert_allclose(table[:, 0], np.arange(N) / FS, rtol=1e-9)
    clean = runs(truth)  # a second run of the same truth: the record is reproduced from the seed
    np.testing.assert_allclose(table[:, 1], clean + dt.sensor_noise(truth, clean, CHANNEL), rtol=1e-9, atol=1e-9)
    snr = 20 * np.log10(np.sqrt(np.mean(clean**2) / np.mean((table[:, 1] - clean) ** 2)))
    assert abs(snr - truth["nuisance"]["snr_db"]) < 0.5


def test_draws_lie_in_their_ranges():
    d = dt._design()
    for seed in range(40):
        for cause in dt.CAUSES:
            t = dt.draw_truth(cause, seed)
            assert set(t) == {"cause", "member", "tooth", "parameters", "nuisance", "seed"}
            for key in ("damping_ratio", "stiffness_scale", "gain", "snr_db"):
                lo, hi = dt.RANGES[key]
                assert lo <= t["nuisance"][key] <= hi
            p = t["parameters"]
            assert (t["member"] is None) == (cause in ("none", "support_stiffness", "backlash"))
            assert (t["tooth"] is None) == (cause not in ("tooth_crack", "tooth_pitting"))
            if t["tooth"] is not None:
                assert 0 <= t["tooth"] < d.z[dt.MEMBERS.index(t["member"])]
            if cause == "tooth_crack":
                assert 0.8e-3 <= p["depth"] <= 2.5e-3 and p["angle"] == pytest.approx(math.radians(45))
            if cause == "tooth_pitting":
                assert 6e-3 <= p["size"] <= 16e-3 and p["position"] == dt.pitch_point_height(t["member"])
            if cause == "gear_eccentricity":
                assert 10e-6 <= p["amplitude"] <= 40e-6 and 0 <= p["phase"] < 2 * np.pi
            if cause == "profile_error":
                assert 4e-6 <= p["amplitude"] <= 15e-6 and p["shape"] == "tip"
            if cause == "support_stiffness":
                assert 0.35 <= p["scale"] <= 0.6 or 1.7 <= p["scale"] <= 3.0
                assert 0.5 <= p["damping_scale"] <= 2.0
            if cause == "backlash":
                assert 5e-6 <= p["clearance"] <= 40e-6
    assert {dt.draw_truth("tooth_crack", s)["member"] for s in range(40)} == {"pinion", "gear"}
    assert {dt.draw_truth("support_stiffness", s)["parameters"]["scale"] > 1 for s in range(40)} == {False, True}


def test_wide_draws_add_the_operating_point_and_leave_the_rest():
    """The wider set: the same cause, parameters and mesh nuisances as the plain draw of the seed, plus a speed in
    the band, a torque in 2–60 N m, support factors and a gain within ±30 %; the written case carries the speed and
    torque and the nominal supports."""
    for seed in range(20):
        for cause in dt.CAUSES:
            plain, wide = dt.draw_truth(cause, seed), dt.draw_truth(cause, seed, band="low")
            assert {k: wide[k] for k in plain if k != "nuisance"} == {k: plain[k] for k in plain if k != "nuisance"}
            for key in ("damping_ratio", "stiffness_scale", "snr_db"):
                assert wide["nuisance"][key] == plain["nuisance"][key]
            assert 900 <= wide["operating"]["pinion_speed_rpm"] <= 1500
            assert 2 <= wide["operating"]["pinion_torque"] <= 60
            assert 0.7 <= wide["nuisance"]["gain"] <= 1.3
            assert 0.85 <= wide["nuisance"]["support_stiffness_factor"] <= 1.15
            assert 0.7 <= wide["nuisance"]["support_damping_factor"] <= 1.4
    speeds = [dt.draw_truth("none", s, wide=True)["operating"]["pinion_speed_rpm"] for s in range(60)]
    assert 900 <= min(speeds) < 1300 and 2900 < max(speeds) <= 3300
    with pytest.raises(ValueError, match="band"):
        dt.draw_truth("none", 0, band="fast")
