"""Where the calibrated baseline disagrees with the record, in words a gear engineer uses, and the conclusion."""

from __future__ import annotations

import math

import numpy as np

from ._compare import SHAFTS, Features

_MIN_EXCESS = 9.0  # χ² excess of a group worth listing (3 σ for one order)


def discrepancies(features: Features, baseline: dict, gain: float, top: int = 25,
                  calibrated: bool = True) -> list[dict]:
    """The discrepancies of the baseline prediction: each with its kind, shaft, order / frequency / angle, size
    (χ² over both halves above the 2 per order that noise gives) and level (measured / model, dB).

    Kinds: ``mesh_harmonic`` (order k·z), ``sidebands`` (the family k·z ± j, j ≤ z/2, of mesh harmonic k),
    ``shaft_orders`` (below half the first mesh harmonic: once-per-revolution content, runout, unbalance) and
    ``residual_peak`` (the angle on the shaft where the TSA residual — the record less the model, mesh harmonics
    removed — peaks, with the tooth there). With ``calibrated=False`` (a calibration that failed) no level against the
    model is given: it would compare with a degenerate model."""
    out = []
    for s in SHAFTS:
        o = features.orders[s]
        z = features.teeth[s]
        f = features.shaft_hz[s]
        meas = 0.5 * (features.a[s] + features.b[s])
        model = gain * np.asarray(baseline[s])
        chi = sum(np.abs(getattr(features, h)[s] - model) ** 2 for h in "ab") / features.weight[s]
        ex = chi - 2.0
        level = lambda m, b: 20 * math.log10(max(m, 1e-300) / max(b, 1e-300))
        mesh = o % z == 0
        for i in np.flatnonzero(mesh):
            if ex[i] > _MIN_EXCESS:
                out.append({"kind": "mesh_harmonic", "shaft": s, "order": float(o[i]), "frequency_hz": float(o[i] * f),
                            "angle_deg": None, "size": float(ex[i]),
                            "level_db": level(abs(meas[i]), abs(model[i])) if calibrated else None,
                            "description": f"mesh harmonic {o[i] // z} ({o[i] * f:.0f} Hz) on the {s} TSA: measured "
                                           + (f"{level(abs(meas[i]), abs(model[i])):+.1f} dB against the model"
                                              if calibrated else "against a failed calibration (no level)")})
        k = np.rint(o / z).astype(int)
        low = (k == 0) & ~mesh
        if low.any() and ex[low].sum() > _MIN_EXCESS:
            i = np.flatnonzero(low)[np.argmax(ex[low])]
            out.append({"kind": "shaft_orders", "shaft": s, "order": float(o[i]), "frequency_hz": float(o[i] * f),
                        "angle_deg": None, "size": float(ex[low].sum()), "level_db": None,
                        "description": f"low {s} orders (below half the mesh frequency), strongest order {o[i]}"})
        for h in np.unique(k[k > 0]):
            band = (k == h) & ~mesh
            total = float(ex[band].sum())
            if total > _MIN_EXCESS * 2:
                i = np.flatnonzero(band)[np.argmax(ex[band])]
                out.append({"kind": "sidebands", "shaft": s, "order": float(h * z), "frequency_hz": float(h * z * f),
                            "angle_deg": None, "size": total, "level_db": None,
                            "description": f"{s}-order sidebands around mesh harmonic {h} ({h * z * f:.0f} Hz), "
                                           f"strongest at {h}x{z}{o[i] - h * z:+d}"})
        spr = features.spr[s]
        full = np.zeros(spr // 2 + 1, complex)
        full[o[~mesh]] = (meas - model)[~mesh]
        resid = np.fft.irfft(full * spr, n=spr)
        env = np.abs(np.fft.ifft(np.concatenate([full * 2 * spr, np.zeros(spr - full.size)])))  # analytic envelope
        peak = int(np.argmax(env))
        angle = 360.0 * peak / spr
        noise = math.sqrt(2 * float(np.sum(features.sigma2[s][~mesh])))  # rms of the residual from noise alone
        crest = float(env[peak] / max(noise * math.sqrt(2), 1e-300))
        if crest > 3.0:
            tooth = int(round(angle / (360.0 / z))) % z
            out.append({"kind": "residual_peak", "shaft": s, "order": None, "frequency_hz": None, "angle_deg": angle,
                        "size": float(crest ** 2), "level_db": 20 * math.log10(crest),
                        "tooth": tooth, "rms": float(np.sqrt(np.mean(resid ** 2))),
                        "description": f"the {s} TSA residual peaks at {angle:.1f} deg ({crest:.1f} x its noise "
                                       f"level), where {s} tooth {tooth} meshes"})
    out.sort(key=lambda d: -d["size"])
    return out[:top]


_WORDS = {
    "tooth_crack": "a root crack on {member} tooth {tooth} (depth {depth})",
    "tooth_pitting": "pitting on {member} tooth {tooth} (about {size} wide across the face)",
    "gear_eccentricity": "an eccentric {member} (runout amplitude {amplitude})",
    "profile_error": "a {shape} profile error on every {member} tooth (amplitude {amplitude})",
    "support_stiffness": "support stiffness {scale_pct} of the design value",
    "backlash": "tooth separation with a half backlash of about {clearance}",
}


def _fmt(v: float) -> str:
    if v >= 1e-3:
        return f"{v * 1e3:.2f} mm"
    return f"{v * 1e6:.1f} um"


def conclusion(report: dict) -> str:
    """One plain-language paragraph."""
    top = [d["description"] for d in report["discrepancies"][:2]]
    seen = ("The largest disagreements between the record and the calibrated model are: " + "; ".join(top) + "."
            ) if top else "The calibrated model agrees with the record within its noise."
    nu = report["nuisance"]
    cal = (f"Calibration set the mesh damping ratio to {nu['damping_ratio']:.3f}, the mesh stiffness to "
           f"{nu['stiffness_scale']:.3f} x nominal and the sensor gain to {nu['gain']:.3f}.")
    cause = report["cause"]
    failed = report.get("calibration", {}).get("reason")
    if failed:
        return (f"{seen} The calibration of the model to the record failed: {failed}. No cause is named; check the "
                f"case (design, operating point, sensor) against the record.")
    if cause == "none":
        tried = [c for c in report["candidates"] if c.get("gain") is not None]
        best = max(tried, key=lambda c: c["gain"]) if tried else None
        why = (f" The best candidate, {best['cause']}, reduced the misfit of the held-out half by only "
               f"{100 * best['gain']:.1f} %, which is not significant." if best else "")
        return f"{seen} {cal} No candidate cause explains the held-out data significantly better than the baseline{why}"
    p = report["parameters"]
    fill = {"member": report["member"], "tooth": report["tooth"]}
    for k, v in p.items():
        fill[k] = _fmt(v) if isinstance(v, float) and k not in ("scale", "damping_scale", "phase") else v
    if "scale" in p:
        fill["scale_pct"] = f"{100 * p['scale']:.0f} %"
    text = _WORDS.get(cause, cause).format_map(_Default(fill))
    return (f"{seen} {cal} The most likely cause is {text}: with it the model explains the held-out half of the "
            f"record {100 * report['gain']:.1f} % better (misfit {report['misfit_baseline']:.4g} -> "
            f"{report['misfit_extended']:.4g}).")


class _Default(dict):
    def __missing__(self, key):
        return "?"
