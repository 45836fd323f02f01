"""The mesh as the dynamic models see it: stiffness per contact, flank gaps, backlash and transmission-error
excitation, all as functions of the gears' angles.

The mesh force of a dynamic transmission error δ (m along the line of action) at pinion angle θ is
F = Σ_i k_i(θ) f(δ − e(θ), b, g_i(θ)) + c_m δ̇, with k_i, g_i the stiffness and drive-flank gap of every contact
(tooth pair × slice; a healthy or faulty :class:`~jgear.stiffness.MeshStiffnessTable`, or a constant), e the
gear-error excitation (:class:`~jgear.dynamics.FourierGearError` of each member, at its own angle) and f the contact
function of half backlash b: f = x − b − g for x > b + g (drive flank, each pair on its own once the approach
exceeds its gap), 0 in between, x + b for x < −b (contact on the back flank, whose profile errors are not modelled).
Each contact is unilateral: a pair whose gap exceeds the approach carries no load (it does not pull the teeth
together). With b = 0 and no gaps the mesh never separates.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..stiffness import AbstractMeshStiffness
from ..stiffness import ConstantStiffness as ConstantStiffness


def backlash(x: Float[ArrayLike, "..."], half: Float[ArrayLike, ""],
             gap: Float[ArrayLike, "..."] = 0.0) -> Float[Array, "..."]:
    """f(x, b, g): the elastic deflection of one contact (m) at approach x with half backlash b ≥ 0 and a drive-flank
    gap g (a profile deviation): x − b − g on the drive flank, x + b on the back flank, 0 in between. Before, a gap
    entered as f(x − g, b), which with b = 0 let a pair whose gap exceeds the approach pull in tension (at a 15 µm tip
    error the whole mesh force of the 23/84 pair dipped to −0.8 F_m)."""
    x = jnp.asarray(x)
    return jnp.maximum(x - half - gap, 0.0) + jnp.minimum(x + half, 0.0)


class MeshInterface(eqx.Module):
    """Stiffness (``contacts(θ)``), half backlash (m), gear errors (tuple of FourierGearError) and the gear ratio."""

    stiffness: AbstractMeshStiffness
    half_backlash: Float[Array, ""]
    errors: tuple
    mean: Float[Array, ""] | None
    ratio: float = eqx.field(static=True)  # z₂ / z₁

    def __init__(self, stiffness, ratio: float, half_backlash=0.0, errors=(), mean=None):
        self.stiffness = stiffness
        self.ratio = float(ratio)
        self.half_backlash = jnp.asarray(half_backlash, dtype=float)
        self.errors = tuple(errors)
        self.mean = mean

    def excitation(
        self, theta: Float[ArrayLike, "..."]
    ) -> tuple[Float[Array, "..."], Float[Array, "..."], Float[Array, "..."]]:
        """(e, de/dθ, d²e/dθ²) of the gear errors at pinion angle θ (the gear turns at θ/ratio), m and m/rad^n."""
        theta = jnp.asarray(theta, dtype=float)
        e = de = d2e = jnp.zeros_like(theta)
        for err in self.errors:
            scale = 1.0 if err.member == "pinion" else 1.0 / self.ratio
            phi = theta * scale
            e = e + err(phi)
            de = de + err.derivative(phi) * scale
            d2e = d2e + err.second_derivative(phi) * scale**2
        return e, de, d2e

    def member_excitation(
        self, pinion_angle, gear_angle
    ) -> tuple[Float[Array, "..."], Float[Array, "..."], Float[Array, "..."]]:
        """(e, ∂e/∂φ_p, ∂e/∂φ_g) of the gear errors with each member at its own angle (rad): the form a model
        needs when the gears' actual angles are not locked together (Lees et al.'s parametric terms)."""
        pinion_angle = jnp.asarray(pinion_angle, dtype=float)
        e = dp = dg = jnp.zeros(jnp.broadcast_shapes(jnp.shape(pinion_angle), jnp.shape(gear_angle)))
        for err in self.errors:
            phi = pinion_angle if err.member == "pinion" else jnp.asarray(gear_angle, dtype=float)
            e = e + err(phi)
            if err.member == "pinion":
                dp = dp + err.derivative(phi)
            else:
                dg = dg + err.derivative(phi)
        return e, dp, dg

    def force(self, theta, deflection, rate, damping) -> Float[Array, "..."]:
        """Mesh force (N) for the deflection δ − e and its rate, with mesh damping c_m (N s/m)."""
        return self.force_and_sliding(theta, deflection, rate, damping)[0]

    def force_and_sliding(self, theta, deflection, rate, damping) -> tuple[Float[Array, "..."], Float[Array, "..."]]:
        """(mesh force F in N, λ = Σ k_i sign(s_i) / Σ k_i the load-weighted sign of the sliding direction, s_i the
        contact's local angle from its pitch point; λ = 0 for a stiffness without contact geometry), from one
        evaluation of the contacts."""
        k, gap = self.stiffness.contacts(theta)
        elastic = (k * backlash(deflection[..., None, None], self.half_backlash, gap)).sum((-1, -2))
        in_contact = jnp.abs(deflection) > self.half_backlash
        force = elastic + jnp.where(in_contact, damping * rate, 0.0)
        s = jnp.sign(self.stiffness.local_angles(theta))
        total = k.sum((-1, -2))
        return force, (k * s).sum((-1, -2)) / jnp.where(total > 0, total, 1.0)

    def sliding_sign(self, theta) -> Float[Array, "..."]:
        """λ alone (see :meth:`force_and_sliding`)."""
        zero = jnp.zeros(jnp.shape(theta))
        return self.force_and_sliding(theta, zero, zero, 0.0)[1]

    def jump_times(self, speed, t1: float):
        """Times in (0, t1) where the stiffness jumps (tooth engagement) at the nominal pinion angle Ω t (s; NumPy,
        concrete: compute them outside jit and pass them as a stepping's ``jump_ts``)."""
        speed = float(speed)
        return self.stiffness.jump_angles(speed * float(t1)) / speed

    def mean_stiffness(self, n: int = 4096) -> Float[Array, ""]:
        """Mean stiffness over a pinion revolution (N/m; midpoint rule on n angles), or the cached ``mean``."""
        if self.mean is not None:
            return self.mean
        theta = (jnp.arange(n) + 0.5) * (2.0 * jnp.pi / n)
        return self.stiffness(theta).mean()

    def with_mean(self) -> "MeshInterface":
        """The same mesh with its mean stiffness computed once (a model's mesh damping c_m = 2ξ√(k̄ m_e) needs it at
        every step; :func:`prepare` does this before a solve)."""
        return eqx.tree_at(lambda m: m.mean, self, self.mean_stiffness(), is_leaf=lambda x: x is None)


def prepare(model):
    """``model`` with the mean stiffness of each of its meshes cached (evaluated once, not at every step)."""
    import jax

    is_mesh = lambda x: isinstance(x, MeshInterface)
    return jax.tree_util.tree_map(lambda x: x.with_mean() if is_mesh(x) and x.mean is None else x, model,
                                  is_leaf=is_mesh)
