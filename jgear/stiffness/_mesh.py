"""Tooth-pair and total mesh stiffness of a gear pair over the pinion angle.

A tooth pair is the series connection of the pinion tooth (bending, shear, axial, foundation), the Hertz
contact and the gear tooth: 1/k = 1/k_h + Σ_{pinion, gear} (1/k_b + 1/k_s + 1/k_a + 1/k_f). The mesh stiffness
is the sum over the pairs in contact. Pair n (any integer) is pinion tooth n mod z₁ against gear tooth n mod z₂
and is at its pitch point at pinion angle θ = 2πn/z₁, so the local angle is θ_loc = θ − 2πn/z₁ and the pair is in
contact for θ_start ≤ θ_loc < θ_end (``GearPair.contact_window``).

Helical pairs are cut into ``n_slices`` transverse slices across the face; slice j (of width b/n_slices, centred
at axial position z_j) meets the line of action z_j tan β_b later, i.e. at θ_loc − z_j tan β_b / r_b1. With β = 0
every slice coincides and the result equals the single-slice spur computation exactly. (The helical refinements of
seed 001 — load-dependent Hertz stiffness, the multi-tooth foundation correction and the cos²β_b axial-force
factor — belong to the helical issue and are not applied here.)
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float, Int

from ..geometry import GearPair
from ._foundation import AbstractFoundation, SainsotFoundation
from ._quadrature import gauss_legendre
from ._tooth import tooth_compliance


def candidate_pairs(theta, start, pitch, max_pairs: int):
    """(θ_loc, n) of the ``max_pairs`` most recently engaged pairs at pinion angle θ.

    Pair n engages at θ = start + n·pitch; the newest is n = ⌊(θ − start)/pitch⌋, and θ_loc = θ − n·pitch.
    """
    theta = jnp.asarray(theta, dtype=float)
    newest = jnp.floor((theta - start) / pitch).astype(int)
    n = newest[..., None] - jnp.arange(max_pairs)
    return theta[..., None] - n * pitch, n


class ToothCompliance(eqx.Module):
    """Compliances of the teeth of a pair (m/N); trailing axis: (pinion, gear)."""

    bending: Float[Array, "... 2"]
    shear: Float[Array, "... 2"]
    axial: Float[Array, "... 2"]
    foundation: Float[Array, "... 2"]

    @property
    def total(self) -> Float[Array, "... 2"]:
        return self.bending + self.shear + self.axial + self.foundation


class PairComponents(eqx.Module):
    """Every compliance of one tooth pair (one slice) at given local angles, and the resulting stiffness."""

    teeth: ToothCompliance
    hertz: Float[Array, "..."]
    in_contact: Bool[Array, "..."]

    @property
    def stiffness(self) -> Float[Array, "..."]:
        """k = 1/(1/k_h + Σ members 1/k_tooth), N/m (regardless of contact; mask with ``in_contact``)."""
        return 1.0 / (self.hertz + self.teeth.total.sum(-1))


def hertz_compliance(young, poisson, width):
    """1/k_h = 4(1 − ν²)/(π E L): the load-independent line-contact stiffness (Yang & Lin 1987), m/N."""
    return 4.0 * (1.0 - poisson**2) / (jnp.pi * young * width)


def _max_pairs(pair: GearPair) -> int:
    try:
        eps = float(pair.total_contact_ratio)
    except (TypeError, jax.errors.ConcretizationTypeError):  # traced: fall back to a generous bound
        return 6
    return max(int(np.ceil(eps - 1e-12)), 1)


class MeshStiffness(eqx.Module):
    """Potential-energy mesh stiffness of a gear pair as a function of the pinion angle.

    Args:
        pair: the :class:`~jgear.geometry.GearPair`.
        foundation: gear-body model (default :class:`SainsotFoundation`).
        n_nodes: Gauss–Legendre nodes for the bending/shear/axial integrals (static); the default 16 agrees with
            adaptive quadrature to ~1e-10 relative (tested to 1e-6 on every component).
        n_slices: transverse slices across the face (static); 1 for spur gears.
        max_pairs: candidate pairs examined at each angle (static; default ⌈ε_γ⌉, enough by construction;
            checked inside jit with ``eqx.error_if`` when a sweep makes the contact longer).

    Example:
        >>> mesh = MeshStiffness(GearPair((23, 84), 2e-3))
        >>> theta, k, n = mesh.revolution(64)     # z₁·64 pinion angles, N/m, pairs in contact
    """

    pair: GearPair
    foundation: AbstractFoundation
    n_nodes: int = eqx.field(static=True)
    n_slices: int = eqx.field(static=True)
    max_pairs: int = eqx.field(static=True)

    def __init__(
        self,
        pair: GearPair,
        foundation: AbstractFoundation | None = None,
        n_nodes: int = 16,
        n_slices: int = 1,
        max_pairs: int | None = None,
    ):
        self.pair = pair
        self.foundation = SainsotFoundation() if foundation is None else foundation
        self.n_nodes = int(n_nodes)
        self.n_slices = int(n_slices)
        self.max_pairs = _max_pairs(pair) if max_pairs is None else int(max_pairs)

    # ---- one slice ------------------------------------------------------------------------
    @property
    def slice_width(self) -> Float[Array, ""]:
        return self.pair.face_width / self.n_slices

    @property
    def slice_offsets(self) -> Float[Array, " slices"]:
        """Pinion-angle delay z_j tan β_b / r_b1 of each slice (rad)."""
        p = self.pair
        zj = (jnp.arange(self.n_slices) + 0.5) * self.slice_width
        return zj * jnp.tan(p.base_helix_angle) / p.base_radius[0]

    def components(self, theta_loc: Float[ArrayLike, "..."], width: Float[ArrayLike, ""] | None = None) -> PairComponents:
        """All compliances of one tooth pair (a transverse slice of ``width``, default the face width) at θ_loc."""
        p = self.pair
        width = p.face_width if width is None else width
        theta_loc = jnp.asarray(theta_loc, dtype=float)
        alpha1 = p.contact_angle(theta_loc)  # (..., 2)
        alpha2, rb, rf = p.half_tooth_angle_base, p.base_radius, p.root_radius
        bend, shear, axial = tooth_compliance(alpha1, alpha2, rb, rf, p.young, p.poisson, width, self.n_nodes)
        found = self.foundation.compliance(alpha1, alpha2, rb, rf, p.root_fillet_angle, p.bore_radius, p.young, width)
        start, end = p.contact_window
        hertz = jnp.broadcast_to(hertz_compliance(p.young, p.poisson, width), theta_loc.shape)
        return PairComponents(
            ToothCompliance(bend, shear, axial, found), hertz, (theta_loc >= start) & (theta_loc < end)
        )

    def pair_stiffness(self, theta_loc: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Stiffness of one tooth pair (all slices) at local pinion angle θ_loc, zero out of contact, N/m."""
        theta_loc = jnp.asarray(theta_loc, dtype=float)
        c = self.components(theta_loc[..., None] - self.slice_offsets, self.slice_width)
        return jnp.where(c.in_contact, c.stiffness, 0.0).sum(-1)

    # ---- the whole mesh -----------------------------------------------------------------------
    def candidates(self, theta: Float[ArrayLike, "..."]) -> tuple[Float[Array, "... P"], Int[Array, "... P"]]:
        """Local angles θ_loc and pair numbers n of the ``max_pairs`` pairs that may be in contact at θ."""
        return candidate_pairs(theta, self.pair.contact_window[0], self.pair.pitch_angle[0], self.max_pairs)

    def __call__(self, theta: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Total mesh stiffness (N/m) at pinion angle θ (rad; any real, periodic in 2π for a healthy pair)."""
        theta_loc, _ = self.candidates(theta)
        k = self.pair_stiffness(theta_loc).sum(-1)
        k = eqx.error_if(
            k,
            self.engagement_span > self.max_pairs * self.pair.pitch_angle[0],
            "MeshStiffness.max_pairs: the contact lasts longer than max_pairs pitches; raise max_pairs",
        )
        return self._checked(k)

    def _checked(self, x):
        """Geometry bounds that a traced sweep may cross (the concrete checks live in ``GearPair``)."""
        p = self.pair
        x = eqx.error_if(x, p.transverse_contact_ratio < 1.0, "pair: transverse contact ratio below 1 inside a sweep")
        x = eqx.error_if(
            x, jnp.any(p.bore_radius >= p.root_radius), "pair.bore_radius: not below the root radius inside a sweep"
        )
        return x

    @property
    def engagement_span(self) -> Float[Array, ""]:
        """Pinion angle over which one tooth pair is in contact (any slice), rad: ε_γ·2π/z₁ for n_slices → ∞."""
        start, end = self.pair.contact_window
        return end - start + self.slice_offsets[-1] - self.slice_offsets[0]

    def pairs_in_contact(self, theta: Float[ArrayLike, "..."]) -> Int[Array, "..."]:
        """Number of tooth pairs (any slice) in contact at pinion angle θ."""
        theta_loc, _ = self.candidates(theta)
        start, end = self.pair.contact_window
        local = theta_loc[..., None] - self.slice_offsets
        return ((local >= start) & (local < end)).any(-1).sum(-1)

    def revolution(self, per_pitch: int = 64) -> tuple[Float[Array, " N"], Float[Array, " N"], Int[Array, " N"]]:
        """(pinion angle, mesh stiffness, pairs in contact) at z₁·``per_pitch`` even angles over one revolution."""
        n = self.pair.teeth[0] * per_pitch
        theta = jnp.arange(n) * (2.0 * jnp.pi / n)
        return theta, self(theta), self.pairs_in_contact(theta)

    def mean(self, n_nodes: int = 64) -> Float[Array, ""]:
        """Exact mean mesh stiffness over a mesh period: (z₁/2π) Σ_slices ∫_window k_slice dθ (Gauss–Legendre), N/m."""
        p = self.pair
        start, end = p.contact_window
        nodes, weights = gauss_legendre(start, end, n_nodes)
        k = self.components(nodes, self.slice_width).stiffness
        return self._checked(self.n_slices * (weights * k).sum() / p.pitch_angle[0])


def mesh_stiffness(pair: GearPair, theta: Float[ArrayLike, "..."], **options) -> Float[Array, "..."]:
    """Functional form of ``MeshStiffness(pair, **options)(theta)``."""
    return MeshStiffness(pair, **options)(theta)
