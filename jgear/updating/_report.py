"""The ``jgear update`` report: Markdown with PNG figures next to it, written only when everything is ready.

It compares the measured FRFs with the support model's before (the case's values) and after (identified), lists
the parameters with their 95 % intervals, and shows the gear model before and after: its natural frequencies and
the amplitude spectrum of a simulated acceleration (:func:`jgear.dynamics.simulate`).
"""

from __future__ import annotations

import numpy as np

from ..errors import JGearError
from ..plotting import pyplot
from ._fit import FitResult
from ._measured import _INDEX, MeasuredFRF
from ._support_frf import SupportParams, support_frf


def response_spectra(models: dict, duration: float, sample_rate: float, transient: float, channel: str) -> dict:
    """{label: (f Hz, amplitude, RMS)} of ``channel`` simulated for each model (one compilation for all)."""
    import equinox as eqx

    from ..dynamics import simulate
    from ..signals import amplitude_spectrum

    run = eqx.filter_jit(lambda m: simulate(m, duration, sample_rate, transient, channels=(channel,)))
    out = {}
    for label, model in models.items():
        try:
            x = np.asarray(run(model).channels[channel])
        except Exception as e:  # diffrax raises on solver failure
            raise JGearError(f"the simulation of the {label} model failed ({str(e).splitlines()[0]})") from None
        if not np.all(np.isfinite(x)):
            raise JGearError(f"the simulation of the {label} model gave non-finite values")
        f, a = amplitude_spectrum(x, sample_rate)
        out[label] = (np.asarray(f), np.asarray(a), float(np.sqrt(np.mean((x - x.mean()) ** 2))))
    return out


def damped_frequencies(models: dict) -> dict:
    """{label: damped natural frequencies (Hz, ascending)} of each model linearised at its mean mesh stiffness
    (:func:`jgear.dynamics.natural_frequencies`, rigid modes dropped)."""
    from ..dynamics import natural_frequencies as modes

    return {label: np.asarray(modes(model).frequencies) for label, model in models.items()}


def plot_frfs(path, measured: MeasuredFRF, before: SupportParams, after: SupportParams) -> None:
    """Magnitude and phase of every measured channel: measured, model before, model after."""
    plt = pyplot()
    f = np.asarray(measured.frequency)
    chans = measured.channels
    a_m = np.asarray(measured.frf)
    a_b, a_a = np.asarray(support_frf(before, f)), np.asarray(support_frf(after, f))
    fig, ax = plt.subplots(2, len(chans), figsize=(4.2 * len(chans), 6), sharex=True, squeeze=False)
    for c, ch in enumerate(chans):
        i, j = _INDEX[ch]
        ref = a_a[:, i, j]
        phase_ref = np.unwrap(np.angle(ref))  # the others relative to it, so no curve is 360° off another
        for data, style, label in ((a_m, dict(ls="", marker=".", ms=3, color="0.4"), "measured"),
                                   (a_b, dict(ls="--", lw=1.2, color="C1"), "before"),
                                   (a_a, dict(ls="-", lw=1.2, color="C0"), "after")):
            x = data[:, i, j]
            if not np.any(x):  # an uncoupled model has no cross FRF to draw
                continue
            with np.errstate(all="ignore"):
                phase = phase_ref + np.angle(np.where(ref != 0, x / ref, 1.0))
            ax[0, c].loglog(f, np.abs(x), label=label, **style)
            ax[1, c].semilogx(f, np.degrees(phase), **style)
        ax[0, c].set_title(f"A_{ch}")
        ax[1, c].set_xlabel("frequency (Hz)")
    ax[0, 0].set_ylabel("|A| (m/s² per N)")
    ax[1, 0].set_ylabel("phase (deg)")
    ax[0, 0].legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


def plot_spectra(path, spectra: dict, mesh_frequency: float, channel: str) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    for (label, (f, a, _)), style in zip(spectra.items(), ("--", "-")):
        ax.semilogy(f, np.maximum(a, 1e-12), style, lw=0.9, label=label)
    top = max(float(f[-1]) for f, _, _ in spectra.values())
    for k in range(1, int(top // mesh_frequency) + 1):
        ax.axvline(k * mesh_frequency, color="0.8", lw=0.6, zorder=0)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"{channel} amplitude (m/s²)")
    ax.set_title("gear model response spectrum (grey: mesh harmonics)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


def _g(x: float) -> str:
    return f"{x:.4g}"


def report_markdown(title: str, measured: MeasuredFRF, fit: FitResult, method: str, written: dict,
                    figures: dict, modes: dict | None = None, spectra: dict | None = None, channel: str = "") -> str:
    """The report text; ``figures`` maps "frf" / "spectrum" to file names relative to the report."""
    f = np.asarray(measured.frequency)
    coh = " with coherence weights" if measured.coherence is not None else ""
    n = fit.params.bearings
    lines = [f"# {title}", "",
             f"Measured FRFs: `{measured.source}`, {f.size} frequencies, {f.min():g}–{f.max():g} Hz, channels "
             f"{', '.join(measured.channels)}{coh}.", "",
             f"Fit: {method}, {int(fit.steps)} steps of the best start, "
             f"{'converged' if bool(fit.converged) else 'NOT converged'}"
             f"{', a parameter on its bound' if bool(fit.at_bound) else ''}. FRF error E = ½ Σ r² / n "
             f"(relative complex error): {float(fit.initial_error):.4g} before, {float(fit.error):.4g} after; "
             f"residual standard deviation s = {float(fit.sigma):.4g} (relative), n − p = {int(fit.dof)}.", "",
             f"## Identified support (per bearing; the case file holds {n} × these, the member's total)", "",
             "| parameter | before | identified | 95 % interval | unit |", "|---|---|---|---|---|"]
    for row in fit.table():
        lines.append(f"| {row['name']} | {_g(row['initial'])} | {_g(row['value'])} | "
                     f"[{_g(row['lower'])}, {_g(row['upper'])}] | {row['unit']} |")
    lines += ["", "Written to the case file:", ""]
    lines += [f"    {k} = {np.array2string(np.asarray(v), precision=5, separator=', ')}".replace("\n", " ")
              for k, v in written.items()]
    lines += ["", "## FRFs: measured, before and after", "", f"![FRFs]({figures['frf']})", ""]
    if modes:
        (lb, fb), (la, fa) = modes.items()
        k = min(len(fb), len(fa), 6)
        lines += ["## Gear model natural frequencies (linearised at the mean mesh stiffness)", "",
                  "| mode | " + lb + " (Hz) | " + la + " (Hz) |", "|---|---|---|"]
        lines += [f"| {i + 1} | {fb[i]:.1f} | {fa[i]:.1f} |" for i in range(k)]
        lines.append("")
    if spectra:
        lines += [f"## Gear model response spectrum: {channel}", "", f"![spectrum]({figures['spectrum']})", ""]
        lines += [f"- {label}: RMS {rms:.4g} m/s²" for label, (_, _, rms) in spectra.items()]
        lines.append("")
    return "\n".join(lines)
