"""The mesh stiffness of a case from files to files: the case in, one revolution's stiffness as CSV (and optionally
a figure) out, all or nothing. ``jgear stiffness`` calls this."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import jax
import numpy as np

from ..errors import JGearError
from ..io import Outputs, parameter_name, write_csv
from ._assemble import build_mesh, first_faulty_turn
from ._faults import CaseFaults
from ._schema import load_case

MAX_PER_PITCH = 4096  # stiffness positions per mesh period (a revolution of z1 * 4096 points at most)


@dataclasses.dataclass(frozen=True)
class StiffnessRevolution:
    """What :func:`stiffness_files` wrote: the positions' stiffness (N/m, one revolution of the pinion), its exact
    mean over the revolution and the case's faults."""

    stiffness: np.ndarray
    mean: float
    faults: CaseFaults


def stiffness_files(case_path: str | Path, out: str | Path, per_pitch: int = 64, plot: str | Path | None = None,
                    where: str = "") -> StiffnessRevolution:
    """The mesh stiffness of the case at ``per_pitch`` positions per mesh period over the revolution of the pinion
    that first meets a faulty gear tooth, with the pairs in contact and (with profile deviations) the static
    transmission error, written to the CSV ``out``; with ``plot`` the figure. Errors name the parameters, or the
    command-line options with ``where="--"``."""
    name = functools.partial(parameter_name, where)
    if not 2 <= per_pitch <= MAX_PER_PITCH:
        raise JGearError(f"{name('per_pitch')}: must be an integer in [2, {MAX_PER_PITCH}], got {per_pitch}")
    outputs = Outputs({k: p for k, p in ((name("out"), out), (name("plot"), plot)) if p is not None},
                      {"the case file": case_path})
    case = load_case(case_path)
    mesh, faults = build_mesh(case)
    turn = first_faulty_turn(case, faults)

    def run(m):
        theta, k, pairs = m.revolution(per_pitch, turn)
        te = m.loaded_contact(theta).approach if m.deviations else None
        return theta, k, pairs, te, m.mean()

    theta, k, pairs, te, mean = jax.jit(run)(mesh)
    theta, k, pairs, mean = np.degrees(np.asarray(theta)), np.asarray(k), np.asarray(pairs), float(mean)
    columns = {"pinion_angle_deg": theta, "mesh_stiffness": k, "pairs_in_contact": pairs}
    if te is not None:
        columns["static_transmission_error"] = np.asarray(te)
    if not all(np.all(np.isfinite(v)) for v in columns.values()):
        raise JGearError(f"{case_path}: the stiffness computation gave non-finite values; nothing written")
    with outputs:
        write_csv(outputs.path(name("out")), columns, {"pairs_in_contact": "%d"})
        if plot is not None:
            from ..plotting import plot_mesh_stiffness

            plot_mesh_stiffness(theta, k, pairs, outputs.path(name("plot")), title=Path(case_path).name, mean=mean)
    return StiffnessRevolution(k, mean, faults)
