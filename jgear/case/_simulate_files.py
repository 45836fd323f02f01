"""A simulated record from files to files: the case in, the record's CSV (and optionally a figure) out, all or
nothing. ``jgear simulate`` calls this.

The record is what an acquisition system gives (:class:`jgear.signals.AcquisitionPlan`): solved on the jump-aligned
grid at an oversampled rate, anti-alias filtered (linear phase) and decimated; ``raw``: the sampled channels, no
filter; ``solver="adaptive"``: the adaptive reference solver. The CSV's first line says what was applied.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import equinox as eqx
import numpy as np

from ..errors import JGearError
from ..io import Outputs, stage, write_csv
from ..io import parameter_name as _name
from ..signals import PASSBAND, AcquisitionPlan, oversampling_factor
from ..signals._acquisition import tabulate_and_prepare
from ._assemble import build_mesh, build_model
from ._schema import load_case


@dataclasses.dataclass(frozen=True)
class SimulatedRecord:
    """What :func:`simulate_files` wrote: the sample count and rate (Hz), the mesh frequency (Hz), the RMS pinion y
    acceleration (m/s²), the solver's steps and a phrase for what was applied (``kind``)."""

    samples: int
    sample_rate: float
    mesh_frequency: float
    rms_pinion_acceleration: float
    steps: int
    kind: str


def simulate_files(case_path: str | Path, out: str | Path, duration: float, sample_rate: float = 51200.0,
                   transient: float | None = None, raw: bool = False, solver: str = "grid",
                   plot: str | Path | None = None, where: str = "") -> SimulatedRecord:
    """Simulate the case's model for ``duration`` s at ``sample_rate`` Hz after ``transient`` s (default: the
    plan's own start-up; 0 for ``raw``) and write the CSV ``out`` (and with ``plot`` the figure of the dynamic
    transmission error). ``solver``: ``"grid"`` (jump-aligned fixed grid) or ``"adaptive"``.

    Every input and output path is checked before the work; an error leaves nothing written. Errors name the
    parameters (``duration``), or the command-line options with ``where="--"`` (``--duration``)."""
    if solver not in ("grid", "adaptive"):
        raise JGearError(f"{_name(where, 'solver')}: 'grid' or 'adaptive', got {solver!r}")
    for key, v in (("duration", duration), ("sample_rate", sample_rate)):
        if not (math.isfinite(v) and v > 0):
            raise JGearError(f"{_name(where, key)}: must be a finite number > 0, got {v:g}")
    if transient is not None and not (math.isfinite(transient) and transient >= 0):
        raise JGearError(f"{_name(where, 'transient')}: must be a finite number >= 0, got {transient:g}")
    outputs = Outputs({k: p for k, p in ((_name(where, "out"), out), (_name(where, "plot"), plot)) if p is not None},
                      {"the case file": case_path})
    case = load_case(case_path)
    mesh, faults = build_mesh(case)  # every input is checked before the first progress line

    def build(table):
        # the operating speed static (a Python float): the record's checks are done here, so the compiled programs
        # hold no error callback and JAX's persistent compilation cache can keep them for the next run
        model = build_model(case, mesh, faults, table=table)
        return eqx.tree_at(lambda m: m.speed, model, float(model.speed))

    # two small programs compiled at once: the stiffness table, then the mean stiffness, the static equilibrium and
    # the highest natural frequency of the model built on it
    model, y0, f_max = tabulate_and_prepare(mesh, build)
    fm = float(model.mesh_frequency)
    rpm = float(case.operating["pinion_speed_rpm"])
    at = f"f_m = {fm:.6g} Hz at operating.pinion_speed_rpm = {rpm:g}"
    if duration < 1.0 / fm:
        raise JGearError(f"{_name(where, 'duration')}: must be at least one mesh period ({1.0 / fm:.4g} s; {at}), "
                         f"got {duration:g}")
    # the filtered record keeps the mesh frequency inside the filter's flat band (0.42 fs)
    least = 2.0 * fm if raw else fm / PASSBAND
    if sample_rate < least:
        band = "" if raw else " and inside the anti-alias filter's flat band (f_m / 0.42)"
        raise JGearError(f"{_name(where, 'sample_rate')}: must be at least twice the mesh frequency{band}: "
                         f"{least:.6g} Hz ({at}), got {sample_rate:g}")
    transient = transient if transient is not None or not raw else 0.0
    stage("choosing the oversampling from the model's highest natural frequency" if not raw else
          "choosing the solver steps from the model's highest natural frequency")
    factor = oversampling_factor(model, sample_rate, f_max=f_max)
    plan = AcquisitionPlan(model, duration, sample_rate, transient, raw=raw, factor=factor, where=where)
    stage(f"solving {plan.n_int} samples at {plan.rate:g} Hz ({solver} solver; compiling first)")
    try:  # the solve and the acquisition chain: two programs compiled at once
        if solver == "adaptive":
            run = plan.compile(model, jump_ts=plan.jump_times(model), throw=False, y0=y0)
        else:
            run = plan.compile(model, plan.grid(model), throw=False, y0=y0)
        record = run()
        result = int(record.result)
    except JGearError:
        raise
    except Exception as e:  # e.g. a step budget or memory failure
        raise JGearError(f"{case_path}: the solver failed ({str(e).splitlines()[0]}); nothing written") from None
    if result != 0:  # 0: diffrax's RESULTS.successful
        raise JGearError(f"{case_path}: the solver failed (diffrax result code {result}: a step too large or a "
                         f"non-finite state); nothing written")
    stage("writing")
    columns = {"time": np.asarray(record.time)}
    columns.update({k: np.asarray(v) for k, v in record.channels.items()})
    if not all(np.all(np.isfinite(v)) for v in columns.values()):
        raise JGearError(f"{case_path}: the response has non-finite values; nothing written")
    with outputs:
        write_csv(outputs.path(_name(where, "out")), columns, comment=plan.describe(adaptive=solver == "adaptive"))
        if plot is not None:
            from ..plotting import plot_response

            f_p = fm / case.pair.teeth[0]
            plot_response({Path(case_path).name: (columns["time"], columns["dte"])}, sample_rate, fm, f_p,
                          outputs.path(_name(where, "plot")))
    rms = float(np.sqrt(np.mean(columns["pinion_y_acceleration"] ** 2)))
    kind = "raw sampled channels" if raw else f"oversampled x{plan.factor}, anti-alias filtered"
    return SimulatedRecord(int(columns["time"].size), float(sample_rate), fm, rms, int(record.steps), kind)
