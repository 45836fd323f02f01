"""Compound transmission stiffness of a gear–shaft system and the lever–laser twist measurement (after *Mesh
Stiffness and Dynamics of Pitted Helical Gears*, docs/references.md).

All torsional stiffnesses are in N·m/rad and referred to the driving (pinion) shaft. A torque T₁ on the driving
shaft twists it by θ₁ = T₁/k₁, the mesh by θ_pg = T₁/k_n (pinion rotation at a fixed gear) and the driven shaft, which
carries T₂ = i T₁, by θ₂ = i T₁/k₂; seen from the input the driven-shaft twist counts i θ₂ (i = z₂/z₁), so

    θ_total = θ₁ + θ_pg + i θ₂,   1/k_total = 1/k₁ + 1/k_n + i²/k₂,

with the torsional mesh stiffness k_n = r_b1² k (k the rectilinear mesh stiffness along the transverse line of
action, N/m) and the shaft stiffness k = G J / L, J = π D⁴/32 (solid round shaft).

The paper also writes a solid pair's mesh stiffness as the *sum* k_n = k_shaft,p + k_pg + k_shaft,g; elements that
carry the same torque one after another are in series, so their compliances add (as in the formula above), not
their stiffnesses. jgear does not use the sum.

The lever–laser rig: T = F L_arm; a laser on a shaft moves its spot by ΔL on a wall at distance L_w, so the shaft
turns by θ = arctan(ΔL / L_w) ≈ ΔL / L_w; with the four sensors s1…s4 (s1, s2 on the driving shaft, s3, s4 on the
driven shaft) the paper's total twist is θ_total = (θ_s1 − θ_s2) + i (θ_s3 − θ_s4) and k_total = T / θ_total.
That sum holds the two shaft twists only: it includes the mesh twist when s2 and s3 see the *same* side of the mesh
(θ_s2 = i θ_s3 kinematically, no mesh deflection between them), e.g. s2 on the pinion body and s3 referred
through the mesh; with s2 on the pinion and s3 on the gear the mesh twist θ_s2 − i θ_s3 must be added
(``include_mesh=True``).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..errors import GeometryError


def torsional_mesh_stiffness(base_radius: Float[ArrayLike, ""],
                             stiffness: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """k_n = r_b² k: torsional (N·m/rad) from rectilinear (N/m) mesh stiffness, r_b the pinion base radius (m)."""
    return jnp.asarray(base_radius) ** 2 * jnp.asarray(stiffness)


def shaft_torsional_stiffness(
    shear_modulus: Float[ArrayLike, ""], diameter: Float[ArrayLike, ""], length: Float[ArrayLike, ""], bore: float = 0.0
) -> Float[Array, ""]:
    """k = G J / L (N·m/rad) of a round shaft of diameter D and length L (m), J = π (D⁴ − d⁴)/32 for a bore d."""
    for name, v in (("diameter", diameter), ("length", length), ("shear_modulus", shear_modulus)):
        try:
            bad = not float(v) > 0.0
        except TypeError:  # traced
            bad = False
        if bad:
            raise GeometryError(f"shaft.{name}: must be > 0, got {float(v)!r}")
    J = math.pi * (jnp.asarray(diameter) ** 4 - bore**4) / 32.0
    return jnp.asarray(shear_modulus) * J / jnp.asarray(length)


def compound_stiffness(
    driving_shaft: Float[ArrayLike, "..."],
    mesh: Float[ArrayLike, "..."],
    driven_shaft: Float[ArrayLike, "..."],
    ratio: Float[ArrayLike, ""],
) -> Float[Array, "..."]:
    """1/k_total = 1/k₁ + 1/k_n + i²/k₂ (torsional stiffnesses in N·m/rad, i = z₂/z₁), referred to the input shaft."""
    k1, kn, k2 = (jnp.asarray(v) for v in (driving_shaft, mesh, driven_shaft))
    return 1.0 / (1.0 / k1 + 1.0 / kn + jnp.asarray(ratio) ** 2 / k2)


def twist_angles(torque, driving_shaft, mesh, driven_shaft, ratio) -> tuple[Array, Array, Array, Array]:
    """(θ₁, θ_pg, θ₂, θ_total) in rad for input torque T₁ (N·m): T₁/k₁, T₁/k_n, i T₁/k₂, θ₁ + θ_pg + i θ₂."""
    T = jnp.asarray(torque)
    t1 = T / jnp.asarray(driving_shaft)
    tpg = T / jnp.asarray(mesh)
    t2 = jnp.asarray(ratio) * T / jnp.asarray(driven_shaft)
    return t1, tpg, t2, t1 + tpg + jnp.asarray(ratio) * t2


def lever_torque(force: Float[ArrayLike, "..."], arm: Float[ArrayLike, ""]) -> Float[Array, "..."]:
    """T = F L: torque (N·m) of the force F (N) on the lever of length L (m)."""
    return jnp.asarray(force) * jnp.asarray(arm)


def laser_angle(spot_shift: Float[ArrayLike, "..."], distance: Float[ArrayLike, ""],
                small: bool = False) -> Float[Array, "..."]:
    """θ = arctan(ΔL / L) (rad) from the laser-spot shift ΔL on a wall at distance L (m); ``small``: ΔL / L."""
    r = jnp.asarray(spot_shift) / jnp.asarray(distance)
    return r if small else jnp.arctan(r)


def measured_compound_stiffness(torque, theta_s1, theta_s2, theta_s3, theta_s4, ratio, include_mesh: bool = False):
    """(θ_total, k_total = T / θ_total) from the four sensor angles (rad) of the lever–laser rig.

    θ_total = (θ_s1 − θ_s2) + i (θ_s3 − θ_s4) (the paper's); ``include_mesh`` adds the mesh twist θ_s2 − i θ_s3
    (sensors s2 on the pinion, s3 on the gear), giving θ_s1 − i θ_s4.
    """
    i = jnp.asarray(ratio)
    total = (jnp.asarray(theta_s1) - theta_s2) + i * (jnp.asarray(theta_s3) - theta_s4)
    if include_mesh:
        total = total + (jnp.asarray(theta_s2) - i * theta_s3)
    return total, jnp.asarray(torque) / total
