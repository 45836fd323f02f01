"""Diagnosis of a gear train against a healthy baseline record: every cause for every gear, found one after another.

1. Each shaft's TSA lines of the record and the baseline (:mod:`._train_lines`); the healthy model predicts no
   change of the sidebands beyond the baseline's (scaled by the calibrated transfer) and the noise.
2. Every candidate — each cause of :mod:`._modulation` on each gear, each discrete hypothesis (the tooth) — is
   fitted by weighted least squares to one half of the record and scored on the other (two-fold): the misfit
   ``Σ |X − prediction|² / variance`` over all shafts' lines. Its gain is the relative reduction of that held-out
   misfit. The modulation is the same on every channel and harmonic, so a candidate can only win by explaining a
   change that is coherent across sensors and harmonics, in both halves.
3. The best candidate whose gain is at least :data:`MIN_GAIN` and positive in both folds is a finding; its
   prediction is subtracted and the search looks again at what is left, until nothing significant remains
   (at most ``max_findings``). Lines still far above the healthy prediction are reported as unexplained, with their
   shaft and order, not forced onto a cause.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import JGearError
from ._modulation import BREAKAGE_DEPTH, AbstractModulation, EccentricityModulation, local_damage_modulations
from ._train_lines import GearSpec, ShaftLines, shaft_lines

# The smallest held-out gain (of the total misfit) that is a finding, with a baseline at the same speed: above the
# null distribution of healthy-against-healthy comparisons of a real rig (PHM09: each healthy or faulty record's
# second half against its first and back, 12 comparisons, best candidate's gain 0.003-0.057; docs/real_data.md).
MIN_GAIN = 0.06
# A baseline at another operating point (the mean input speeds differ by more than OTHER_SPEED) cannot predict the
# healthy rig's own sidebands as well: they move with the transfer path's resonances and with the load, which one power
# ratio per shaft and channel does not represent. Healthy-against-healthy comparisons across operating points of a
# real rig leave held-out gains of up to ~0.11 for the best candidate; a finding then needs MIN_GAIN_OTHER_SPEED.
MIN_GAIN_OTHER_SPEED = 0.15
OTHER_SPEED = 0.05
# ... or whose mesh carriers are this much stronger or weaker (median over shafts and channels, dB): the carriers'
# level is the mesh force (the load) through the transfer at that speed; a 2x amplitude change is another operating
# point even at the same speed (the shared PHM09 records: ≤ 2.9 dB at the same operating point, ~10 dB across).
OTHER_LEVEL_DB = 6.0
UNEXPLAINED_DB = 10.0  # a line this far above the healthy prediction in both halves is reported as unexplained


@dataclasses.dataclass(frozen=True)
class TrainSettings:
    sidebands: int = 6  # shaft orders on each side of every mesh harmonic
    flat_fraction: float = 0.3  # compare up to this fraction of the sample rate
    max_findings: int = 3
    min_gain: float = MIN_GAIN


def _fit(a: np.ndarray, y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Complex weighted least squares: coefficients (P,) minimising Σ w |y − aᵀc|² (a: (P, N), y, w: (N,))."""
    sw = np.sqrt(w)
    c, *_ = np.linalg.lstsq((a * sw).T, y * sw, rcond=None)
    return c


@dataclasses.dataclass
class _Candidate:
    gear: int
    modulation: AbstractModulation
    hypothesis: dict
    coefficients: np.ndarray  # fitted on the whole record (for the parameters)
    prediction: np.ndarray  # (2, C, n) held-out prediction of each half's family lines
    gain: float
    fold_gains: tuple[float, float]
    evidence_gain: float | None = None  # where the change was seen on a faster shaft (its candidate's gain)


def _evaluate(lines: ShaftLines, residual: np.ndarray, gear: int, spec: GearSpec, mod: AbstractModulation,
              hypothesis: dict, total: float) -> _Candidate:
    fam = lines.families[gear]
    basis = mod.basis(fam, spec.teeth, hypothesis)  # (P, n)
    carriers = lines.carriers[gear]  # (2, C, M)
    var = lines.variance[:, fam.position]  # (C, n)
    design = [carriers[h][:, fam.harmonic - 1][None] * basis[:, None, :] for h in (0, 1)]  # (P, C, n)
    data = [residual[h][:, fam.position] for h in (0, 1)]
    pred = np.zeros((2,) + var.shape, complex)
    folds = []
    for h in (0, 1):
        o = 1 - h
        c = _fit(design[o].reshape(basis.shape[0], -1), data[o].ravel(), (1 / var).ravel())
        pred[h] = np.tensordot(c, design[h], axes=1)
        before = (np.abs(data[h]) ** 2 / var).sum()
        after = (np.abs(data[h] - pred[h]) ** 2 / var).sum()
        folds.append((before - after) / total)
    # the parameters: from the whole record, on the gear's own harmonics where it has any (a harmonic shared with
    # another gear's mesh carries both carriers, and the modulation multiplies only one of them)
    use = fam.own if fam.own is not None and fam.own.any() else np.ones(fam.order.size, bool)
    both = np.concatenate([d[:, :, use].reshape(basis.shape[0], -1) for d in design], axis=1)
    coef = _fit(both, np.concatenate([d[:, use].ravel() for d in data]), np.tile((1 / var[:, use]).ravel(), 2))
    return _Candidate(gear, mod, hypothesis, coef, pred, float(sum(folds)), (float(folds[0]), float(folds[1])))


def _exclusive_gain(lines: ShaftLines, residual: np.ndarray, c: _Candidate, others: set, total: float) -> tuple:
    """The held-out gain of candidate ``c`` on its family's lines that no gear in ``others`` produces, per fold."""
    fam = lines.families[c.gear]
    own = ~np.isin(fam.position, np.concatenate([lines.families[o].position for o in others]))
    var = lines.variance[:, fam.position][:, own]
    out = []
    for h in (0, 1):
        d = residual[h][:, fam.position][:, own]
        p = c.prediction[h][:, own]
        out.append(float(((np.abs(d) ** 2 - np.abs(d - p) ** 2) / var).sum() / total))
    return tuple(out)


def _prefer_superset(best: _Candidate, per_gear: dict, shafts: dict, residual: dict, gears, total: float):
    """When every line of the best candidate's gear is also a line of another gear on the same shaft (a 96-tooth
    and a 48-tooth gear on one shaft: every harmonic of the first is an even harmonic of the second), its evidence
    cannot tell the two apart; the other gear's same cause is preferred if it also explains the lines only it
    produces (positive held-out gain there in both folds)."""
    spec = gears[best.gear]
    sl = shafts[spec.shaft]
    mine = set(sl.families[best.gear].position.tolist())
    for (i, cause), c in per_gear.items():
        if i == best.gear or cause != best.modulation.cause or gears[i].shaft != spec.shaft:
            continue
        if mine <= set(sl.families[i].position.tolist()) and min(
                _exclusive_gain(sl, residual[spec.shaft], c, {best.gear}, total)) > 0:
            return c
    return best


def _prefer_slower_shaft(best: _Candidate, per_gear: dict, gears, ratios: dict) -> _Candidate:
    """A once-per-revolution event of a slower shaft's gear repeats at one angle of every faster shaft (one output
    revolution is five input ones), so a faster gear's local-damage candidate can fit it. If a gear of a slower
    shaft has the same cause at the tooth whose engagement falls on the faster candidate's (within half a pitch of
    the faster gear) and explains its own shaft's lines in both folds, the event is the slower gear's: a fault of
    the faster gear would repeat on the slower shaft only at orders it shares with the faster one, which its lines
    leave out."""
    tooth = best.hypothesis.get("tooth")
    if tooth is None:
        return best
    fast = gears[best.gear]
    r_fast = ratios[fast.shaft]
    angle = 2 * np.pi * tooth / fast.teeth
    for (i, cause), c in per_gear.items():
        slow = gears[i]
        if cause != best.modulation.cause or not ratios[slow.shaft] < r_fast * (1 - 1e-9):
            continue
        mapped = (2 * np.pi * c.hypothesis["tooth"] / slow.teeth * r_fast / ratios[slow.shaft]) % (2 * np.pi)
        off = abs((mapped - angle + np.pi) % (2 * np.pi) - np.pi)
        if off < np.pi / fast.teeth and min(c.fold_gains) > 0:
            return dataclasses.replace(c, evidence_gain=best.gain)
    return best


def _misfit(lines: ShaftLines, residual: np.ndarray) -> float:
    return float((np.abs(residual) ** 2 / lines.variance[None]).sum())


def _describe(c: _Candidate, spec: GearSpec) -> dict:
    params = c.modulation.parameters(c.coefficients, spec.teeth, spec.base_radius, c.hypothesis)
    cause = c.modulation.cause
    if cause == "tooth_crack" and params.get("depth", 0.0) > BREAKAGE_DEPTH:
        cause = "tooth_breakage"
    return {"cause": cause, "stage": spec.stage, "member": spec.member, "teeth": spec.teeth, "shaft": spec.shaft,
            "tooth": c.hypothesis.get("tooth"), "parameters": params, "gain": c.gain,
            "fold_gains": list(c.fold_gains),
            **({"seen_on_faster_shaft_gain": c.evidence_gain} if c.evidence_gain is not None else {})}


@dataclasses.dataclass(frozen=True)
class TrainDiagnosis:
    """:func:`diagnose_train`'s result: ``report`` (the JSON report's keys), ``shafts`` ({shaft: ShaftLines}, the
    calibrated lines) and ``residual`` ({shaft: (2, C, L) complex}, each half's lines minus what the findings
    explain)."""

    report: dict
    shafts: dict
    residual: dict


def diagnose_train(gears: list[GearSpec], ratios: dict[str, float], record, baseline,
                   settings: TrainSettings = TrainSettings(), progress=None) -> "TrainDiagnosis":
    """The diagnosis of ``record`` against the healthy ``baseline``, each a (values (C, n) m/s², sample_rate Hz,
    input-shaft angle (n,) rad) triplet of the same channels: its report (design.md's train contract) and, for the
    figures, the shafts' lines and what the findings leave of them."""
    say = progress or (lambda msg: None)
    for name, (values, fs, angle) in (("record", record), ("baseline", baseline)):
        if not (np.all(np.isfinite(values)) and np.all(np.isfinite(angle))):
            bad = np.flatnonzero(~np.isfinite(np.atleast_2d(values)).all(axis=0) | ~np.isfinite(angle))
            raise JGearError(f"{name}: NaN or infinite value at sample {int(bad[0])}")
        if not (np.isfinite(fs) and fs > 0):
            raise JGearError(f"{name}: the sample rate must be finite and > 0, got {fs!r}")
    indexed = list(enumerate(gears))
    shafts = {}
    for shaft in ratios:
        on = [(i, g) for i, g in indexed if g.shaft == shaft]
        if on:
            shafts[shaft] = shaft_lines(shaft, ratios, on, record, baseline, settings.sidebands,
                                        settings.flat_fraction, gears)
    say(f"order-tracked {len(shafts)} shafts; calibrated the transfer on the baseline")
    residual = {s: sl.halves.copy() for s, sl in shafts.items()}
    rec_speed, base_speed = next(iter(shafts.values())).speeds
    level_db = float(np.median(np.abs(10 * np.log10(np.concatenate([sl.gain for sl in shafts.values()])))))
    other_speed = abs(rec_speed / base_speed - 1) > OTHER_SPEED or level_db > OTHER_LEVEL_DB
    threshold = max(settings.min_gain, MIN_GAIN_OTHER_SPEED if other_speed else 0.0)
    total = sum(_misfit(sl, residual[s]) for s, sl in shafts.items())
    findings, table, taken = [], [], set()
    misfit_now = total
    for round_ in range(settings.max_findings):
        best = None
        per_gear = {}
        for i, g in indexed:
            sl = shafts[g.shaft]
            for mod in (EccentricityModulation(), *local_damage_modulations(g.contact_ratio)):
                if (i, mod.cause) in taken:
                    continue
                for hyp in mod.hypotheses(g.teeth):
                    c = _evaluate(sl, residual[g.shaft], i, g, mod, hyp, total)
                    key = (i, mod.cause)
                    if key not in per_gear or c.gain > per_gear[key].gain:
                        per_gear[key] = c
        for c in per_gear.values():
            if best is None or c.gain > best.gain:
                best = c
        if best is not None:
            best = _prefer_superset(best, per_gear, shafts, residual, gears, total)
            best = _prefer_slower_shaft(best, per_gear, gears, ratios)
        if round_ == 0:
            table = sorted((_describe(c, gears[c.gear]) for c in per_gear.values()), key=lambda d: -d["gain"])
        evidence = 0.0 if best is None else max(best.gain, best.evidence_gain or 0.0)
        if best is None or evidence < threshold or min(best.fold_gains) <= 0:
            break
        spec = gears[best.gear]
        sl = shafts[spec.shaft]
        before = misfit_now
        residual[spec.shaft][:, :, sl.families[best.gear].position] -= best.prediction
        misfit_now = sum(_misfit(s, residual[k]) for k, s in shafts.items())
        d = _describe(best, spec)
        d.update(significant=True, misfit_baseline=before, misfit_extended=misfit_now)
        findings.append(d)
        taken.add((best.gear, best.modulation.cause))
        say(f"finding {len(findings)}: {d['cause']} stage {d['stage']} {d['member']} ({d['teeth']} T) "
            f"gain {d['gain']:.3f}")
    unexplained = []
    for s, sl in shafts.items():
        excess = np.abs(residual[s]) ** 2 / (sl.variance[None] * 10 ** (UNEXPLAINED_DB / 10))
        hit = np.all(excess > 1, axis=0).any(axis=0)
        for j in np.flatnonzero(hit):
            db = 10 * np.log10(np.min(np.abs(residual[s][:, :, j]) ** 2 / sl.variance[None, :, j]))
            unexplained.append({"shaft": s, "order": int(sl.orders[j]), "excess_db": float(db)})
    unexplained.sort(key=lambda u: -u["excess_db"])
    top = findings[0] if findings else {"cause": "none", "stage": None, "member": None, "teeth": None,
                                        "shaft": None, "tooth": None, "parameters": {}, "gain": 0.0}
    report = {k: top.get(k) for k in ("cause", "stage", "member", "teeth", "shaft", "tooth", "parameters", "gain")}
    report.update(misfit_baseline=total, misfit_extended=misfit_now, findings=findings, candidates=table[:12],
                  unexplained=unexplained[:20],
                  calibration={s: {"transfer_power_ratio": sl.gain.tolist(), "orders_compared": int(sl.orders.size),
                                   "shaft_speed_hz": list(sl.speeds)} for s, sl in shafts.items()},
                  threshold={"min_gain": threshold, "baseline_at_other_operating_point": bool(other_speed),
                             "speed_ratio": rec_speed / base_speed, "carrier_level_db": level_db})
    return TrainDiagnosis(report, shafts, residual)
