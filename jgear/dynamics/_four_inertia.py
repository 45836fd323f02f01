"""Lees, Friswell & Litak 2011, "Torsional vibration of machines with gear errors": the four-inertia drive with gear
errors as Fourier series.

Motor (1) –shaft k₁– gear (2) =mesh= gear (3) –shaft k₂– load (4). Angles are the vibratory rotations θ_i, each in
its inertia's own sense of rotation (Lees measures φ₃ = −θ₃ in the sense of gear 2; his twist of the first shaft
q₂ − q₁ is θ₂ − θ₁ here). The gear errors e₂(ψ₂), e₃(ψ₃) (:class:`~jgear.dynamics.FourierGearError`, m along the line
of action, each a function of its own gear's angle ψ = Ω t + θ) enter the mesh constraint

    R₂ θ₂ − R₃ θ₃ = e(ψ₂, ψ₃),                                                          (Lees eq. 7, ×R₃)

which cannot be solved for θ₃ in closed form. Two forms:

* **Approximate constraint** (:class:`ApproximateConstraintDrive`, Lees eq. 14): e linearised about the nominal
  angles, e ≈ E(t) + e₂'(Ω₂t) θ₂ + e₃'(Ω₃t) θ₃, so θ₃ = a(t) + b(t) θ₂ with b = (R₂ − e₂')/(R₃ + e₃') and
  a = −E/(R₃ + e₃'). In Lees' notation D₂ = −N₂e₂'/R₂ and D₃ = −N₃e₃'/R₃ (the parametric terms, from the
  derivatives of the series) and E₂ + E₃ = N₃E/R₃ (the forcing). The equations for (θ₁, θ₂, θ₄) follow from
  Lagrange's equations with this rheonomic constraint (derived here; the paper prints only the result for b
  constant, its eq. 4):

      I₁θ̈₁ + c₁(θ̇₁ − θ̇₂) + k₁(θ₁ − θ₂) + g₁θ̇₁ = T₁
      (I₂ + b²I₃)θ̈₂ + I₃b(ä + b̈θ₂ + 2ḃθ̇₂) + c₁(θ̇₂ − θ̇₁) + k₁(θ₂ − θ₁) + b[c₂(θ̇₃ − θ̇₄) + k₂(θ₃ − θ₄)] = 0
      I₄θ̈₄ + c₂(θ̇₄ − θ̇₃) + k₂(θ₄ − θ₃) + g₄θ̇₄ = T₄ = −T₁R₃/R₂

  With ``parametric=False`` D₂ = D₃ = 0 (b = R₂/R₃ constant): a linear system forced at the harmonics of the two
  shaft speeds only.
* **Finite mesh stiffness** (:func:`four_inertia_drive`): a :class:`TorsionalTrain` whose mesh has stiffness k_t
  (N/m along the line of action; Lees' torsional k_t is k_t R₃²), with the errors at the actual angles
  (``parametric=True``) or at the nominal ones.

g₁, g₄ are the motor's and the load's speed–torque slopes (N m s/rad; an induction motor and a pump both have
one). They fix the free train's rigid-body mode, which the parametric terms would otherwise pump.

Corrections to the paper: its damping matrix of the finite-stiffness form has +c₂ off the diagonal of the second
shaft; a shaft's damping couples with −c₂ as its stiffness does (−k₂), which jgear uses. The boiler-feed-pump
parameters are not in the paper (only its 45 Hz and 22.7 Hz shaft speeds and the error amplitudes):
:func:`boiler_feed_pump` documents the values jgear chose.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._members import MEMBERS
from ..stiffness import AbstractMeshStiffness
from ._base import AbstractGearModel, check_positive
from ._gear_errors import FourierGearError
from ._mesh_interface import ConstantStiffness, MeshInterface
from ._train import MeshStage, TorsionalTrain


def _series(errors, member, angle):
    """(e, de/dψ) of the errors of one member at its angle ψ."""
    e = de = jnp.zeros_like(angle)
    for err in errors:
        if err.member == member:
            e, de = e + err(angle), de + err.derivative(angle)
    return e, de


class ApproximateConstraintDrive(AbstractGearModel):
    """Lees et al.'s approximate-constraint form. Args: inertia (I₁..I₄) kg m², base_radius (R₂, R₃) m, teeth
    (N₂, N₃) static, shaft_stiffness (k₁, k₂) N m/rad, shaft_damping (c₁, c₂) N m s/rad, ground_damping (g₁, g₄),
    errors (FourierGearError of "pinion" = gear 2 and "gear" = gear 3), torque T₁ (N m), speed Ω₂ (rad/s),
    parametric (static). State (θ₁, θ₂, θ₄, θ̇₁, θ̇₂, θ̇₄)."""

    inertia: Float[Array, "4"]
    base_radius: Float[Array, "2"]
    shaft_stiffness: Float[Array, "2"]
    shaft_damping: Float[Array, "2"]
    ground_damping: Float[Array, "2"]
    errors: tuple
    torque: Float[Array, ""]
    speed: Float[Array, ""]
    teeth: tuple[int, int] = eqx.field(static=True)
    parametric: bool = eqx.field(static=True)

    def __init__(self, inertia, base_radius, teeth, shaft_stiffness, shaft_damping, errors=(), torque=0.0, speed=1.0,
                 ground_damping=(0.0, 0.0), parametric=True):
        check_positive("drive.inertia", inertia)
        check_positive("drive.base_radius", base_radius)
        check_positive("drive.shaft_stiffness", shaft_stiffness)
        check_positive("drive.shaft_damping", shaft_damping, allow_zero=True)
        check_positive("drive.ground_damping", ground_damping, allow_zero=True)
        check_positive("drive.speed", speed)
        self.inertia = jnp.asarray(inertia, dtype=float)
        self.base_radius = jnp.asarray(base_radius, dtype=float)
        self.teeth = (int(teeth[0]), int(teeth[1]))
        self.shaft_stiffness = jnp.asarray(shaft_stiffness, dtype=float)
        self.shaft_damping = jnp.asarray(shaft_damping, dtype=float)
        self.ground_damping = jnp.asarray(ground_damping, dtype=float)
        self.errors = tuple(errors)
        self.torque = jnp.asarray(torque, dtype=float)
        self.speed = jnp.asarray(speed, dtype=float)
        self.parametric = bool(parametric)

    @property
    def speeds(self) -> Float[Array, "2"]:
        """Nominal speeds of gears 2 and 3 (rad/s, each in its own sense)."""
        return jnp.stack([self.speed, self.speed * self.teeth[0] / self.teeth[1]])

    @property
    def mesh_frequency(self):
        return self.teeth[0] * self.speed / (2 * jnp.pi)

    def constraint(self, t) -> tuple[Float[Array, ""], Float[Array, ""]]:
        """(a(t), b(t)) of θ₃ = a + b θ₂."""
        r2, r3 = self.base_radius
        w2, w3 = self.speeds
        e2, d2 = _series(self.errors, "pinion", w2 * t)
        e3, d3 = _series(self.errors, "gear", w3 * t)
        p = 1.0 if self.parametric else 0.0
        den = r3 + p * d3
        return -(e2 + e3) / den, (r2 - p * d2) / den

    def _constraint_derivatives(self, t):
        """(a, b), (ȧ, ḃ), (ä, b̈) by forward-mode differentiation in time."""
        first = lambda s: jax.jvp(self.constraint, (s,), (jnp.ones_like(s),))
        (ab, dab), (_, d2ab) = jax.jvp(first, (t,), (jnp.ones_like(t),))
        return ab, dab, d2ab

    def _gear3(self, t, y):
        """(θ₃, θ̇₃, θ̈₃ without the θ̈₂ term) and the constraint quantities."""
        (a, b), (da, db), (d2a, d2b) = self._constraint_derivatives(jnp.asarray(t, dtype=float))
        th2, v2 = y[1], y[4]
        return a + b * th2, da + db * th2 + b * v2, d2a + d2b * th2 + 2 * db * v2, b

    def __call__(self, t, y, args=None):
        th1, th2, th4, v1, v2, v4 = y
        i1, i2, i3, i4 = self.inertia
        k1, k2 = self.shaft_stiffness
        c1, c2 = self.shaft_damping
        g1, g4 = self.ground_damping
        r2, r3 = self.base_radius
        th3, v3, acc3_rest, b = self._gear3(t, y)
        shaft1 = k1 * (th2 - th1) + c1 * (v2 - v1)
        shaft2 = k2 * (th3 - th4) + c2 * (v3 - v4)
        acc1 = (self.torque + shaft1 - g1 * v1) / i1
        acc2 = -(i3 * b * acc3_rest + shaft1 + b * shaft2) / (i2 + b**2 * i3)
        acc4 = (-self.torque * r3 / r2 + shaft2 - g4 * v4) / i4
        return jnp.stack([v1, v2, v4, acc1, acc2, acc4])

    def initial_state(self):
        """Static equilibrium of the nominal constraint (θ₃ = R₂θ₂/R₃), with θ₂ = 0 (the rigid rotation is free)."""
        k1, k2 = self.shaft_stiffness
        r2, r3 = self.base_radius
        th1 = self.torque / k1
        th4 = -self.torque * r3 / (r2 * k2)
        return jnp.stack([th1, 0.0 * th1, th4, 0.0 * th1, 0.0 * th1, 0.0 * th1])

    def at_mean_stiffness(self, stiffness=None):
        return eqx.tree_at(lambda m: m.errors, self, ())

    def channels(self, t, y):
        acc = jax.vmap(self)(t, y)
        th3, v3, acc3_rest, b = jax.vmap(self._gear3)(t, y)
        acc3 = acc3_rest + b * acc[:, 4]
        k2, c2 = self.shaft_stiffness[1], self.shaft_damping[1]
        mesh_force = (self.inertia[2] * acc3 + k2 * (th3 - y[:, 2]) + c2 * (v3 - y[:, 5])) / self.base_radius[1]
        q = {"inertia0": (y[:, 0], y[:, 3], acc[:, 3]), "inertia1": (y[:, 1], y[:, 4], acc[:, 4]),
             "inertia2": (th3, v3, acc3), "inertia3": (y[:, 2], y[:, 5], acc[:, 5])}
        out = {}
        for name, (a, v, ac) in q.items():
            out[f"{name}_angle"], out[f"{name}_angular_velocity"], out[f"{name}_angular_acceleration"] = a, v, ac
        out["shaft1_twist"], out["shaft1_twist_rate"] = y[:, 1] - y[:, 0], y[:, 4] - y[:, 3]
        out["shaft2_twist"], out["shaft2_twist_rate"] = th3 - y[:, 2], v3 - y[:, 5]
        out["dynamic_mesh_force"] = mesh_force
        return out


def four_inertia_drive(inertia, base_radius, teeth, shaft_stiffness, shaft_damping, mesh_stiffness, errors=(),
                       torque=0.0, speed=1.0, ground_damping=(0.0, 0.0), mesh_damping_ratio=0.0,
                       parametric=True) -> TorsionalTrain:
    """Lees et al.'s finite-mesh-stiffness form as a :class:`TorsionalTrain`: motor (0) – gear 2 (1) = gear 3 (2) –
    load (3). ``mesh_stiffness`` is a constant k_t (N/m) or any stiffness with ``contacts``; the motor's and the
    load's speed–torque slopes are dampers to ground. Same arguments as :class:`ApproximateConstraintDrive`."""
    r2, r3 = jnp.asarray(base_radius, dtype=float)
    stiffness = (mesh_stiffness if isinstance(mesh_stiffness, AbstractMeshStiffness)
                 else ConstantStiffness(mesh_stiffness))
    mesh = MeshInterface(stiffness, teeth[1] / teeth[0], 0.0, errors)
    stage = MeshStage(mesh, base_radius, (1, 2), teeth[0], mesh_damping_ratio)
    k1, k2 = jnp.asarray(shaft_stiffness, dtype=float)
    c1, c2 = jnp.asarray(shaft_damping, dtype=float)
    g1, g4 = jnp.asarray(ground_damping, dtype=float)
    torque = jnp.asarray(torque, dtype=float)
    torques = jnp.stack([torque, 0.0 * torque, 0.0 * torque, -torque * r3 / r2])
    return TorsionalTrain(inertia, ((0, 1), (2, 3), (0, -1), (3, -1)), jnp.stack([k1, k2, 0.0, 0.0]),
                          jnp.stack([c1, c2, g1, g4]), (stage,), torques, speed, parametric)


#: Boiler-feed-pump drive of Lees et al.'s example. The paper gives the speeds (45 Hz and 22.7 Hz) and the error
#: amplitudes only; the rest is chosen by jgear [not from the paper]: N₂ = 57, N₃ = 113 teeth (45·57/113 = 22.70 Hz),
#: module 6 mm (base radii 0.1607/0.3186 m), inertias motor 50, gears 2 and 8, pump 5 kg m², shafts 2e6 and 1e6
#: N m/rad with 40 N m s/rad of damping each, motor and pump slopes 2e3 and 1e3 N m s/rad, 5 kN m drive torque; for
#: the finite form a mesh stiffness of 2e9 N/m with 3 % mesh damping. Its torsional modes: 65 Hz (ζ 0.23, the motor
#: slope) and 125 Hz (ζ 0.018), and the mesh mode at 1,145 Hz in the finite form.
BOILER_FEED_PUMP = dict(
    inertia=(50.0, 2.0, 8.0, 5.0), teeth=(57, 113), module=6e-3, pressure_angle_deg=20.0,
    shaft_stiffness=(2e6, 1e6), shaft_damping=(40.0, 40.0), ground_damping=(2e3, 1e3), torque=5e3, speed_hz=45.0,
    mesh_stiffness=2e9, mesh_damping_ratio=0.03,
)


def boiler_feed_pump_errors(base_radius, teeth) -> tuple[FourierGearError, FourierGearError]:
    """The gear errors of Lees et al.'s example: α₁ = 0.01 rad, α_N = 0.001 rad and α_i = 0.0001 rad for 1 < i < N
    (tooth phase), β = 0, on both gears, as displacements along the line of action (a = α r_b / N)."""
    out = []
    for member, r, n in zip(MEMBERS, base_radius, teeth):
        alphas = np.full(n, 1e-4)
        alphas[0], alphas[-1] = 1e-2, 1e-3
        out.append(FourierGearError.from_tooth_phase(member, tuple(range(1, n + 1)), alphas, np.zeros(n), r, n))
    return tuple(out)


def boiler_feed_pump(form: str = "constraint", parametric: bool = True):
    """The boiler-feed-pump example of Lees, Friswell & Litak 2011: ``form`` "constraint"
    (:class:`ApproximateConstraintDrive`) or "finite" (:func:`four_inertia_drive`), with the parametric terms on or
    off."""
    p = BOILER_FEED_PUMP
    rb = tuple(0.5 * p["module"] * z * float(np.cos(np.radians(p["pressure_angle_deg"]))) for z in p["teeth"])
    errors = boiler_feed_pump_errors(rb, p["teeth"])
    common = dict(inertia=p["inertia"], base_radius=rb, teeth=p["teeth"], shaft_stiffness=p["shaft_stiffness"],
                  shaft_damping=p["shaft_damping"], errors=errors, torque=p["torque"],
                  speed=2 * np.pi * p["speed_hz"], ground_damping=p["ground_damping"], parametric=parametric)
    if form == "constraint":
        return ApproximateConstraintDrive(**common)
    if form == "finite":
        return four_inertia_drive(mesh_stiffness=p["mesh_stiffness"], mesh_damping_ratio=p["mesh_damping_ratio"],
                                  **common)
    raise ValueError(f"form: 'constraint' or 'finite', got {form!r}")
