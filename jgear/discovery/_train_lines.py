"""The order lines a train's diagnosis compares: each shaft's TSA lines of the record and of the healthy baseline,
the sideband families of the gears on the shaft, and the healthy model's expected power of every line.

What the calibration absorbs, and why a fault cannot hide in it:

- the **transfer** from each mesh to each sensor and the **load**: one power ratio per shaft and channel, the median
  over that shaft's mesh carriers of record / baseline (a fault shows in the sidebands, which are not used);
- the **healthy rig's own sidebands** (its run-outs and tooth-to-tooth scatter): the baseline's line powers scaled
  by that ratio are the expected power of the healthy model on every sideband line, so a sideband that is as
  strong in the baseline explains nothing;
- the **noise**: the non-synchronous part left in a half-record TSA, estimated from the difference of the record's
  two halves.

The record's sidebands are never fitted by the calibration: only a cause's modulation (:mod:`._modulation`) can
explain what exceeds the baseline.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..signals._orders import ShaftAverage, order_track, samples_per_revolution, shaft_average
from ._modulation import FamilyLines


@dataclasses.dataclass(frozen=True)
class GearSpec:
    """One gear of a train as the diagnosis sees it."""

    stage: int  # 1 = input stage
    member: str  # "pinion" | "gear" of its stage
    teeth: int
    shaft: str
    base_radius: float  # m, from the case's (assumed) geometry
    contact_ratio: float


@dataclasses.dataclass(frozen=True)
class ShaftLines:
    """One shaft's compared lines: ``orders`` (n,), the record's halves (2, C, n) and their carriers, the expected
    healthy power ``variance`` (C, n) of a half-record line, and every gear's family on it."""

    shaft: str
    orders: np.ndarray
    halves: np.ndarray  # (2, C, n) complex
    carriers: dict  # gear index -> (2, C, M) complex carriers of harmonics 1..M of each half
    variance: np.ndarray  # (C, n)
    families: dict  # gear index -> FamilyLines
    record: ShaftAverage
    baseline: ShaftAverage
    gain: np.ndarray  # (C,) calibrated record/baseline power ratio
    speeds: tuple[float, float]  # mean shaft speed of the record and the baseline, Hz


def _common(order: np.ndarray, ratio: float, others: list[float]) -> np.ndarray:
    """Orders of a shaft (speed ``ratio``) that are also whole orders of another shaft."""
    bad = np.zeros(order.shape, bool)
    for r in others:  # only faster shafts: every order of this shaft is also an order of a slower one
        x = order * ratio / r
        bad |= np.abs(x - np.round(x)) < 1e-6
    return bad


def _slower_family_orders(shaft: str, ratios: dict[str, float], every: list[GearSpec], sidebands: int,
                          o_max: int) -> np.ndarray:
    """The orders of ``shaft`` at which a gear of a slower shaft has a sideband line of its own (its line's
    frequency is a whole order of this shaft): such a line is evidence about the slower shaft's gear, and a faster
    shaft's candidate must not take it (a once-per-output-revolution fault also repeats with the input)."""
    ratio = ratios[shaft]
    out = []
    for g in every:
        r = ratios[g.shaft]
        if not r < ratio * (1 - 1e-9):
            continue
        top = int(o_max * ratio / r)
        m = np.arange(1, top // g.teeth + 1)
        k = np.array([k for k in range(-sidebands, sidebands + 1) if k])
        o = (m[:, None] * g.teeth + k[None, :]).ravel().astype(float) * r / ratio
        out.append(np.round(o[np.abs(o - np.round(o)) < 1e-6]).astype(int))
    return np.unique(np.concatenate(out)) if out else np.zeros(0, int)


def shaft_lines(shaft: str, ratios: dict[str, float], gears: list[tuple[int, GearSpec]], record, baseline,
                sidebands: int, flat_fraction: float, every: list[GearSpec] | None = None) -> ShaftLines:
    """Order-track both records on ``shaft`` and build its line set. ``record``/``baseline``: (values (C, n),
    sample_rate, input angle (n,) rad); ``every``: all gears of the train (their lines on slower shafts are left
    out of this shaft's families).

    A gear's harmonic whose carrier is also another gear's carrier on this shaft (a 96-tooth and a 48-tooth gear on
    one shaft: every harmonic of the first is an even one of the second) carries both meshes, and a modulation of
    one of them does not multiply their sum: every line says whether its harmonic is the gear's own
    (``FamilyLines.own``); the cause's parameters are estimated from those where the gear has any (the 48-tooth gear's
    odd harmonics), the ranking uses all."""
    ratio = ratios[shaft]
    averages, top, speeds = [], [], []
    for values, fs, angle in (record, baseline):
        speed = (angle[-1] - angle[0]) / (2 * np.pi) * fs / (angle.size - 1) * ratio  # mean shaft speed, Hz
        spr = samples_per_revolution(fs, speed)
        speeds.append(float(speed))
        averages.append(shaft_average(order_track(values, angle * ratio, spr)))
        top.append(flat_fraction * fs / speed)  # the highest order inside the acquisition filter's flat band
    rec, base = averages
    o_max = int(min(top))
    others = [r for s, r in ratios.items() if r > ratio * (1 + 1e-9)]
    carriers_all = sorted({m * g.teeth for _, g in gears for m in range(1, o_max // g.teeth + 1)})
    slower = _slower_family_orders(shaft, ratios, every or [g for _, g in gears], sidebands, o_max)
    families_raw = {}
    for i, g in gears:
        m = np.arange(1, (o_max - sidebands) // g.teeth + 1)
        others_carriers = {m_ * h.teeth for j, h in gears if j != i for m_ in range(1, o_max // h.teeth + 1)}
        own = ~np.isin(m * g.teeth, list(others_carriers))
        k = np.array([k for k in range(-sidebands, sidebands + 1) if k])
        mm, kk = np.repeat(m, k.size), np.tile(k, m.size)
        order = mm * g.teeth + kk
        keep = ~_common(order.astype(float), ratio, others) & ~np.isin(order, carriers_all) & (order > 0)
        keep &= ~np.isin(order, slower)
        families_raw[i] = (mm[keep], kk[keep], order[keep], m.size, np.repeat(own, k.size)[keep])
    orders = np.unique(np.concatenate([f[2] for f in families_raw.values()]))
    position = {o: j for j, o in enumerate(orders)}
    families = {i: FamilyLines(mm, kk, oo, np.array([position[o] for o in oo], int), own)
                for i, (mm, kk, oo, _, own) in families_raw.items()}
    halves = np.stack([h[:, orders] for h in rec.halves])
    carriers = {i: np.stack([h[:, np.arange(1, n + 1) * dict(gears)[i].teeth] for h in rec.halves])
                for i, (_, _, _, n, _) in families_raw.items()}
    car = np.asarray(carriers_all)
    gain = np.median(np.abs(rec.lines[:, car]) ** 2 / np.maximum(np.abs(base.lines[:, car]) ** 2, 1e-300), axis=1)
    noise = np.median(np.abs(halves[0] - halves[1]) ** 2, axis=1) / (2 * np.log(2))
    variance = gain[:, None] * np.abs(base.lines[:, orders]) ** 2 + noise[:, None]
    return ShaftLines(shaft, orders, halves, carriers, variance, families, rec, base, gain, tuple(speeds))
