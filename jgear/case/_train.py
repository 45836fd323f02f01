"""Assembly of a multi-stage lateral–torsional train (:class:`~jgear.dynamics.LateralTorsionalTrain`) from its gear
pairs: each stage's faulty mesh stiffness (:func:`build_mesh`, tabulated), the stage geometry (line of action), the
masses and inertias (estimated as steel discs where not given) and the bearings and housing.

Errors raise :class:`~jgear.errors.CaseError` naming the argument (``build_train.<name>``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import CaseError, JGearError
from ._assemble import HELICAL_SLICES, MAX_PITCH_LINE_SPEED, build_mesh
from ._schema import Case

STEEL_DENSITY = 7850.0  # kg/m^3


def disc_mass_inertia(outer_radius: float, bore_radius: float, face_width: float,
                      density: float = STEEL_DENSITY) -> tuple[float, float]:
    """(m, I) of an annular disc: m = ρ π (r_o² − r_i²) b (kg), I = m (r_o² + r_i²) / 2 (kg m²)."""
    m = density * math.pi * (outer_radius**2 - bore_radius**2) * face_width
    return m, 0.5 * m * (outer_radius**2 + bore_radius**2)


def _positive_number(value, name: str, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise CaseError(f"build_train.{name}: expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or (v < 0 if allow_zero else v <= 0):
        raise CaseError(f"build_train.{name}: must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return v


def _per_stage(value, n: int, name: str, allow_zero: bool = False) -> list[float]:
    """A number for every stage, or one per stage."""
    v = np.asarray(value, dtype=float)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,):
        raise CaseError(f"build_train.{name}: expected a number or one per stage ({n},), got {value!r}")
    return [_positive_number(float(x), name, allow_zero) for x in v]


def _stage_mesh(pair, faults, torque: float, n_slices, k: int):
    """(MeshStiffness, gear errors) of stage k: ``[[fault]]`` tables through :func:`build_mesh` (as a case with
    this pair), fault values and gear errors directly (the same split: tooth faults and profile deviations into the
    stiffness at the load F = T_k / r_pk where profile deviations need it, gear errors to the dynamics)."""
    from ..dynamics import FourierGearError
    from ..faults import AbstractFault, AbstractProfileDeviation, AbstractToothFault, ToothGeometry
    from ..stiffness import MeshStiffness

    where = f"build_train.faults_per_stage[{k}]"
    faults = list(faults or ())
    if all(isinstance(f, dict) for f in faults):
        table = {} if n_slices is None else {"slices": n_slices}
        case = Case(pair=pair, pair_table=table, support={}, operating={"pinion_torque": torque}, faults=faults,
                    record=None, source=where)
        try:
            mesh, values = build_mesh(case)
        except CaseError as e:
            raise CaseError(f"{where}: {e}") from None
        return mesh, list(values.gear_errors)
    if not all(isinstance(f, (AbstractFault, FourierGearError)) for f in faults):
        raise CaseError(f"{where}: expected [[fault]] tables (dicts) or fault values, got {faults!r}")
    errors = [f for f in faults if isinstance(f, FourierGearError)]  # the values as given: split once, here
    for i, f in enumerate(faults):
        try:
            f.check() if isinstance(f, FourierGearError) else f.check(ToothGeometry.of(pair, f.member_index))
        except JGearError as e:
            raise CaseError(f"{where}[{i}]: {e}") from None
    stiff = [f for f in faults if isinstance(f, (AbstractToothFault, AbstractProfileDeviation))]
    load = (torque / float(pair.base_radius[0])
            if any(isinstance(f, AbstractProfileDeviation) for f in stiff) else None)
    if n_slices is None:
        n_slices = 1 if float(pair.helix_angle) == 0.0 else HELICAL_SLICES
    mesh = MeshStiffness(pair, faults=stiff, load=load, n_slices=n_slices)
    return mesh, errors


def build_train(
    stages: Sequence,
    input_speed_rpm: float,
    input_torque: float,
    *,
    faults_per_stage: Sequence | None = None,
    mass=None,
    inertia=None,
    bearing_stiffness=1.0e8,
    bearing_damping=1.0e3,
    housing=None,
    shaft_stiffness=None,
    shaft_damping=0.0,
    mesh_damping_ratio=0.05,
    half_backlash=0.0,
    position_angle=None,
    shaft_names: Sequence[str] | None = None,
    n_slices: int | None = None,
):
    """The :class:`~jgear.dynamics.LateralTorsionalTrain` of the gear pairs ``stages`` (input stage first; stage
    k + 1's pinion sits on the shaft of stage k's gear), with notes on what was estimated.

    Args:
        stages: S :class:`~jgear.geometry.GearPair` values.
        input_speed_rpm: input shaft speed, rpm (> 0). input_torque: on the input pinion, N m (> 0).
        faults_per_stage: S sequences (or None) of ``[[fault]]`` tables (case-file keys, checked by
            :func:`build_mesh`) or values (:mod:`jgear.faults` and :class:`~jgear.dynamics.FourierGearError`);
            tooth faults and profile deviations enter the stage's stiffness table, gear errors its dynamics.
        mass, inertia: (S, 2) [pinion, gear] per stage, kg and kg m²; default: each gear a steel disc (7850 kg/m³)
            of its pitch radius minus its bore, over the face width.
        bearing_stiffness, bearing_damping: N/m, N s/m (a number, one per shaft, 2×2 or (S+1, 2, 2)).
        housing: :class:`~jgear.dynamics.Housing` (plates at the shaft locations) or None (bearings to ground).
        shaft_stiffness: (S − 1,) N m/rad of the intermediate shafts; default: a solid steel shaft of the smaller
            bore's diameter d between the two gears' mid-planes (length (b_k + b_k+1)/2), k = G π d⁴ / 32 / L with
            G = E / (2 (1 + ν)) of the later stage. shaft_damping: N m s/rad (default 0).
        mesh_damping_ratio, half_backlash: a number or one per stage (ξ; b in m).
        position_angle: (S,) rad, the direction of each stage's line of centres (pinion → gear) from the housing x
            axis, seen from the input end with the input turning counter-clockwise; default 0 for every stage (in
            line), (0, π) for a reverted two-stage train (equal centre distances: input and output coaxial). The
            line of action is then ψ_k = φ_k + σ_k (π/2 − α_wt,k), σ_k = (−1)^k the sense of stage k's pinion (0-based):
            the force on the gear has the tangential component along the pinion's pitch-point velocity and the
            separating component along the line of centres.
        shaft_names: S + 1 names (default :func:`~jgear.dynamics.default_shaft_names`: input, idler | shaft2 …,
            output).
        n_slices: transverse slices of each stage's stiffness (default 1 spur, ``HELICAL_SLICES`` helical).

    Returns:
        (model, notes): the train and a tuple of one-line notes saying which quantities were estimated.
    """
    import equinox as eqx

    from ..dynamics import LateralTorsionalTrain, MeshInterface, MeshStage
    from ..geometry import GearPair
    from ..stiffness import tabulate

    stages = tuple(stages)
    if not stages or not all(isinstance(p, GearPair) for p in stages):
        raise CaseError(f"build_train.stages: expected one or more GearPair values, got {stages!r}")
    n_st = len(stages)
    rpm = _positive_number(input_speed_rpm, "input_speed_rpm")
    torque = _positive_number(input_torque, "input_torque")
    if faults_per_stage is None:
        faults_per_stage = [()] * n_st
    faults_per_stage = list(faults_per_stage)
    if len(faults_per_stage) != n_st:
        raise CaseError(f"build_train.faults_per_stage: {len(faults_per_stage)} entries for {n_st} stages "
                        "(one sequence of faults, or None, per stage)")
    zeta = _per_stage(mesh_damping_ratio, n_st, "mesh_damping_ratio", allow_zero=True)
    backlash = _per_stage(half_backlash, n_st, "half_backlash", allow_zero=True)
    notes = []

    omega, torques = [rpm * 2 * math.pi / 60], [torque]
    for k, p in enumerate(stages):
        rb = np.asarray(p.base_radius, dtype=float)
        omega.append(omega[-1] * p.teeth[0] / p.teeth[1])
        torques.append(torques[-1] * rb[1] / rb[0])
        pitch_speed = omega[k] * float(p.pitch_radius[0])
        if pitch_speed > MAX_PITCH_LINE_SPEED:
            raise CaseError(f"build_train.input_speed_rpm: {rpm:g} rpm gives stage {k + 1} a pitch-line speed of "
                            f"{pitch_speed:.4g} m/s; the models hold up to {MAX_PITCH_LINE_SPEED:g} m/s")

    def per_gear(value, name):
        if value is None:
            return None
        v = np.asarray(value, dtype=float)
        if n_st == 1 and v.shape == (2,):
            v = v[None]
        if v.shape != (n_st, 2):
            raise CaseError(f"build_train.{name}: expected [pinion, gear] for each of the {n_st} stages, shape "
                            f"({n_st}, 2), got shape {v.shape}")
        if not np.all(np.isfinite(v) & (v > 0)):
            raise CaseError(f"build_train.{name}: must be > 0, got {value!r}")
        return v

    mass, inertia = per_gear(mass, "mass"), per_gear(inertia, "inertia")
    if mass is None or inertia is None:
        est = np.zeros((n_st, 2, 2))
        for k, p in enumerate(stages):
            for m, member in enumerate(("pinion", "gear")):
                r, ri, b = float(p.pitch_radius[m]), float(p.bore_radius[m]), float(p.face_width)
                est[k, m] = disc_mass_inertia(r, ri, b)
                what = " and ".join(x for x, given in (("mass", mass), ("inertia", inertia)) if given is None)
                notes.append(f"stage {k + 1} {member}: {what} estimated as a steel disc ({STEEL_DENSITY:g} kg/m^3, "
                             f"pitch radius {r:.4g} m minus bore {ri:.4g} m, face width {b:.4g} m): "
                             f"{est[k, m, 0]:.4g} kg, {est[k, m, 1]:.4g} kg m^2")
        mass = est[..., 0] if mass is None else mass
        inertia = est[..., 1] if inertia is None else inertia

    if shaft_stiffness is None and n_st > 1:
        ks = []
        for j in range(1, n_st):
            before, after = stages[j - 1], stages[j]
            d = 2.0 * min(float(before.bore_radius[1]), float(after.bore_radius[0]))
            length = 0.5 * (float(before.face_width) + float(after.face_width))
            shear = float(after.young) / (2.0 * (1.0 + float(after.poisson)))
            ks.append(shear * math.pi * d**4 / 32.0 / length)
            notes.append(f"intermediate shaft {j}: torsional stiffness {ks[-1]:.4g} N m/rad estimated as a solid "
                         f"steel shaft of diameter {d:.4g} m (the smaller bore) over {length:.4g} m")
        shaft_stiffness = ks
    elif shaft_stiffness is not None:
        shaft_stiffness = np.atleast_1d(np.asarray(shaft_stiffness, dtype=float))
        if shaft_stiffness.shape != (n_st - 1,):
            raise CaseError(f"build_train.shaft_stiffness: expected one value per intermediate shaft "
                            f"({n_st - 1},), got {shaft_stiffness.tolist()!r}")

    if position_angle is None:
        centre = [float(p.centre_distance) for p in stages]
        reverted = n_st == 2 and math.isclose(centre[0], centre[1], rel_tol=1e-9)
        position_angle = [0.0, math.pi] if reverted else [0.0] * n_st
        notes.append("stage layout: " + ("reverted (input and output coaxial), line of centres at 0 and 180 deg"
                                         if reverted else "stages in line, every line of centres along x"))
    position_angle = np.asarray(position_angle, dtype=float)
    if position_angle.shape != (n_st,) or not np.all(np.isfinite(position_angle)):
        raise CaseError(f"build_train.position_angle: expected one finite angle (rad) per stage ({n_st},), "
                        f"got {position_angle.tolist()!r}")
    psi = [float(position_angle[k]) + (-1.0) ** k * (math.pi / 2 - float(p.working_pressure_angle))
           for k, p in enumerate(stages)]

    mesh_stages = []
    for k, p in enumerate(stages):
        stiffness, errors = _stage_mesh(p, faults_per_stage[k], torques[k], n_slices, k)
        interface = MeshInterface(eqx.filter_jit(tabulate)(stiffness), p.teeth[1] / p.teeth[0], backlash[k], errors)
        mesh_stages.append(MeshStage(interface, p.base_radius, (k, k + 1), p.teeth[0], zeta[k]))
    if housing is None:
        notes.append("housing: none (the bearings go to ground)")
    try:
        model = LateralTorsionalTrain(mesh_stages, mass, inertia, bearing_stiffness, bearing_damping, torque,
                                      omega[0], housing=housing, shaft_stiffness=shaft_stiffness,
                                      shaft_damping=shaft_damping, line_of_action_angle=psi, shaft_names=shaft_names)
    except CaseError:
        raise
    except JGearError as e:  # the model's "train.<name>" is this function's argument
        msg = str(e)
        raise CaseError("build_train." + msg.removeprefix("train.") if msg.startswith("train.") else msg) from None
    return model, tuple(notes)
