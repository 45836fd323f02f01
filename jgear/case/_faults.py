"""``[[fault]]`` tables of the case file → tooth faults (:mod:`jgear.faults`, read by the mesh stiffness) and gear
errors (:class:`jgear.dynamics.FourierGearError`, read by the dynamics), checked at the boundary.

Every table has ``kind`` and ``member``; ``tooth`` where the fault sits on one tooth (tooth k reaches the pitch
point k pitches after t = 0); the other keys are SI (angles ``_deg``). Unknown kinds, members or keys, missing
keys, negative severities and out-of-bounds sizes raise :class:`CaseError` naming ``fault[i].key`` and the bound.

Kinds and their keys (defaults):

- crack: tooth, depth, angle_deg (45), crack_width (face), front_exponent (0), start_height (0: the root),
  mouth_radius (the fillet's 30° tangent point), model ("root": the cracked root as an edge-cracked strip, checked
  against FE; "section": Tian's stress-free section of the textbooks)
- pitting: tooth, shape ("rectangular"): position, length, width, depth, face_position (mid-face); "ellipsoid": the
  same plus angle_deg (0); "irregular": lower, upper (polynomial coefficients, m), depth, u_start, u_end
- profile_error: tooth (all), shape ("tip"), source ("amplitude"): amplitude; "tool": components; "machine":
  support_shift, table_twist, radius (pitch radius)
- thermal_error: bulk_rise, flash_rise (0), reference (0), expansion (11.5e-6)
- tip_relief: amount, length, exponent (1), tooth (all)
- eccentricity: amplitude, phase_deg (0)  (a gear error)
- spacing_error: deviations (one per tooth)  (a gear error)
- mesh_harmonic: amplitude, phase_deg (0), order (1)  (a gear error)
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from ..errors import CaseError
from ..geometry import GearPair

_KEYS: dict[str, tuple[tuple[str, ...], dict[str, Any]]] = {
    "crack": (
        ("tooth", "depth"),
        {"angle_deg": 45.0, "crack_width": None, "front_exponent": 0.0, "start_height": 0.0, "mouth_radius": None,
         "model": None},
    ),
    "pitting": (
        ("tooth",),
        {"shape": "rectangular", "position": None, "length": None, "width": None, "depth": None,
         "face_position": None, "angle_deg": 0.0, "lower": None, "upper": None, "u_start": None, "u_end": None},
    ),
    "profile_error": (
        (),
        {"tooth": None, "shape": "tip", "source": "amplitude", "amplitude": None, "components": None,
         "support_shift": None, "table_twist": None, "radius": None},
    ),
    "thermal_error": (("bulk_rise",), {"flash_rise": 0.0, "reference": 0.0, "expansion": 11.5e-6}),
    "tip_relief": (("amount", "length"), {"exponent": 1.0, "tooth": None}),
    "eccentricity": (("amplitude",), {"phase_deg": 0.0}),
    "spacing_error": (("deviations",), {}),
    "mesh_harmonic": (("amplitude",), {"phase_deg": 0.0, "order": 1}),
}
KINDS = tuple(_KEYS)
GEAR_ERROR_KINDS = ("eccentricity", "spacing_error", "mesh_harmonic")  # the dynamics' excitation, not the stiffness'


@dataclasses.dataclass(frozen=True)
class CaseFaults:
    """The ``[[fault]]`` tables of a case as values, by what reads them.

    Attributes:
        tooth_faults: the faults of :mod:`jgear.faults` (cracks, pits, profile deviations), for the mesh stiffness.
        gear_errors: the :class:`~jgear.dynamics.FourierGearError` values (eccentricity, spacing errors, mesh
            harmonic), for the dynamics' transmission-error excitation.
        order: for each table in case order, where its value is: ("tooth_faults" | "gear_errors", index); default
            the tooth faults, then the gear errors.
    """

    tooth_faults: tuple = ()
    gear_errors: tuple = ()
    order: tuple[tuple[str, int], ...] | None = None

    def __post_init__(self):
        object.__setattr__(self, "tooth_faults", tuple(self.tooth_faults))
        object.__setattr__(self, "gear_errors", tuple(self.gear_errors))
        if self.order is None:
            order = [("tooth_faults", j) for j in range(len(self.tooth_faults))]
            order += [("gear_errors", j) for j in range(len(self.gear_errors))]
            object.__setattr__(self, "order", tuple(order))

    def in_case_order(self) -> tuple:
        """Every value, in the order of its ``[[fault]]`` table."""
        return tuple(getattr(self, group)[j] for group, j in self.order)


def _num(t: dict, key: str, where: str, allow_list: bool = False):
    v = t.get(key)
    if v is None:
        raise CaseError(f"{where}.{key}: missing key")
    vals = v if (allow_list and isinstance(v, list)) else [v]
    for x in vals:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise CaseError(f"{where}.{key}: expected a finite number{' or a list of numbers' if allow_list else ''}, "
                            f"got {v!r}")
    return [float(x) for x in v] if isinstance(v, list) else float(v)


def _tooth(t: dict, where: str, teeth: int, required: bool):
    v = t.get("tooth")
    if v is None:
        if required:
            raise CaseError(f"{where}.tooth: missing key")
        return None
    if isinstance(v, bool) or not isinstance(v, int):
        raise CaseError(f"{where}.tooth: expected an integer tooth index, got {v!r}")
    if not 0 <= v < teeth:
        raise CaseError(f"{where}.tooth: must lie in [0, {teeth - 1}], got {v}")
    return v


def _mouth_height(pair: GearPair, member: int, radius: float, where: str) -> float:
    """``mouth_radius`` of a crack → the ``start_height`` of :class:`~jgear.faults.RootCrack`.

    The crack mouth lies on the loaded flank at that radius (key absent: the fillet point whose tangent makes 30°
    with the centre line, ISO 6336's critical section). The potential-energy tooth has no fillet (its beam runs from
    the root circle up the involute, extended down to the root circle or joined to it by a straight segment), so a
    mouth on the fillet — below the radius where the generated involute begins, which the 30° point always is — is
    the beam's root crack (start height 0, the default), and a mouth on the involute starts at the height of that
    point above the root circle along the centre line. The finite-element reference (:mod:`jgear.fe`) uses the true
    mouth position.
    """
    import numpy as np

    from ..faults import ToothGeometry
    from ..geometry import fillet_profile

    geom = ToothGeometry.of(pair, member)
    rf, ra = float(geom.root_radius), float(geom.tip_radius)
    if not rf <= radius < ra:
        raise CaseError(f"{where}.mouth_radius: must lie in [root radius {rf:.6g}, tip radius {ra:.6g}) m, "
                        f"got {radius:g}")
    fx, fy = fillet_profile(pair, member, 2)
    if radius <= float(np.hypot(fx[-1], fy[-1])):
        return 0.0
    return float(geom.height(geom.alpha_at_radius(radius)))


def fault_from_table(table: dict[str, Any], pair: GearPair, index: int = 0):
    """One ``[[fault]]`` table → a tooth fault (:mod:`jgear.faults`) or, for the kinds of ``GEAR_ERROR_KINDS``, a
    gear error (:class:`~jgear.dynamics.FourierGearError`)."""
    from .. import faults as F

    where = f"fault[{index}]"
    if not isinstance(table, dict):
        raise CaseError(f"{where}: expected a table")
    kind = table.get("kind")
    if kind not in _KEYS:
        raise CaseError(f"{where}.kind: must be one of {', '.join(KINDS)}, got {kind!r}")
    member = table.get("member")
    if member not in F.MEMBERS:
        raise CaseError(f"{where}.member: must be 'pinion' or 'gear', got {member!r}")
    required, optional = _KEYS[kind]
    for key in table:
        if key not in ("kind", "member") + required + tuple(optional):
            raise CaseError(f"{where}.{key}: unknown key for kind {kind!r} "
                            f"(known: {', '.join(required + tuple(optional))})")
    for key in required:
        if key not in table:
            raise CaseError(f"{where}.{key}: missing key (required for kind {kind!r})")
    t = {**optional, **table}
    m = F.member_index(member, f"{where}.member")
    z = pair.teeth[m]
    tooth = _tooth(t, where, z, required="tooth" in required)
    num = lambda key, **kw: _num(t, key, where, **kw)
    try:
        if kind == "crack":
            width = None if t["crack_width"] is None else num("crack_width")
            start = num("start_height")
            if t["mouth_radius"] is not None:
                if "start_height" in table:
                    raise CaseError(f"{where}.mouth_radius: give either mouth_radius or start_height, not both")
                start = _mouth_height(pair, m, num("mouth_radius"), where)
            return F.RootCrack(member, tooth, num("depth"), math.radians(num("angle_deg")), width,
                               num("front_exponent"), start, model=t["model"])
        if kind == "pitting":
            shape = t["shape"]
            face = float(pair.face_width) / 2 if t["face_position"] is None else num("face_position")
            if shape == "rectangular":
                return F.RectangularPit(member, tooth, num("position"), num("length"), num("width"), num("depth"), face)
            if shape == "ellipsoid":
                return F.EllipsoidPit(
                    member, tooth, num("position"), face, num("length"), num("width"), num("depth"),
                    math.radians(num("angle_deg")),
                )
            if shape == "irregular":
                return F.IrregularPit(
                    member, tooth, num("lower", allow_list=True), num("upper", allow_list=True),
                    num("depth", allow_list=True), num("u_start"), num("u_end"),
                )
            raise CaseError(f"{where}.shape: must be 'rectangular', 'ellipsoid' or 'irregular', got {shape!r}")
        if kind == "profile_error":
            source = t["source"]
            if source == "amplitude":
                amp = num("amplitude", allow_list=True)
            elif source == "tool":
                amp = float(F.tool_error_amplitude(*num("components", allow_list=True)))
            elif source == "machine":
                radius = float(pair.pitch_radius[m]) if t["radius"] is None else num("radius")
                amp = float(F.machine_error_amplitude(num("support_shift"), num("table_twist"), radius,
                                                      float(pair.transverse_pressure_angle)))
            else:
                raise CaseError(f"{where}.source: must be 'amplitude', 'tool' or 'machine', got {source!r}")
            if isinstance(amp, list) and len(amp) != z:
                raise CaseError(f"{where}.amplitude: one value per tooth needs {z} values, got {len(amp)}")
            return F.ProfileError(member, amp, t["shape"], tooth)
        if kind == "thermal_error":
            return F.ThermalProfileError(
                member, num("bulk_rise"), num("flash_rise", allow_list=True), num("reference"), num("expansion"),
                float(pair.transverse_pressure_angle),
            )
        if kind == "tip_relief":
            return F.TipRelief(member, num("amount"), num("length"), num("exponent"), tooth)
        from .. import dynamics as D  # only here: a case without gear errors does not load the dynamics

        if kind == "eccentricity":
            if num("amplitude") < 0:
                raise CaseError(f"{where}.amplitude: must be >= 0, got {t['amplitude']!r}")
            return D.eccentricity(member, num("amplitude"), math.radians(num("phase_deg")))
        if kind == "spacing_error":
            dev = num("deviations", allow_list=True)
            if not isinstance(dev, list) or len(dev) != z:
                raise CaseError(f"{where}.deviations: expected one value per {member} tooth ({z}), "
                                f"got {t['deviations']!r}")
            return D.spacing_errors(member, dev)
        order = t["order"]
        if isinstance(order, bool) or not isinstance(order, int) or order < 1:
            raise CaseError(f"{where}.order: expected a positive integer, got {order!r}")
        if num("amplitude") < 0:
            raise CaseError(f"{where}.amplitude: must be >= 0, got {t['amplitude']!r}")
        return D.mesh_harmonic(member, z, num("amplitude"), math.radians(num("phase_deg")), order)
    except CaseError as e:
        msg = str(e)
        raise CaseError(msg.replace("fault.", f"{where}.", 1) if msg.startswith("fault.") else msg) from None


def faults_from_case(tables: list[dict[str, Any]], pair: GearPair) -> CaseFaults:
    """Every ``[[fault]]`` table of a case → its tooth faults and gear errors (:class:`CaseFaults`), each checked
    (a tooth fault against the pair's geometry)."""
    from ..faults import ToothGeometry

    groups: dict[str, list] = {"tooth_faults": [], "gear_errors": []}
    order = []
    for i, table in enumerate(tables):
        value = fault_from_table(table, pair, i)
        group = "gear_errors" if table["kind"] in GEAR_ERROR_KINDS else "tooth_faults"
        try:
            if group == "gear_errors":
                value.check()
            else:
                value.check(ToothGeometry.of(pair, value.member_index))
        except CaseError as e:
            msg = str(e)
            raise CaseError(msg.replace("fault.", f"fault[{i}].", 1) if msg.startswith("fault.") else msg) from None
        order.append((group, len(groups[group])))
        groups[group].append(value)
    return CaseFaults(**groups, order=tuple(order))
