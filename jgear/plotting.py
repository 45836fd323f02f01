"""Figures (matplotlib, imported only when a figure is made)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._members import MEMBERS


def pyplot():
    """matplotlib's pyplot on the non-interactive Agg backend (imported only when a figure is made)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_mesh_stiffness(theta_deg, k, pairs, path: str | Path, title: str = "", mean: float | None = None) -> None:
    """Mesh stiffness over one pinion revolution (top) and pairs in contact (bottom)."""
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    a1.plot(theta_deg, np.asarray(k) / 1e8, lw=1.0)
    if mean is not None:
        a1.axhline(mean / 1e8, color="k", ls="--", lw=0.8, label=f"mean {mean:.4g} N/m")
        a1.legend(loc="lower right")
    a1.set_ylabel("mesh stiffness (1e8 N/m)")
    a1.set_title(title)
    a2.step(theta_deg, pairs, where="post", lw=1.0)
    a2.set_ylabel("pairs")
    a2.set_xlabel("pinion angle (deg)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_demo(result: dict, path: str | Path) -> None:
    """The demo figure: TVMS over two mesh periods, the compliance components along the path, the tooth profiles."""
    plt = pyplot()
    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    th, k = result["theta_deg"], result["k"]
    ax[0, 0].plot(th, k / 1e8, lw=1.0, label="healthy")
    if "k_crack" in result:
        ax[0, 0].plot(th, result["k_crack"] / 1e8, lw=0.8, color="C3", label="1.5 mm root crack, pinion tooth 0")
    ax[0, 0].axhline(result["mean"] / 1e8, color="k", ls="--", lw=0.8, label="energy method, mean")
    ax[0, 0].axhline(result["iso"] / 1e8, color="r", ls=":", lw=1.0, label="ISO 6336-1 c_γα·b")
    ax[0, 0].set(xlabel="pinion angle (deg)", ylabel="k (1e8 N/m)", title="Mesh stiffness, one pinion revolution")
    ax[0, 0].legend(loc="lower right")
    n = result["period_samples"] * 3
    ax[0, 1].plot(th[:n], k[:n] / 1e8, lw=1.2)
    if "k_crack" in result:
        ax[0, 1].plot(th[:n], result["k_crack"][:n] / 1e8, lw=1.0, color="C3")
    ax[0, 1].set(xlabel="pinion angle (deg)", ylabel="k (1e8 N/m)", title="Three mesh periods")
    loc = result["local_deg"]
    for name, v in result["components"].items():
        ax[1, 0].semilogy(loc, v, label=name)
    ax[1, 0].set(xlabel="pinion angle from pitch point (deg)", ylabel="compliance (m/N)",
                 title="Components along the path of contact")
    ax[1, 0].legend(fontsize=7, ncol=2)
    for (x, y), name, colour in zip(result["profiles"], MEMBERS, ("C0", "C1")):
        for side in (1.0, -1.0):
            ax[1, 1].plot(side * y * 1e3, (x - x[0]) * 1e3, color=colour, label=name if side > 0 else None)
    ax[1, 1].set(xlabel="mm", ylabel="mm from root circle", title="Tooth profiles (involute + trochoid fillet)")
    ax[1, 1].set_aspect("equal")
    ax[1, 1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def whole_revolutions(n: int, fs: float, fp: float) -> tuple[int, int]:
    """(revolutions, samples): the largest whole number of pinion revolutions (``fp`` Hz) in ``n`` samples at ``fs``
    and the samples they span (to the nearest sample); (0, n) for a record shorter than one revolution."""
    revs = int(np.floor(n * fp / fs + 1e-9))
    if revs < 1:
        return 0, n
    return revs, min(n, int(round(revs * fs / fp)))


def plot_response(responses: dict, fs: float, fm: float, fp: float, path: str | Path) -> None:
    """DTE over the first two pinion revolutions and its amplitude spectrum over the largest whole number of pinion
    revolutions (no window: the shaft and mesh lines fall on bins) for each case, with the mesh harmonics n·f_m
    (dashed) and the first sidebands n·f_m ± f_pinion (dotted) marked. A record shorter than one revolution is
    transformed whole (the title says so)."""
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(11, 7))
    spans = set()
    for name, (t, dte) in responses.items():
        t, dte = np.asarray(t), np.asarray(dte)
        keep = t - t[0] < 2.0 / fp
        a1.plot((t[keep] - t[0]) * 1e3, dte[keep] * 1e6, lw=0.8, label=name)
        revs, n = whole_revolutions(dte.size, fs, fp)
        spans.add(revs)
        x = dte[:n] - dte[:n].mean()
        spec = np.abs(np.fft.rfft(x)) * 2 / x.size
        f = np.fft.rfftfreq(x.size, 1 / fs)
        a2.semilogy(f, np.maximum(spec, 1e-14) * 1e6, lw=0.8, label=name)
    for n in range(1, 5):
        a2.axvline(n * fm, color="k", ls="--", lw=0.6)
        for s in (-1, 1):
            a2.axvline(n * fm + s * fp, color="grey", ls=":", lw=0.6)
    a1.set(xlabel="time from the first sample (ms)", ylabel="DTE (µm)", title="Dynamic transmission error")
    span = ("the whole record (shorter than one pinion revolution)" if spans == {0} else
            f"{'/'.join(str(r) for r in sorted(spans))} whole pinion revolution{'s' if spans != {1} else ''}")
    a2.set(xlim=(0, 4.5 * fm), ylim=(1e-6, None), xlabel="frequency (Hz)", ylabel="amplitude (µm)",
           title=f"Spectrum of {span}: mesh harmonics (dashed) and ±f_pinion sidebands (dotted)")
    a1.legend(loc="upper right")
    a2.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
