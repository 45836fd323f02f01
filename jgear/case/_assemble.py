"""Assembly of meshes and models from a case: the faulty mesh stiffness, the supports and the 6-DOF model.

Errors raise :class:`~jgear.errors.CaseError` naming the case key.
"""

from __future__ import annotations

import numpy as np

from ..errors import CaseError
from ._faults import faults_from_case

# the fastest pitch-line speed the lumped models are used for (turbo gears run up to about 150-200 m/s)
MAX_PITCH_LINE_SPEED = 200.0  # m/s
HELICAL_SLICES = 20  # default transverse slices of a helical face (docs/helical.md: the curve converges to first order)


def build_mesh(case, n_slices: int | None = None):
    """(mesh, faults): the case's :class:`~jgear.stiffness.MeshStiffness` with its tooth faults (the load
    F = T₁/r_b1 when needed) and its :class:`~jgear.case.CaseFaults` (the tooth faults and the gear errors).
    ``n_slices``: transverse slices across the face; default ``[pair] slices`` of the case, else 1 for a spur pair
    and ``HELICAL_SLICES`` for a helical one (a spur pair is the one-slice case of the same code)."""
    if n_slices is None:
        n_slices = case.pair_table.get("slices")
        if n_slices is None:
            n_slices = 1 if float(case.pair.helix_angle) == 0.0 else HELICAL_SLICES
        if isinstance(n_slices, bool) or not isinstance(n_slices, int) or n_slices < 1:
            raise CaseError(f"pair.slices: must be an integer >= 1, got {n_slices!r}")
    from ..faults import AbstractProfileDeviation
    from ..stiffness import MeshStiffness

    faults = faults_from_case(case.faults, case.pair)
    stiff = list(faults.tooth_faults)
    load = None
    if any(isinstance(f, AbstractProfileDeviation) for f in stiff):
        torque = case.operating.get("pinion_torque")
        if torque is None:
            raise CaseError("operating.pinion_torque: missing key (profile errors need the load)")
        if isinstance(torque, bool) or not isinstance(torque, (int, float)) or torque <= 0:
            raise CaseError(f"operating.pinion_torque: must be a number > 0, got {torque!r}")
        load = float(torque) / float(case.pair.base_radius[0])
    return MeshStiffness(case.pair, faults=stiff, load=load, n_slices=n_slices), faults


def first_faulty_turn(case, faults) -> int:
    """The first pinion revolution in which a faulty gear tooth meshes (gear tooth k meets at pinion angle 2πk/z₁);
    ``faults``: the case's :class:`~jgear.case.CaseFaults`."""
    gear_teeth = [f.tooth for f in faults.tooth_faults if f.member == "gear" and f.tooth is not None]
    return min(gear_teeth) // case.pair.teeth[0] if gear_teeth else 0


def support_matrices(table, key: str) -> np.ndarray:
    """``support.stiffness`` / ``support.damping`` of a case as (member, 2, 2) arrays: a number (both members, both
    axes), [pinion, gear], a 2×2 matrix [[xx, xy], [yx, yy]] (both members) or [[2×2 pinion], [2×2 gear]].
    The direct (diagonal) terms of the stiffness must be > 0, of the damping >= 0 (an undamped support, as the
    models accept); the cross-coupled ones may have any sign."""
    where = f"support.{key}"
    v = table.get(key)
    if v is None:
        raise CaseError(f"{where}: missing key (needed by the dynamics)")

    def shape(x):
        if isinstance(x, bool) or isinstance(x, str):
            return None
        if isinstance(x, (int, float)):
            return ()
        if isinstance(x, list) and len(x) == 2:
            inner = {shape(y) for y in x}
            return (2,) + inner.pop() if len(inner) == 1 and None not in inner else None
        return None

    s = shape(v)
    if s not in ((), (2,), (2, 2), (2, 2, 2)):
        raise CaseError(f"{where}: expected a number, [pinion, gear], a 2x2 matrix [[xx, xy], [yx, yy]] or "
                        f"[[2x2 pinion], [2x2 gear]], got {v!r}")
    a = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(a)):
        raise CaseError(f"{where}: must be finite, got {v!r}")
    if a.ndim == 0:
        a = np.full(2, float(a))
    if a.ndim == 1:
        a = a[:, None, None] * np.eye(2)
    if a.ndim == 2:
        a = np.stack([a, a])
    direct = np.diagonal(a, axis1=-2, axis2=-1)
    if key == "damping" and not np.all(direct >= 0):
        raise CaseError(f"{where}: must be >= 0 (the direct terms, the diagonal of a matrix), got {v!r}")
    if key != "damping" and not np.all(direct > 0):
        raise CaseError(f"{where}: must be > 0 (the direct terms, the diagonal of a matrix), got {v!r}")
    return a


def build_model(case, mesh, faults, damping_ratio: float | None = None, table=None):
    """The 6-DOF bending–torsion model of a case (the cylindrical-gear fault study's): masses, inertias, supports
    (:func:`support_matrices`), operating point. ``table``: the mesh's tabulated stiffness if computed already
    (:func:`jgear.stiffness.tabulate` of ``mesh``; default: computed here). ``faults``: the case's
    :class:`~jgear.case.CaseFaults` (:func:`build_mesh`'s), whose gear errors excite the mesh."""
    from ..dynamics import BendingTorsionPair, MeshInterface
    from ..signals._acquisition import run_once
    from ..stiffness import tabulate

    pair_t, sup, op = case.pair_table, case.support, case.operating

    def positive(table, key, where, default=None):
        v = table.get(key, default)
        if v is None:
            raise CaseError(f"{where}.{key}: missing key (needed by the dynamics)")
        vals = v if isinstance(v, list) else [v]
        if any(isinstance(x, bool) or not isinstance(x, (int, float)) or not x > 0 for x in vals):
            raise CaseError(f"{where}.{key}: must be > 0, got {v!r}")
        return v

    mass = positive(pair_t, "mass", "pair")
    inertia = positive(pair_t, "inertia", "pair")
    stiffness = support_matrices(sup, "stiffness")
    damping = support_matrices(sup, "damping")
    rpm = positive(op, "pinion_speed_rpm", "operating")
    pitch_speed = float(rpm) * 2 * np.pi / 60 * float(case.pair.pitch_radius[0])
    if pitch_speed > MAX_PITCH_LINE_SPEED:
        raise CaseError(f"operating.pinion_speed_rpm: {rpm:g} rpm is a pitch-line speed of {pitch_speed:.4g} m/s; the "
                        f"models hold up to {MAX_PITCH_LINE_SPEED:g} m/s (no centrifugal or windage effects), i.e. "
                        f"{MAX_PITCH_LINE_SPEED / float(case.pair.pitch_radius[0]) * 60 / (2 * np.pi):.6g} rpm "
                        f"for this pinion")
    torque = positive(op, "pinion_torque", "operating")
    ratio = op.get("mesh_damping_ratio", 0.05) if damping_ratio is None else damping_ratio
    friction = op.get("friction_coefficient", 0.0)
    half_backlash = op.get("half_backlash", 0.0)
    for key, v in (("mesh_damping_ratio", ratio), ("friction_coefficient", friction), ("half_backlash", half_backlash)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v < 0:
            raise CaseError(f"operating.{key}: must be a number >= 0, got {v!r}")
    pair = case.pair
    errors = list(faults.gear_errors)
    if table is None:  # a program that runs once: compiled for compile speed (jgear.signals._acquisition.ONE_SHOT)
        table = run_once(tabulate, mesh)
    interface = MeshInterface(table, pair.teeth[1] / pair.teeth[0], half_backlash, errors)
    return BendingTorsionPair(
        interface, mass, inertia, pair.base_radius, stiffness, damping, torque / float(pair.base_radius[0]),
        rpm * 2 * np.pi / 60, ratio, friction, pair.teeth[0],
    )
