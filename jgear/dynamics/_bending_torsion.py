"""The 6-DOF bending–torsion gear pair of *Dynamic Modeling and Analysis of Cylindrical Gears
with Faults* (the cylindrical-gear fault study): {x_p, y_p, θ_p, x_g, y_g, θ_g}.

The line of action is y. With the vibratory rotations θ (the gears turn at Ω₁t + θ_p and Ω₁t/i + θ_g in their own
senses) the mesh deflection is δ = y_p + r_b1 θ_p − y_g + r_b2 θ_g (as in the study), and the mesh force
F = Σ_i k_i(θ₁) f(δ − e − g_i, b) + c_m (δ̇ − ė). Here k_i and the gear errors e are evaluated at the pinion angle
θ₁ = Ω₁t, or at its actual angle Ω₁t + θ_p with ``parametric=True`` (parametric excitation). Then

    m_p ẍ_p + (C_p ẋ)_x + (K_p x)_x = F_f          m_g ẍ_g + (C_g ẋ)_x + (K_g x)_x = −F_f
    m_p ÿ_p + (C_p ẋ)_y + (K_p x)_y = −F           m_g ÿ_g + (C_g ẋ)_y + (K_g x)_y = F
    I_p θ̈_p = T_p − r_b1 F                          I_g θ̈_g = T_g − r_b2 F

The drive and load torques are T_p = r_b1 F_m and T_g = r_b2 F_m. The supports are 2×2 stiffness and damping matrices
per member, including the cross-coupled k_xy, k_yx, c_xy, c_yx. The tooth friction is F_f = μ λ F, with
λ = Σ k_i sign(s_i) / Σ k_i the load-weighted sign of the sliding direction: it changes at the pitch point, where s
is the contact's local angle.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .._members import MEMBERS
from ._base import AbstractSingleMeshModel, check_positive, step_time
from ._mesh_interface import MeshInterface


def _support(value) -> Float[Array, "2 2 2"]:
    """Support matrices per member (member, i, j) from a scalar, a (2,) per member, a (2, 2) or a (2, 2, 2)."""
    v = jnp.asarray(value, dtype=float)
    if v.ndim == 0:
        v = jnp.stack([v, v])
    if v.ndim == 1:
        return v[:, None, None] * jnp.eye(2)
    if v.ndim == 2:
        return jnp.stack([v, v])
    return v


class BendingTorsionPair(AbstractSingleMeshModel):
    """Args: mesh (MeshInterface), mass (m_p, m_g) kg, inertia (I_p, I_g) kg m², base_radius (r_b1, r_b2) m,
    support_stiffness / support_damping (N/m, N s/m: scalar, per member, 2×2 or per member 2×2), load F_m (N),
    speed Ω₁ (rad/s), damping_ratio ξ of the mesh, friction coefficient μ, teeth z₁ (static)."""

    mesh: MeshInterface
    mass: Float[Array, "2"]
    inertia: Float[Array, "2"]
    base_radius: Float[Array, "2"]
    support_stiffness: Float[Array, "2 2 2"]
    support_damping: Float[Array, "2 2 2"]
    load: Float[Array, ""]
    speed: Float[Array, ""]
    damping_ratio: Float[Array, ""]
    friction: Float[Array, ""]
    teeth: int = eqx.field(static=True)
    parametric: bool = eqx.field(static=True)

    def __init__(self, mesh, mass, inertia, base_radius, support_stiffness, support_damping, load, speed,
                 damping_ratio=0.05, friction=0.0, teeth=23, parametric=False):
        check_positive("pair.mass", mass)
        check_positive("pair.inertia", inertia)
        check_positive("pair.base_radius", base_radius)
        check_positive("support.stiffness", jnp.diagonal(_support(support_stiffness), axis1=-2, axis2=-1))
        check_positive("support.damping", jnp.diagonal(_support(support_damping), axis1=-2, axis2=-1), allow_zero=True)
        check_positive("operating.speed", speed)
        check_positive("operating.mesh_damping_ratio", damping_ratio, allow_zero=True)
        check_positive("operating.friction_coefficient", friction, allow_zero=True)
        self.mesh = mesh
        self.mass = jnp.asarray(mass, dtype=float)
        self.inertia = jnp.asarray(inertia, dtype=float)
        self.base_radius = jnp.asarray(base_radius, dtype=float)
        self.support_stiffness = _support(support_stiffness)
        self.support_damping = _support(support_damping)
        self.load = jnp.asarray(load, dtype=float)
        self.speed = jnp.asarray(speed, dtype=float)
        self.damping_ratio = jnp.asarray(damping_ratio, dtype=float)
        self.friction = jnp.asarray(friction, dtype=float)
        self.teeth = int(teeth)
        self.parametric = bool(parametric)

    @property
    def state_dependent_mesh(self) -> bool:
        return self.parametric

    @property
    def mesh_frequency(self):
        return self.teeth * self.speed / (2.0 * jnp.pi)

    @property
    def equivalent_mass(self) -> Float[Array, ""]:
        """Torsional equivalent mass along the line of action, m_e = 1 / (r_b1²/I_p + r_b2²/I_g)."""
        r1, r2 = self.base_radius
        return 1.0 / (r1**2 / self.inertia[0] + r2**2 / self.inertia[1])

    @property
    def mesh_damping(self) -> Float[Array, ""]:
        return 2.0 * self.damping_ratio * jnp.sqrt(self.mesh.mean_stiffness() * self.equivalent_mass)

    def _angles(self, t, q):
        """Pinion angle at which the mesh is evaluated: nominal Ω₁t (the study's k_m(t)), or the actual Ω₁t + θ_p
        (``parametric``). The vibratory angle is ~δ/r_b (1e-4 rad against a 0.27 rad pitch), so the two differ
        little; but with the actual angle the engagement instants depend on the state, and gradients through an
        adaptive solver then miss the sensitivity of those jump times (discretise-then-differentiate). Use the
        nominal angle when differentiating."""
        return self.speed * t + (q[2] if self.parametric else 0.0)

    def _deflection(self, t, q, qd):
        r1, r2 = self.base_radius
        theta_p = self._angles(t, q)
        e, de, _ = self.mesh.excitation(theta_p)
        delta = q[1] + r1 * q[2] - q[4] + r2 * q[5]
        rate = qd[1] + r1 * qd[2] - qd[4] + r2 * qd[5]
        return theta_p, delta - e, rate - de * (self.speed + (qd[2] if self.parametric else 0.0))

    def forces(self, t, q, qd):
        """(mesh force F, friction force F_f) in N."""
        theta_p, defl, rate = self._deflection(t, q, qd)
        force, sign = self.mesh.force_and_sliding(theta_p, defl, rate, self.mesh_damping)
        return force, self.friction * sign * force

    def __call__(self, t, y, args=None):
        t = step_time(t, args)
        q, qd = y[:6], y[6:]
        force, fric = self.forces(t, q, qd)
        r1, r2 = self.base_radius
        xy = jnp.stack([q[0:2], q[3:5]])  # (member, [x, y])
        vxy = jnp.stack([qd[0:2], qd[3:5]])
        support = (jnp.einsum("mij,mj->mi", self.support_stiffness, xy)
                   + jnp.einsum("mij,mj->mi", self.support_damping, vxy))
        ext = jnp.array([[fric, -force], [-fric, force]])
        acc_xy = (ext - support) / self.mass[:, None]
        acc_p = (r1 * self.load - r1 * force) / self.inertia[0]
        acc_g = (r2 * self.load - r2 * force) / self.inertia[1]
        qdd = jnp.stack([acc_xy[0, 0], acc_xy[0, 1], acc_p, acc_xy[1, 0], acc_xy[1, 1], acc_g])
        return jnp.concatenate([qd, qdd])

    def initial_state(self):
        """Static equilibrium under F_m at the mesh stiffness of t = 0 (the rotations carry the mesh deflection)."""
        f = self.load
        ext = jnp.array([[0.0, -f], [0.0, f]])
        xy = jnp.linalg.solve(self.support_stiffness, ext[..., None])[..., 0]
        delta = f / self.mesh.stiffness(jnp.zeros(())) + self.mesh.half_backlash
        theta_p = (delta - xy[0, 1] + xy[1, 1]) / self.base_radius[0]
        q = jnp.stack([xy[0, 0], xy[0, 1], theta_p, xy[1, 0], xy[1, 1], 0.0])
        return jnp.concatenate([q, jnp.zeros(6)])

    def channels(self, t, y):
        q, qd = y[:, :6], y[:, 6:]
        acc = jax.vmap(self)(t, y)[:, 6:]
        force, fric = jax.vmap(self.forces)(t, q, qd)
        _, defl, _ = jax.vmap(self._deflection)(t, q, qd)
        theta_p = jax.vmap(self._angles)(t, q)
        e, _, _ = self.mesh.excitation(theta_p)
        out = {"dte": defl + e, "dynamic_mesh_force": force, "friction_force": fric}
        for m, name in enumerate(MEMBERS):
            for k, axis in enumerate(("x", "y")):
                i = 3 * m + k
                out[f"{name}_{axis}_displacement"] = q[:, i]
                out[f"{name}_{axis}_velocity"] = qd[:, i]
                out[f"{name}_{axis}_acceleration"] = acc[:, i]
            out[f"{name}_angular_acceleration"] = acc[:, 3 * m + 2]
        return out
