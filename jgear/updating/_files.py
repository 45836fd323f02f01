"""A support update from files to files: the case and the measured FRFs in, the updated case (and optionally a
Markdown report with its two figures) out, all or nothing. ``jgear update`` calls this."""

from __future__ import annotations

import dataclasses
import functools
import math
import tomllib
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._members import MEMBERS
from ..case import build_mesh, build_model, load_case, support_matrices
from ..errors import JGearError
from ..io import Outputs, parameter_name, stage
from ._case_update import updated_case_text
from ._fit import fit_support_jit
from ._measured import MeasuredFRF
from ._read import read_frf
from ._report import damped_frequencies, plot_frfs, plot_spectra, report_markdown, response_spectra
from ._support_frf import SupportParams


@dataclasses.dataclass(frozen=True)
class SupportUpdate:
    """What :func:`update_files` found and wrote: the fit (:class:`~jgear.updating.SupportFit`), the member's total
    support stiffness and damping after the update (2×2 each) and the written case text."""

    fit: object
    stiffness: np.ndarray
    damping: np.ndarray
    text: str

    def summary(self) -> str:
        """One line: the per-bearing values with their 95 % intervals and the FRF error before → after."""
        rows = {r["name"]: r for r in self.fit.table()}
        values = ", ".join(f"{k} {rows[k]['value']:.4g} [{rows[k]['lower']:.4g}, {rows[k]['upper']:.4g}]"
                           for k in ("k_xx", "k_yy", "c_xx", "c_yy"))
        return (f"support per bearing (95 % intervals) {values}; FRF error {float(self.fit.initial_error):.3g} -> "
                f"{float(self.fit.error):.3g}")


def _check_report_options(duration: float, sample_rate: float, transient: float, fm: float, where: str) -> None:
    """The simulated spectra's duration, sample rate and start-up of the report, against the mesh frequency."""
    name = functools.partial(parameter_name, where)
    for key, v in (("duration", duration), ("sample_rate", sample_rate), ("transient", transient)):
        if not math.isfinite(v):
            raise JGearError(f"{name(key)}: must be a finite number, got {v:g}")
    if not transient >= 0:
        raise JGearError(f"{name('transient')}: must be >= 0 s, got {transient:g}")
    if not duration >= 1.0 / fm:
        raise JGearError(f"{name('duration')}: must be at least one mesh period ({1.0 / fm:.4g} s), got {duration:g}")
    if not sample_rate >= 2.0 * fm:
        raise JGearError(f"{name('sample_rate')}: must be at least twice the mesh frequency ({2 * fm:.4g} Hz at "
                         f"this speed), got {sample_rate:g}")


def update_files(case_path: str | Path, frf_path: str | Path, out: str | Path, member: str = "pinion",
                 bearings: int = 2, mass: float | None = None, method: str = "lm", report: str | Path | None = None,
                 duration: float = 0.1, sample_rate: float = 51200.0, transient: float = 0.01,
                 where: str = "") -> SupportUpdate:
    """Fit the support of ``member`` (``bearings`` bearings, supported ``mass`` kg, default the member's
    ``pair.mass``) to the FRFs of ``frf_path`` (UFF type 58 or CSV) with ``method`` (``lm``, ``lbfgs``, ``adam``,
    ``adam_lbfgs``) and write the updated case ``out`` (the original text kept, the new support written in). With
    ``report``: the Markdown report and its figures ``<stem>_frf.png``, ``<stem>_spectrum.png`` beside it, with the
    model's spectra before and after (``duration`` s at ``sample_rate`` Hz after ``transient`` s).

    Every input and output is checked before the fit; an error leaves nothing written. Errors name the parameters,
    or the command-line options with ``where="--"``."""
    name = functools.partial(parameter_name, where)
    if member not in MEMBERS:
        raise JGearError(f"{name('member')}: one of {', '.join(MEMBERS)}, got {member!r}")
    m = MEMBERS.index(member)
    if bearings < 1:
        raise JGearError(f"{name('bearings')}: must be >= 1, got {bearings}")
    if mass is not None and not mass > 0:
        raise JGearError(f"{name('mass')}: must be > 0, got {mass}")
    names = {name("out"): Path(out)}
    figures = {}
    if report is not None:
        report = Path(report)
        figures = {"frf": f"{report.stem}_frf.png", "spectrum": f"{report.stem}_spectrum.png"}
        names.update({name("report"): report, "the FRF figure": report.parent / figures["frf"],
                      "the spectrum figure": report.parent / figures["spectrum"]})
    outputs = Outputs(names, {"the case file": case_path, "the FRF file": frf_path})
    case = load_case(case_path)
    measured = read_frf(frf_path)
    mesh, faults = build_mesh(case)
    model = build_model(case, mesh, faults)
    if report is not None:
        _check_report_options(duration, sample_rate, transient, float(model.mesh_frequency), where)
    guess_mass = float(model.mass[m]) if mass is None else mass
    guess = SupportParams(model.support_stiffness[m] / bearings, model.support_damping[m] / bearings, guess_mass,
                          bearings)
    unnamed = MeasuredFRF(measured.frequency, measured.frf, measured.weight, measured.coherence)  # one compilation
    stage(f"fitting the {member} support to {Path(frf_path).name} ({method})")
    fit = fit_support_jit(unnamed, guess, method=method)
    if not np.all(np.isfinite(np.asarray(fit.values))) or not bool(fit.converged):
        raise JGearError(f"{frf_path}: the {method} fit did not converge ({int(fit.steps)} steps); nothing written")
    stiffness, damping = np.array(model.support_stiffness), np.array(model.support_damping)
    stiffness[m], damping[m] = np.asarray(fit.params.total_stiffness()), np.asarray(fit.params.total_damping())
    note = (f"support of the {member} identified by jgear update from {Path(frf_path).name} "
            f"({bearings} bearings x per-bearing values)")
    text = updated_case_text(Path(case_path).read_text(), {"stiffness": stiffness, "damping": damping}, note)
    table = tomllib.loads(text).get("support", {})
    support_matrices(table, "stiffness"), support_matrices(table, "damping")  # the new case must build
    spectra = modes = None
    channel = f"{member}_y_acceleration"
    if report is not None:
        stage("simulating the model before and after the update for the report")
        after = eqx.tree_at(lambda mm: (mm.support_stiffness, mm.support_damping), model,
                            (jnp.asarray(stiffness), jnp.asarray(damping)))
        spectra = response_spectra({"before": model, "after": after}, duration, sample_rate, transient, channel)
        modes = damped_frequencies({"before": model, "after": after})
    with outputs:
        outputs.path(name("out")).write_text(text)
        if report is not None:
            plot_frfs(outputs.path("the FRF figure"), measured, guess, fit.params)
            plot_spectra(outputs.path("the spectrum figure"), spectra, float(model.mesh_frequency), channel)
            title = f"Support update of the {member}: {Path(case_path).name}"
            outputs.path(name("report")).write_text(report_markdown(title, measured, fit, method,
                                                                    {"stiffness": stiffness, "damping": damping},
                                                                    figures, modes, spectra, channel))
    return SupportUpdate(fit, stiffness[m], damping[m], text)
