"""Torsional gear pair in the line-of-action coordinate with backlash (as in *Influence of Tooth Profile
Errors on the Dynamic Characteristics of Spur Gear Transmission Systems*).

    m_e ẍ + c_m ẋ + k(θ) f(x, b) = F_m − m_e ë,   x = r_b1 θ₁ − r_b2 θ₂ − e,

with m_e = I₁I₂ / (I₁ r_b2² + I₂ r_b1²), c_m = 2ξ√(k̄ m_e), f the backlash function, e the gear-error excitation
(functions of the gear angles, here at the nominal angle θ = Ω₁t) and F_m = T₁ / r_b1. The dynamic transmission
error is DTE = x + e.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._base import AbstractSingleMeshModel, check_positive, step_time
from ._mesh_interface import MeshInterface


class TorsionalPair(AbstractSingleMeshModel):
    """Args: mesh (MeshInterface), inertia (I₁, I₂) kg m², base_radius (r_b1, r_b2) m, load F_m (N), speed Ω₁
    (rad/s), damping_ratio ξ."""

    mesh: MeshInterface
    inertia: Float[Array, "2"]
    base_radius: Float[Array, "2"]
    load: Float[Array, ""]
    speed: Float[Array, ""]
    damping_ratio: Float[Array, ""]
    teeth: int = eqx.field(static=True)

    def __init__(self, mesh, inertia, base_radius, load, speed, damping_ratio=0.05, teeth=23):
        check_positive("pair.inertia", inertia)
        check_positive("pair.base_radius", base_radius)
        check_positive("operating.speed", speed)
        check_positive("operating.mesh_damping_ratio", damping_ratio, allow_zero=True)
        self.mesh = mesh
        self.inertia = jnp.asarray(inertia, dtype=float)
        self.base_radius = jnp.asarray(base_radius, dtype=float)
        self.load = jnp.asarray(load, dtype=float)
        self.speed = jnp.asarray(speed, dtype=float)
        self.damping_ratio = jnp.asarray(damping_ratio, dtype=float)
        self.teeth = int(teeth)

    @property
    def equivalent_mass(self) -> Float[Array, ""]:
        i1, i2 = self.inertia
        r1, r2 = self.base_radius
        return i1 * i2 / (i1 * r2**2 + i2 * r1**2)

    @property
    def mesh_damping(self) -> Float[Array, ""]:
        return 2.0 * self.damping_ratio * jnp.sqrt(self.mesh.mean_stiffness() * self.equivalent_mass)

    @property
    def mesh_frequency(self):
        return self.teeth * self.speed / (2.0 * jnp.pi)

    def __call__(self, t, y, args=None):
        t = step_time(t, args)
        x, v = y[0], y[1]
        theta = self.speed * t
        _, _, d2e = self.mesh.excitation(theta)
        force = self.mesh.force(theta, x, v, self.mesh_damping)
        a = (self.load - force) / self.equivalent_mass - d2e * self.speed**2
        return jnp.stack([v, a])

    def initial_state(self):
        return jnp.stack([self.load / self.mesh.stiffness(jnp.zeros(())) + self.mesh.half_backlash, 0.0])

    def channels(self, t, y):
        theta = self.speed * t
        e, de, _ = self.mesh.excitation(theta)
        x, v = y[:, 0], y[:, 1]
        acc = jax.vmap(self)(t, y)[:, 1]
        return {
            "dte": x + e,
            "dte_velocity": v + de * self.speed,
            "relative_acceleration": acc,
            "dynamic_mesh_force": self.mesh.force(theta, x, v, self.mesh_damping),
        }
