"""The train diagnosis (``jgear.discovery._train_search.diagnose_train``) on records of a two-stage spur train
(32/96 then 48/80; shafts input, idler at 1/3, output at 1/5 of the input speed) from an independent generator
(tests/train_truth.py: numpy only, sharing no code with the diagnosis path).

Every record: 2 housing channels, 2 s at 66,666.67 Hz, input speed ~35 Hz with a ±1 % sinusoidal fluctuation
(angle integrated exactly, starting at a non-zero input angle), the same rig (mesh waveforms of 8 harmonics, the
healthy run-outs of every gear at shaft orders 1–3, the housing's transfer with four damped modes) and white sensor
noise at 20 dB SNR. The healthy baseline runs at 34.6 Hz, the records at 35.3 Hz, each with its own noise and
speed-fluctuation phase.

Faults (record only): an eccentric stage-2 pinion (60 µm, 12 % amplitude modulation); a local fault on tooth 17 of
the stage-2 pinion (48 T, idler) and on tooth 61 of the output gear (80 T): −30 % excitation over a 1.6-pitch
window plus a 50 µs impulse (peak 1.5× the mesh's first harmonic) that rings the housing's modes. Tooth indices
count from the shaft's angle at the record's first sample (input angle / 3 or / 5 there), as the diagnosis's TSA
grid starts there.
"""

from __future__ import annotations

import numpy as np
import pytest
import train_truth as tt

from jgear.discovery._train_lines import GearSpec
from jgear.discovery._train_search import diagnose_train
from jgear.errors import JGearError

DURATION = 2.0
CHANNELS = 2
SNR_DB = 20.0
BASE_HZ, RECORD_HZ = 34.6, 35.3
LOCAL = {"tooth_crack", "tooth_chip", "tooth_pitting", "tooth_breakage"}
ECCENTRICITY = tt.Eccentricity(gear=2, e=60e-6, am=0.12, psi=0.8)
LOCAL_FAULTS = {"stage2_pinion": tt.LocalFault(gear=2, tooth=17), "output_gear": tt.LocalFault(gear=3, tooth=61)}
LOCAL_CASES = sorted(LOCAL_FAULTS)

_RIG = tt.make_rig(rig_seed=7, channels=CHANNELS)
_EPS = {1: tt.contact_ratio(32, 96), 2: tt.contact_ratio(48, 80)}
GEARS = [GearSpec(stage, member, z, shaft, tt.base_radius(z), _EPS[stage]) for stage, member, z, shaft in tt.GEARS]
_CACHE: dict = {}


def _cached(key, make):
    if key not in _CACHE:
        _CACHE[key] = make()
    return _CACHE[key]


def baseline():
    return _cached("baseline", lambda: tt.synthesise(_RIG, DURATION, BASE_HZ, seed=1, snr_db=SNR_DB))


def record(name: str, faults=(), seed: int = 2, duration: float = DURATION):
    return _cached(("record", name), lambda: tt.synthesise(_RIG, duration, RECORD_HZ, seed=seed, faults=faults,
                                                            snr_db=SNR_DB))


def diagnosis(name: str, faults=(), seed: int = 2):
    return _cached(("report", name),
                   lambda: diagnose_train(GEARS, tt.RATIOS, record(name, faults, seed), baseline()).report)


def _summary(report) -> str:
    def one(d):
        return (f"{d['cause']} stage {d['stage']} {d['member']} {d['teeth']} T on {d['shaft']} tooth {d['tooth']} "
                f"gain {d['gain']:.4f} folds {[round(x, 4) for x in d.get('fold_gains', [])]} "
                f"{ {k: float(f'{v:.4g}') for k, v in d['parameters'].items()} }")

    lines = [f"cause {report['cause']} stage {report['stage']} {report['member']} {report['teeth']} T "
             f"tooth {report['tooth']} gain {report['gain']:.4f} threshold {report['threshold']}"]
    lines += ["finding: " + one(d) for d in report["findings"]]
    lines += ["candidate: " + one(d) for d in report["candidates"][:6]]
    return "\n".join(lines)


def _tooth_error(found, true, teeth) -> int:
    d = (found - true) % teeth
    return min(d, teeth - d)


def test_generator_angle_is_the_integrated_speed():
    """The generator's own sanity: θ_in is the exact integral of 2π·f(1 + 1 % sin), starting at 1.234 rad."""
    t = np.linspace(0.0, 2.0, 20001)
    theta = tt.input_angle(t, 35.0, 0.01, 0.3, 1.234)
    mid = 0.5 * (t[1:] + t[:-1])
    rate = np.diff(theta) / np.diff(t)
    np.testing.assert_allclose(rate, 2 * np.pi * 35.0 * (1 + 0.01 * np.sin(2 * np.pi * 0.6 * mid + 0.3)), rtol=1e-7)
    assert theta[0] == 1.234


def test_healthy_record_names_nothing():
    """A healthy record (other noise, 2 % faster) against the healthy baseline of the same rig: no finding."""
    report = diagnosis("healthy")
    assert report["cause"] == "none", _summary(report)
    assert report["findings"] == [], _summary(report)


def test_eccentric_stage2_pinion_is_named():
    report = diagnosis("eccentricity", [ECCENTRICITY], seed=3)
    assert report["findings"], _summary(report)
    top = report["findings"][0]
    assert (top["cause"], top["stage"], top["member"], top["teeth"], top["shaft"]) == (
        "gear_eccentricity", 2, "pinion", 48, "idler"), _summary(report)
    assert report["gain"] > 0, _summary(report)
    for d in report["findings"]:
        assert min(d["fold_gains"]) > 0, _summary(report)


def test_eccentric_stage2_pinion_only():
    """No other gear is named for a record whose only fault is the eccentric pinion."""
    report = diagnosis("eccentricity", [ECCENTRICITY], seed=3)
    named = [(d["stage"], d["member"]) for d in report["findings"]]
    assert set(named) <= {(2, "pinion")}, _summary(report)


def test_eccentricity_size():
    """The reported eccentricity (r_b·(|v₁| + |v₋₁|)/Z) within a factor 2 of the 60 µm injected (the healthy
    run-out of that gear adds up to ±12 µm)."""
    report = diagnosis("eccentricity", [ECCENTRICITY], seed=3)
    assert report["cause"] == "gear_eccentricity", _summary(report)
    e = report["parameters"]["amplitude"]
    assert 30e-6 < e < 120e-6, _summary(report)


# Known miss (docs/real_data.md): an impulsive fault of the output gear repeats with the input shaft (one output
# revolution is five input ones), so the input pinion's candidates see it too; with the real-rig threshold the
# output gear's own lines (gain ~0.027) are not enough and nothing is named.
_OUTPUT_GEAR_MISS = pytest.mark.xfail(strict=True, reason="an output-gear impulse leaks into the input shaft's TSA; "
                                      "the output gear's own lines stay below the threshold")


@pytest.mark.slow
@pytest.mark.parametrize("name", [pytest.param(n, marks=_OUTPUT_GEAR_MISS) if n == "output_gear" else n
                                  for n in LOCAL_CASES])
def test_local_fault_is_named(name):
    fault = LOCAL_FAULTS[name]
    stage, member, teeth, shaft = tt.GEARS[fault.gear]
    report = diagnosis(name, [fault], seed=4 + fault.gear)
    assert report["findings"], _summary(report)
    top = report["findings"][0]
    assert top["cause"] in LOCAL, _summary(report)
    assert (top["stage"], top["member"], top["teeth"], top["shaft"]) == (stage, member, teeth, shaft), \
        _summary(report)
    assert _tooth_error(top["tooth"], fault.tooth, teeth) <= 1, _summary(report)
    assert report["gain"] > 0, _summary(report)
    for d in report["findings"]:
        assert min(d["fold_gains"]) > 0, _summary(report)


@pytest.mark.slow
@pytest.mark.parametrize("name", LOCAL_CASES)
def test_local_fault_only(name):
    """No other gear is named for a record whose only fault is that tooth."""
    fault = LOCAL_FAULTS[name]
    stage, member, _, _ = tt.GEARS[fault.gear]
    report = diagnosis(name, [fault], seed=4 + fault.gear)
    named = [(d["stage"], d["member"]) for d in report["findings"]]
    assert set(named) <= {(stage, member)}, _summary(report)


def test_record_with_nan_is_an_error():
    values, fs, angle = record("healthy")
    bad = values.copy()
    bad[1, bad.shape[1] // 3] = np.nan
    with pytest.raises(JGearError, match="NaN"):
        report = diagnose_train(GEARS, tt.RATIOS, (bad, fs, angle), baseline()).report
        pytest.fail("no error; the report: " + _summary(report))


def test_record_shorter_than_three_revolutions_of_the_slowest_shaft():
    """0.35 s at 35.3 Hz: 2.47 revolutions of the output shaft (12 of the input). The shafts are given slowest
    first (their order is free) so that the error comes before any TSA of the faster shafts is computed."""
    short = tt.synthesise(_RIG, 0.35, RECORD_HZ, seed=9, snr_db=SNR_DB)
    assert np.floor((short[2][-1] - short[2][0]) / (2 * np.pi) * tt.RATIOS["output"]) == 2
    ratios = dict(sorted(tt.RATIOS.items(), key=lambda kv: kv[1]))
    with pytest.raises(JGearError, match="revolution"):
        diagnose_train(GEARS, ratios, short, baseline())


def test_an_event_of_a_slower_shaft_seen_on_a_faster_one_is_given_to_the_slower_gear():
    """Output tooth 61 of 80 engages where input tooth 26 of 32 does (61·5/80 = 3.8125 input revolutions): the
    input pinion's candidate there is the repetition of the output gear's event when the output gear explains its
    own lines in both folds; an output candidate elsewhere, or one that fails a fold, changes nothing."""
    import numpy as np

    from jgear.discovery._modulation import local_damage_modulations
    from jgear.discovery._train_search import _Candidate, _prefer_slower_shaft

    crack = local_damage_modulations(1.7)[0]

    def cand(gear, tooth, gain, folds):
        return _Candidate(gear, crack, {"tooth": tooth}, np.zeros(1), np.zeros((2, 1, 1)), gain, folds)

    fast = cand(0, 26, 0.07, (0.04, 0.03))
    for slow, expected in ((cand(3, 61, 0.03, (0.015, 0.015)), 3), (cand(3, 40, 0.03, (0.015, 0.015)), 0),
                           (cand(3, 61, 0.03, (0.03, -0.001)), 0)):
        chosen = _prefer_slower_shaft(fast, {(0, crack.cause): fast, (3, crack.cause): slow}, GEARS, tt.RATIOS)
        assert chosen.gear == expected
        if expected == 3:
            assert chosen.evidence_gain == fast.gain
