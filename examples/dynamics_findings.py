"""The qualitative dynamic findings of the papers behind the models (docs/references.md), simulated and shown.

1. *Cylindrical Gears with Faults*: a root crack gives periodic impulses once per pinion revolution and sidebands
   n·f_m ± k·f_pinion.
2. *Pitted Helical Gears*: pitting modulates the mesh more mildly than a crack (smaller sidebands).
3. The profile-error papers: a profile error raises the mesh harmonics (on every tooth) and adds sidebands (on one
   tooth).
4. The profile-error papers: a two-stage train vibrates more at its output than one stage with the same error.
5. Lees, Friswell & Litak 2011: the boiler-feed-pump drive: combination frequencies with the parametric terms on,
   none with them off.

Each prints the measure it rests on and writes a figure. Run:
python examples/dynamics_findings.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import equinox as eqx
import jax
import numpy as np

import jgear
from jgear.dynamics import (
    AdaptiveStepping,
    BendingTorsionPair,
    FourierGearError,
    MeshInterface,
    boiler_feed_pump,
    simulate,
    two_inertia_pair,
    two_stage_train,
)
from jgear.faults import ProfileError, RectangularPit, RootCrack
from jgear.stiffness import MeshStiffness, tabulate

FS = 51200.0
SPEED = 1500 * 2 * math.pi / 60
F_P = SPEED / (2 * math.pi)
LOAD_TORQUE = 20.0


def pair_23_84():
    return jgear.GearPair((23, 84), 2e-3, math.radians(20.0), 0.02, bore_radius=(0.008, 0.030))


def six_dof(pair, faults=()):
    load = LOAD_TORQUE / float(pair.base_radius[0])
    mesh = MeshStiffness(pair, faults=faults, load=load)
    return BendingTorsionPair(MeshInterface(tabulate(mesh), 84 / 23), (0.22, 1.9), (4.86e-5, 3.51e-3),
                              pair.base_radius, 1e8, 1e3, load, SPEED, 0.05, 0.0, 23)


def spectrum(x, fs=FS):
    x = np.asarray(x) - np.mean(x)
    return np.fft.rfftfreq(x.size, 1 / fs), np.abs(np.fft.rfft(x)) * 2 / x.size


def levels(dte, fs=FS, harmonics=3, orders=2):
    """(largest mesh harmonic n·f_m, largest sideband n·f_m ± k·f_p, k ≤ orders) of a record of whole revolutions."""
    f, x = spectrum(dte, fs)
    at = lambda fr: x[np.argmin(np.abs(f - fr))]
    fm = 23 * F_P
    mesh = max(at(n * fm) for n in range(1, harmonics + 1))
    side = max(at(n * fm + s * k * F_P) for n in range(1, harmonics + 1) for k in range(1, orders + 1) for s in (-1, 1))
    return mesh, side


def residual_kurtosis(dte, per_rev):
    """Kurtosis of the DTE minus its tooth-periodic part: impulses give values well above 3."""
    x = np.asarray(dte)
    per_tooth = per_rev // 23
    m = x[: (x.size // per_tooth) * per_tooth].reshape(-1, per_tooth)
    r = (m - m.mean(0)).ravel()
    return float(np.mean(r**4) / np.mean(r**2) ** 2)


def fault_cases(revolutions=4, transient=0.02):
    """DTE records of the 6-DOF pair: healthy, cracked, pitted, profile error on one tooth and on every tooth."""
    pair = pair_23_84()
    cases = {
        "healthy": (),
        "crack 2 mm": (RootCrack("pinion", 0, 2e-3),),
        "pit 3x1 mm": (RectangularPit("pinion", 0, 3e-3, 1e-3, 5e-3, 2e-4, 0.01),),
        "profile error, one tooth": (ProfileError("pinion", 5e-6, "tip", tooth=0),),
        "profile error, every tooth": (ProfileError("pinion", 5e-6, "tip"),),
    }
    duration = revolutions / F_P
    run = eqx.filter_jit(lambda m: simulate(m, duration, FS, transient=transient, channels=("dte",)))
    return {name: np.asarray(run(six_dof(pair, f)).channels["dte"]) for name, f in cases.items()}


def fault_findings(records):
    per_rev = int(round(FS / F_P))
    rows = {name: (*levels(x), residual_kurtosis(x, per_rev)) for name, x in records.items()}
    h, c, p = rows["healthy"], rows["crack 2 mm"], rows["pit 3x1 mm"]
    one, every = rows["profile error, one tooth"], rows["profile error, every tooth"]
    checks = {
        "crack: sidebands > 10x healthy": c[1] > 10 * h[1],
        "crack: impulses (residual kurtosis > 4)": c[2] > 4.0,
        "pitting milder than the crack (sidebands between healthy and crack)": h[1] < p[1] < c[1],
        "profile error on every tooth: larger mesh harmonics": every[0] > 1.05 * h[0],
        "profile error on one tooth: sidebands > 10x healthy": one[1] > 10 * h[1],
    }
    return rows, checks


def two_stage_finding(revolutions=2):
    pair = pair_23_84()
    rb = np.asarray(pair.base_radius)
    inertia = (4.86e-5, 3.51e-3)
    mesh = MeshInterface(tabulate(MeshStiffness(pair)), 84 / 23, 0.0, (FourierGearError("pinion", (23,), (2e-6,)),))
    single = two_inertia_pair(mesh, inertia, rb, LOAD_TORQUE, SPEED, 23, 0.05)
    double = two_stage_train((mesh, mesh), inertia + inertia, (rb, rb), (23, 23), LOAD_TORQUE, SPEED, 2e5, 1.0, 0.05)
    run = eqx.filter_jit(lambda m: simulate(m, revolutions / F_P, FS, transient=0.02))
    a, b = run(single).channels, run(double).channels
    out = {"single stage, gear": np.asarray(a["inertia1_angular_acceleration"]),
           "two stages, output gear": np.asarray(b["inertia3_angular_acceleration"])}
    ratio = float(np.std(out["two stages, output gear"]) / np.std(out["single stage, gear"]))
    return out, ratio


def boiler_feed_pump_finding(rtol_steps=400_000):
    fs, hunt = 45 * 128.0, 113 / 45.0  # the response repeats every 113 turns of gear 2: every line on a bin
    run = eqx.filter_jit(lambda m: simulate(m, hunt, fs, 1.0, AdaptiveStepping(max_steps=rtol_steps)))
    out = {}
    for parametric in (True, False):
        r = run(boiler_feed_pump("constraint", parametric)).channels
        out[parametric] = (np.asarray(r["shaft1_twist"]), np.asarray(r["shaft1_twist_rate"]))
    return out, fs


def main(quick: bool, out: Path):
    from jgear.plotting import _plt

    plt = _plt()
    out.mkdir(parents=True, exist_ok=True)
    print(f"jgear {jgear.__version__}, jax {jax.__version__}")

    records = fault_cases(revolutions=2 if quick else 4)
    rows, checks = fault_findings(records)
    print(f"\n{'6-DOF 23/84, 1500 rpm, 20 N m':30s} {'mesh harmonic (µm)':>19s} {'sideband (µm)':>14s} "
          f"{'kurtosis':>9s}")
    for name, (m, s, k) in rows.items():
        print(f"{name:30s} {m * 1e6:19.4f} {s * 1e6:14.5f} {k:9.2f}")
    fig, axes = plt.subplots(2, 1, figsize=(11, 7))
    t = np.arange(next(iter(records.values())).size) / FS
    for name, x in records.items():
        axes[0].plot(t * 1e3, x * 1e6, lw=0.7, label=name)
        f, s = spectrum(x)
        axes[1].semilogy(f, np.maximum(s, 1e-14) * 1e6, lw=0.7, label=name)
    axes[0].set(xlabel="time (ms)", ylabel="DTE (µm)",
                title="Faults in the 6-DOF response (impulse once per revolution)")
    axes[1].set(xlim=(0, 3.5 * 23 * F_P), ylim=(1e-5, None), xlabel="frequency (Hz)", ylabel="amplitude (µm)",
                title="Spectra: mesh harmonics and sidebands at ± f_pinion")
    axes[0].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out / "faults_response.png", dpi=110)
    plt.close(fig)

    acc, ratio = two_stage_finding()
    checks["two-stage output vibrates more than one stage (>1.2x)"] = ratio > 1.2
    print(f"\ntwo-stage / single-stage RMS angular acceleration at the output: {ratio:.2f}")
    fig, ax = plt.subplots(figsize=(10, 4))
    for name, x in acc.items():
        ax.plot(np.arange(x.size) / FS * 1e3, x, lw=0.7, label=name)
    ax.set(xlabel="time (ms)", ylabel="angular acceleration (rad/s²)", title="Same 2 µm mesh error: one vs two stages")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "two_stage.png", dpi=110)
    plt.close(fig)

    if not quick:
        twist, fs = boiler_feed_pump_finding()
        f2, f3 = 45.0, 45.0 * 57 / 113
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5))
        a1.plot(twist[True][0] * 1e5, twist[True][1], lw=0.3)
        a1.set(xlabel="q₂ − q₁ (1e-5 rad)", ylabel="d(q₂ − q₁)/dt (rad/s)", title="Lees et al. Fig. 3: phase portrait")
        for parametric, style in ((True, "-"), (False, "--")):
            f, s = spectrum(twist[parametric][0], fs)
            a2.semilogy(f, np.maximum(s, 1e-14), style, lw=0.7, label=f"parametric {'on' if parametric else 'off'}")
        a2.set(xlim=(0, 300), ylim=(1e-13, None), xlabel="frequency (Hz)", ylabel="amplitude (rad)",
               title="Lees et al. Figs. 5/6: low-frequency twist spectrum")
        a2.legend()
        fig.tight_layout()
        fig.savefig(out / "boiler_feed_pump.png", dpi=110)
        plt.close(fig)
        line = lambda p, fr: spectrum(twist[p][0], fs)[1][int(round(fr * 113 / 45))]
        on, off = line(True, f2 + f3), line(False, f2 + f3)
        print(f"\nboiler-feed pump: line at f2 + f3 = {f2 + f3:.2f} Hz: {on:.3e} rad with the parametric terms, "
              f"{off:.3e} without")
        checks["boiler-feed pump: combination frequency with parametric terms only"] = on > 1e4 * off

    print()
    for name, ok in checks.items():
        print(f"{'holds' if ok else 'FAILS'}: {name}")
    print(f"figures in {out}/")
    return checks


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter records, no boiler-feed-pump run")
    ap.add_argument("--out", default="dynamics_findings", type=Path)
    args = ap.parse_args()
    main(args.quick, args.out)
