"""A tabulated mesh with an overall stiffness scale and a varying centre distance (eccentricity, runout).

A gear whose geometric centre is offset by A from its axis moves its teeth by A cos(θ_m + φ) along the line of
action (the transmission error of :func:`jgear.dynamics.eccentricity`, given to the mesh interface as a gear error)
and by Δa = A sin(θ_m + φ) along the line of centres. A larger centre distance shortens the path of contact at the
approach end, where the line of action meets the gear's tip circle: every pair engages Δa / (r_b1 sin α_t) of pinion
angle later (Δa at the pair's nominal engagement) (:meth:`jgear.stiffness.MeshStiffnessTable.contacts`'s
``start_shift``), while the end of contact at the
pinion tip stays. This once-per-revolution change of the contact ratio modulates the mesh stiffness and puts
sidebands at the eccentric member's shaft order around the mesh harmonics; the transmission error alone, at one order
of the shaft, is absorbed by the free rotation and barely reaches the bearings. The change of the operating pressure
angle (second order in A / a) is neglected.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..stiffness import AbstractMeshStiffness, MeshStiffnessTable
from ._gear_errors import FourierGearError


class ModulatedMesh(AbstractMeshStiffness):
    """``scale`` · the contacts of ``table`` with the centre distance changed by ``centre_offset`` (a constant, m)
    plus ``centre_distance`` (a :class:`~jgear.dynamics.FourierGearError` of its member's angle, m). ``factor`` =
    1 / (r_b1 sin α_t) (1/m); ``ratio`` = z₂/z₁ (static). Scale 1 and no centre-distance change are the table
    itself."""

    table: MeshStiffnessTable
    scale: Float[Array, ""]
    centre_distance: FourierGearError
    centre_offset: Float[Array, ""]
    factor: Float[Array, ""]
    ratio: float = eqx.field(static=True)

    def __init__(self, table, scale=1.0, centre_distance=None, factor=None, ratio: float = 1.0, centre_offset=0.0):
        self.table = table
        self.scale = jnp.asarray(scale, dtype=float)
        self.centre_offset = jnp.asarray(centre_offset, dtype=float)
        if centre_distance is None:
            centre_distance = FourierGearError("pinion", (1,), jnp.zeros(1))
        self.centre_distance = centre_distance
        if factor is None:
            p = table.mesh.pair
            factor = 1.0 / (p.base_radius[0] * jnp.sin(p.transverse_pressure_angle))
        self.factor = jnp.asarray(factor, dtype=float)
        self.ratio = float(ratio)

    def start_shift(self, theta: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """The engagement delay (rad of pinion angle) of a pair that nominally engages at pinion angle θ."""
        theta = jnp.asarray(theta, dtype=float)
        phi = theta if self.centre_distance.member == "pinion" else theta / self.ratio
        return self.factor * (self.centre_offset + self.centre_distance(phi))

    def contacts(self, theta):
        k, gap = self.table.contacts(theta, self.start_shift)
        return self.scale * k, gap

    def local_angles(self, theta):
        return self.table.local_angles(theta)

    def jump_angles(self, theta_max: float):
        """The nominal engagement angles (the modulation moves them by less than a solver step or two)."""
        return self.table.jump_angles(theta_max)

    def __call__(self, theta):
        k, _ = self.contacts(theta)
        return self.table.mesh.direction_factor * k.sum((-1, -2))
