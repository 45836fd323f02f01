"""Tooth-pair and total mesh stiffness of a gear pair over the pinion angle.

A tooth pair is the series connection of the pinion tooth (bending, shear, axial, foundation), the Hertz
contact and the gear tooth: 1/k = 1/k_h + Σ_{pinion, gear} (1/k_b + 1/k_s + 1/k_a + 1/k_f). The mesh stiffness
is the sum over the pairs in contact. Pair n (any integer) is pinion tooth n mod z₁ against gear tooth n mod z₂
and is at its pitch point at pinion angle θ = 2πn/z₁, so the local angle is θ_loc = θ − 2πn/z₁ and the pair is in
contact for θ_start ≤ θ_loc < θ_end (``GearPair.contact_window``).

Helical pairs are cut into ``n_slices`` transverse slices across the face; slice j (of width b/n_slices, centred
at axial position z_j) meets the line of action z_j tan β_b later, i.e. at θ_loc − z_j tan β_b / r_b1. With β = 0
every slice coincides and the result equals the single-slice spur computation exactly. The helical refinements of
the pitted-helical-gear paper (load-dependent Hertz stiffness, the multi-tooth foundation correction C_f*, the
transverse/normal direction) are static options, off by default (:mod:`._helical`, docs/helical.md).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float, Int

from ..errors import CaseError, GeometryError
from ..geometry import GearPair
from ..tooth._foundation import AbstractFoundation, SainsotFoundation
from ..tooth._quadrature import gauss_legendre
from ..tooth._tooth import tooth_compliance
from ._contact import LoadedContact, share_load
from ._helical import slice_stiffness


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
    """Every compliance of one tooth pair (one slice) at given local angles, and the resulting stiffness.

    ``hertz`` is the contact compliance of the whole slice ``width``; a pit removes ``lost`` of that width from the
    contact, so the Hertz term becomes hertz · width / (width − lost).
    """

    teeth: ToothCompliance
    hertz: Float[Array, "..."]
    in_contact: Bool[Array, "..."]
    width: Float[Array, ""]
    lost: Float[Array, "..."]

    @property
    def stiffness(self) -> Float[Array, "..."]:
        """k = 1/(1/k_h + Σ members 1/k_tooth), N/m (regardless of contact; mask with ``in_contact``)."""
        left = remaining_width(self.width, self.lost)
        touching = left > 0.0
        hertz = self.hertz * (self.width / jnp.where(touching, left, 1.0))
        return jnp.where(touching, 1.0 / (hertz + self.teeth.total.sum(-1)), 0.0)


# A slice whose contact width left by the pits, width − lost, is below this fraction of its width does not touch.
# A pit edge on a slice boundary (6 slices of a 12 mm face and a pit 4–8 mm across it) covers the slice up to
# rounding, and width − lost is then 0 or one ulp (4e-19 m) depending on how XLA fused that evaluation: the
# stiffness counted the slice as touching with a 1-ulp contact (k ≈ 7e-8 N/m) while the friction, which recomputed
# the width, divided the slice load by a contact length of exactly 0 (Hertz pressure inf, μ NaN: a vmapped batch on
# the pitted-helical-gear paper's pair went non-finite). Every test of the remaining width goes through
# :func:`remaining_width`.
NO_CONTACT_FRACTION = 1e-9


def remaining_width(width, lost):
    """Contact width (m) a slice of ``width`` keeps after the pits remove ``lost``; exactly 0 (not touching) when it is
    below ``NO_CONTACT_FRACTION`` of the slice width (rounding of width − lost, not a contact)."""
    left = width - lost
    return jnp.where(left > NO_CONTACT_FRACTION * width, left, 0.0)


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
    """Potential-energy mesh stiffness of a gear pair as a function of the pinion angle, healthy or faulty.

    Args:
        pair: the :class:`~jgear.geometry.GearPair`.
        foundation: gear-body model (default :class:`SainsotFoundation`).
        n_nodes: Gauss–Legendre nodes for the bending/shear/axial integrals (static); the default 16 agrees with
            adaptive quadrature to ~1e-10 relative (tested to 1e-6 on every component).
        n_slices: transverse slices across the face (static); 1 for spur gears.
        max_pairs: candidate pairs examined at each angle (static; default ⌈ε_γ⌉, enough by construction;
            checked inside jit with ``eqx.error_if`` when a sweep makes the contact longer).
        faults: tooth faults (:class:`~jgear.faults.AbstractToothFault`: cracks, pits) and profile deviations
            (:class:`~jgear.faults.AbstractProfileDeviation`: profile errors, tip relief), in any number and mix.
            Gear errors (:class:`~jgear.faults.FourierGearError`) are carried for the dynamics.
        load: tooth force F = T₁ / r_b1 (N) along the transverse line of action (the normal force of a spur gear);
            needed with profile deviations (loaded contact) and with ``hertz="load"``.
        hertz: ``"constant"`` (default; k_h = π E Δw / (4(1 − ν²)), load independent) or ``"load"``
            (k_h = E^0.9 L^0.8 F_i^0.1 / 1.275 per slice with the slice load from the load-sharing ratio, the
            pitted-helical-gear paper; static).
        foundation_coupling: λ ∈ [0, 1) of the multi-tooth foundation correction C_f* = 1 + λ (1/lsr − 1)
            (the pitted-helical-gear paper; static; default 0 = none).
        direction: ``"transverse"`` (default; force and deflection along the transverse line of action) or
            ``"normal"`` (along the flank normal: K / cos²β_b) (static).

    Example:
        >>> mesh = MeshStiffness(GearPair((23, 84), 2e-3))
        >>> theta, k, n = mesh.revolution(64)     # z₁·64 pinion angles, N/m, pairs in contact
    """

    pair: GearPair
    foundation: AbstractFoundation
    faults: tuple
    load: Float[Array, ""] | None
    n_nodes: int = eqx.field(static=True)
    n_slices: int = eqx.field(static=True)
    max_pairs: int = eqx.field(static=True)
    hertz: str = eqx.field(static=True)
    foundation_coupling: float = eqx.field(static=True)
    direction: str = eqx.field(static=True)

    def __init__(
        self,
        pair: GearPair,
        foundation: AbstractFoundation | None = None,
        n_nodes: int = 16,
        n_slices: int = 1,
        max_pairs: int | None = None,
        faults: tuple | list = (),
        load: Float[ArrayLike, ""] | None = None,
        hertz: str = "constant",
        foundation_coupling: float = 0.0,
        direction: str = "transverse",
    ):
        from ..faults import AbstractFault, ToothGeometry

        for name, value in (("n_slices", n_slices), ("n_nodes", n_nodes), ("max_pairs", max_pairs)):
            if value is None:
                continue
            if isinstance(value, bool) or not float(value).is_integer() or int(value) < 1:
                raise GeometryError(f"MeshStiffness.{name}: must be an integer >= 1, got {value!r}")
        if hertz not in ("constant", "load"):
            raise CaseError(f"MeshStiffness.hertz: must be 'constant' or 'load', got {hertz!r}")
        if direction not in ("transverse", "normal"):
            raise CaseError(f"MeshStiffness.direction: must be 'transverse' or 'normal', got {direction!r}")
        if not 0.0 <= float(foundation_coupling) < 1.0:
            raise GeometryError(f"MeshStiffness.foundation_coupling: must lie in [0, 1), got {foundation_coupling!r}")
        self.pair = pair
        self.foundation = SainsotFoundation() if foundation is None else foundation
        self.n_nodes = int(n_nodes)
        self.n_slices = int(n_slices)
        self.max_pairs = _max_pairs(pair) if max_pairs is None else int(max_pairs)
        self.hertz = hertz
        self.foundation_coupling = float(foundation_coupling)
        self.direction = direction
        self.faults = tuple(faults)
        self.load = None if load is None else jnp.asarray(load, dtype=float)
        for f in self.faults:
            if not isinstance(f, AbstractFault):
                raise TypeError(f"faults: expected jgear.faults fault values, got {type(f).__name__}")
            f.check(ToothGeometry.of(pair, f.member_index))
        if self.deviations and self.load is None:
            raise CaseError("operating.pinion_torque: profile errors need the load (MeshStiffness(..., load=F))")
        if hertz == "load" and self.load is None:
            raise CaseError("operating.pinion_torque: hertz='load' needs the load (MeshStiffness(..., load=F))")
        if self.deviations and not self.plain:
            raise CaseError(
                "MeshStiffness.hertz: profile deviations combine only with hertz='constant' and foundation_coupling=0"
            )

    # ---- options -----------------------------------------------------------------------------
    @property
    def plain(self) -> bool:
        """True for the independent-slice model (constant Hertz, no foundation coupling): slices simply add."""
        return self.hertz == "constant" and self.foundation_coupling == 0.0

    @property
    def direction_factor(self) -> Float[Array, ""] | float:
        """1 (transverse) or 1/cos²β_b (normal)."""
        if self.direction == "transverse":
            return 1.0
        return 1.0 / jnp.cos(self.pair.base_helix_angle) ** 2

    def slice_stiffness(self, c: PairComponents) -> Float[Array, "... P S"]:
        """Effective stiffness of every slice (..., P, S) of the components ``c`` with this mesh's options
        (transverse; zero out of contact). The plain model: 1/(1/k_h + Σ 1/k_tooth) per slice."""
        if self.plain:
            return jnp.where(c.in_contact, c.stiffness, 0.0)
        left = remaining_width(c.width, c.lost)
        return slice_stiffness(
            c.teeth.total.sum(-1),
            c.teeth.foundation.sum(-1),
            c.hertz,
            c.width,
            left,
            c.in_contact & (left > 0.0),
            hertz=self.hertz,
            coupling=self.foundation_coupling,
            n_slices=self.n_slices,
            load=self.load,
            young=self.pair.young,
            base_helix_angle=self.pair.base_helix_angle,
        )

    # ---- faults by kind --------------------------------------------------------------------
    @property
    def tooth_faults(self) -> tuple:
        from ..faults import AbstractToothFault

        return tuple(f for f in self.faults if isinstance(f, AbstractToothFault))

    @property
    def deviations(self) -> tuple:
        from ..faults import AbstractProfileDeviation

        return tuple(f for f in self.faults if isinstance(f, AbstractProfileDeviation))

    def healthy(self) -> "MeshStiffness":
        """The same mesh without faults."""
        return eqx.tree_at(lambda m: m.faults, self, ())

    def member_geometry(self, member: int):
        from ..faults import ToothGeometry

        return ToothGeometry.of(self.pair, member)

    # ---- one slice ------------------------------------------------------------------------
    @property
    def slice_width(self) -> Float[Array, ""]:
        return self.pair.face_width / self.n_slices

    @property
    def slice_bounds(self) -> tuple[Float[Array, " slices"], Float[Array, " slices"]]:
        """(z_lo, z_hi) of each slice across the face, m from the front face."""
        z = jnp.arange(self.n_slices + 1) * self.slice_width
        return z[:-1], z[1:]

    @property
    def slice_offsets(self) -> Float[Array, " slices"]:
        """Pinion-angle delay z_j tan β_b / r_b1 of each slice (rad)."""
        p = self.pair
        zj = (jnp.arange(self.n_slices) + 0.5) * self.slice_width
        return zj * jnp.tan(p.base_helix_angle) / p.base_radius[0]

    def components(self, theta_loc: Float[ArrayLike, "..."],
                   width: Float[ArrayLike, ""] | None = None) -> PairComponents:
        """All compliances of one healthy tooth pair (a slice of ``width``, default the face width) at θ_loc."""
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
            ToothCompliance(bend, shear, axial, found),
            hertz,
            (theta_loc >= start) & (theta_loc < end),
            jnp.asarray(width, dtype=float),
            jnp.zeros_like(hertz),
        )

    def fault_change(self, fault, local: Float[ArrayLike, "... S"]):
        """(Δbending, Δshear, Δaxial, lost width) of ``fault``'s tooth at slice-local angles ``local`` (..., S)."""
        m = fault.member_index
        alpha1 = self.pair.contact_angle(jnp.asarray(local, dtype=float))[..., m]
        z_lo, z_hi = self.slice_bounds
        return fault.compliance_change(self.member_geometry(m), alpha1, z_lo, z_hi, self.n_nodes)

    def faulty_components(self, local, teeth, changes=None) -> PairComponents:
        """Slice components at slice-local angles ``local`` (..., P, S) of the pairs whose pinion and gear teeth are
        ``teeth`` = (pinion index, gear index), each (..., P); ``changes`` optionally gives each tooth fault's
        change already evaluated there (see :meth:`revolution`)."""
        comp = self.components(local, self.slice_width)
        if not self.tooth_faults:
            return comp
        zero = jnp.zeros_like(comp.hertz)
        delta = [[zero, zero], [zero, zero], [zero, zero]]
        lost = zero
        for i, f in enumerate(self.tooth_faults):
            m = f.member_index
            change = self.fault_change(f, local) if changes is None else changes[i]
            on = f.applies_to(teeth[m])[..., None]
            for c in range(3):
                delta[c][m] = delta[c][m] + jnp.where(on, change[c], 0.0)
            lost = lost + jnp.where(on, change[3], 0.0)
        t = comp.teeth
        stack = lambda d: jnp.stack(d, -1)
        teeth_c = ToothCompliance(
            t.bending + stack(delta[0]), t.shear + stack(delta[1]), t.axial + stack(delta[2]), t.foundation
        )
        return PairComponents(teeth_c, comp.hertz, comp.in_contact, comp.width, jnp.minimum(lost, comp.width))

    def contact_losses(self, local, teeth) -> Float[Array, "... P S"]:
        """Contact width (m) the pits remove at slice-local angles ``local`` (..., P, S) of pairs with ``teeth``."""
        z_lo, z_hi = self.slice_bounds
        alpha1 = self.pair.contact_angle(jnp.asarray(local, dtype=float))
        lost = jnp.zeros(jnp.shape(local))
        for f in self.tooth_faults:
            m = f.member_index
            on = f.applies_to(teeth[m])[..., None]
            lost = lost + jnp.where(on, f.lost_width(self.member_geometry(m), alpha1[..., m], z_lo, z_hi), 0.0)
        return jnp.minimum(lost, self.slice_width)

    def contact_widths(self, local, teeth) -> Float[Array, "... P S"]:
        """Contact width (m) each slice keeps at slice-local angles ``local`` (..., P, S) of pairs with ``teeth``
        (:func:`remaining_width`: 0 where the pits leave less than ``NO_CONTACT_FRACTION`` of the slice)."""
        return remaining_width(self.slice_width, self.contact_losses(local, teeth))

    def gaps(self, local, teeth) -> Float[Array, "... P S"]:
        """Initial separation (m) of the flanks at slice-local angles ``local`` from the profile deviations."""
        if not self.deviations:
            return jnp.zeros(jnp.shape(local))
        alpha1 = self.pair.contact_angle(jnp.asarray(local, dtype=float))
        g = jnp.zeros(jnp.shape(local))
        for f in self.deviations:
            m = f.member_index
            geom = self.member_geometry(m)
            xi = geom.roll_position(alpha1[..., m])
            g = g + f.deviation(geom, xi, jnp.broadcast_to(teeth[m][..., None], jnp.shape(local)))
        return g

    def pair_stiffness(self, theta_loc: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Stiffness of one healthy tooth pair (all slices) at local pinion angle θ_loc, zero out of contact, N/m;
        the pair alone (carrying the whole ``load`` with ``hertz="load"``)."""
        theta_loc = jnp.asarray(theta_loc, dtype=float)
        c = self.components(theta_loc[..., None, None] - self.slice_offsets, self.slice_width)  # (..., 1, S)
        return self.direction_factor * self.slice_stiffness(c).sum((-1, -2))

    # ---- the whole mesh -----------------------------------------------------------------------
    def candidates(self, theta: Float[ArrayLike, "..."]) -> tuple[Float[Array, "... P"], Int[Array, "... P"]]:
        """Local angles θ_loc and pair numbers n of the ``max_pairs`` pairs that may be in contact at θ."""
        return candidate_pairs(theta, self.pair.contact_window[0], self.pair.pitch_angle[0], self.max_pairs)

    def _teeth(self, n):
        return n % self.pair.teeth[0], n % self.pair.teeth[1]

    def _contacts(self, theta_loc, n, changes=None):
        """(stiffness, gap) of every slice of every candidate pair, (..., P, S); stiffness 0 where not in contact."""
        local = theta_loc[..., None] - self.slice_offsets
        teeth = self._teeth(n)
        c = self.faulty_components(local, teeth, changes)
        return self.slice_stiffness(c), self.gaps(local, teeth)

    def pair_stiffnesses(self, theta: Float[ArrayLike, "..."]) -> tuple[Float[Array, "... P"], Float[Array, "... P"]]:
        """(θ_loc, stiffness) of the ``max_pairs`` candidate pairs at pinion angle θ: each pair's share of the mesh
        stiffness (its slices summed; the load-sharing ratio is stiffness / mesh stiffness), N/m."""
        theta_loc, n = self.candidates(theta)
        k, _ = self._contacts(theta_loc, n)
        return theta_loc, self.direction_factor * k.sum(-1)

    def _mesh_value(self, k, gap):
        if not self.deviations:
            return self.direction_factor * k.sum((-1, -2))
        shape = k.shape[:-2] + (-1,)
        return self.direction_factor * share_load(k.reshape(shape), gap.reshape(shape), self.load).stiffness

    def __call__(self, theta: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Mesh stiffness (N/m) at pinion angle θ (rad): Σ pair stiffness, or with profile deviations the effective
        stiffness F / (loaded TE − unloaded TE) of the loaded contact."""
        theta_loc, n = self.candidates(theta)
        k = self._mesh_value(*self._contacts(theta_loc, n))
        k = eqx.error_if(
            k,
            self.engagement_span > self.max_pairs * self.pair.pitch_angle[0],
            "MeshStiffness.max_pairs: the contact lasts longer than max_pairs pitches; raise max_pairs",
        )
        return self._checked(k)

    def loaded_contact(self, theta: Float[ArrayLike, "..."]) -> LoadedContact:
        """Load sharing at pinion angle θ: loads per contact (..., P·S), loaded and unloaded transmission error."""
        if self.load is None:
            raise CaseError("operating.pinion_torque: the loaded contact needs the load (MeshStiffness(..., load=F))")
        theta_loc, n = self.candidates(theta)
        k, gap = self._contacts(theta_loc, n)
        shape = k.shape[:-2] + (-1,)
        return share_load(k.reshape(shape), gap.reshape(shape), self.load)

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

    def revolution_angles(self, per_pitch: int = 64, turn: int = 0) -> Float[Array, " N"]:
        """The z₁·``per_pitch`` even pinion angles of pinion revolution ``turn`` (rad)."""
        n = self.pair.teeth[0] * per_pitch
        return (jnp.arange(n) + turn * n) * (2.0 * jnp.pi / n)

    def revolution(
        self, per_pitch: int = 64, turn: int = 0
    ) -> tuple[Float[Array, " N"], Float[Array, " N"], Int[Array, " N"]]:
        """(pinion angle, mesh stiffness, pairs in contact) at z₁·``per_pitch`` even angles of revolution ``turn``.

        Equal to ``self(theta)``; the tooth faults are evaluated once on the lattice of local angles the grid
        visits (every pair sees the same local angles) and gathered, so a severity sweep costs little more than
        the faulty tooth's engagement.
        """
        theta = self.revolution_angles(per_pitch, turn)
        step = 2.0 * jnp.pi / (self.pair.teeth[0] * per_pitch)
        theta_loc, n = self.candidates(theta)
        changes = None
        if self.tooth_faults:
            first = jnp.floor(self.pair.contact_window[0] / step)
            lattice = (first + jnp.arange(per_pitch * self.max_pairs + 2)) * step
            local = lattice[:, None] - self.slice_offsets
            index = jnp.clip(jnp.round(theta_loc / step - first).astype(int), 0, lattice.size - 1)
            changes = [tuple(v[index] for v in self.fault_change(f, local)) for f in self.tooth_faults]
        k = self._mesh_value(*self._contacts(theta_loc, n, changes))
        k = eqx.error_if(
            k,
            self.engagement_span > self.max_pairs * self.pair.pitch_angle[0],
            "MeshStiffness.max_pairs: the contact lasts longer than max_pairs pitches; raise max_pairs",
        )
        return theta, self._checked(k), self.pairs_in_contact(theta)

    def mean(self, n_nodes: int = 64) -> Float[Array, ""]:
        """Mean mesh stiffness over the whole mesh cycle (every tooth of both members), N/m.

        Healthy: (z₁/2π) Σ_slices ∫_window k_slice dθ by Gauss–Legendre (exact to quadrature precision). Each tooth
        fault adds (1/z_member) of its pair's stiffness change, integrated piecewise between the fault's edges
        (faults on different teeth; faults sharing a pair are added independently). With profile deviations the
        load sharing couples the pairs: the mean of :meth:`revolution` at 256 positions per pitch; with the helical
        options (load-dependent Hertz, foundation coupling) likewise, at ``n_nodes`` positions per pitch (one pitch when
        healthy: k is then periodic with the pitch).
        """
        p = self.pair
        if self.deviations:
            return self.revolution(256)[1].mean()
        if not self.plain:
            if self.tooth_faults:
                return self.revolution(n_nodes)[1].mean()
            step = p.pitch_angle[0] / n_nodes
            return self((jnp.arange(n_nodes) + 0.5) * step).mean()
        start, end = p.contact_window
        nodes, weights = gauss_legendre(start, end, n_nodes)
        k = self.components(nodes, self.slice_width).stiffness
        total = self.n_slices * (weights * k).sum() / p.pitch_angle[0]
        for f in self.tooth_faults:
            share = 1.0 if f.tooth is None else 1.0 / p.teeth[f.member_index]
            total = total + share * self._fault_mean_change(f, n_nodes) / p.pitch_angle[0]
        return self._checked(self.direction_factor * total)

    def _fault_mean_change(self, fault, n_nodes: int) -> Float[Array, ""]:
        """∫_window Σ_slices (k_faulty − k_healthy) dθ_loc, split at the fault's edges."""
        p = self.pair
        m = fault.member_index
        start, end = p.contact_window
        edges = self._edge_angles(fault)
        cuts = jnp.sort(jnp.concatenate([start[None], jnp.clip(edges, start, end), end[None]]))
        nodes, weights = gauss_legendre(cuts[:-1], cuts[1:], n_nodes)  # (E+1, n)
        local = jnp.broadcast_to(nodes[..., None], nodes.shape + (self.n_slices,))
        teeth = [jnp.zeros(nodes.shape, int), jnp.zeros(nodes.shape, int)]
        teeth[m] = jnp.full(nodes.shape, -1 if fault.tooth is None else fault.tooth)
        one = eqx.tree_at(lambda s: s.faults, self, (fault,))
        sick = one.faulty_components(local, tuple(teeth)).stiffness
        well = self.components(local, self.slice_width).stiffness
        return (weights * (sick - well).sum(-1)).sum()

    def _edge_angles(self, fault) -> Float[Array, " E"]:
        """Local pinion angles at which the contact on the fault's member passes the fault's edge heights."""
        p = self.pair
        m = fault.member_index
        geom = self.member_geometry(m)
        u = fault.edges(geom)
        a2, rb = geom.alpha2, geom.base_radius
        a1 = jnp.full(u.shape, 0.2)

        def step(a1, _):  # u(α₁) = r_b [cos α₁ + (α₁ + α₂) sin α₁] − r_f, du/dα₁ = r_b (α₁ + α₂) cos α₁
            f = geom.contact_height(a1) - u
            slope = rb * (a1 + a2) * jnp.cos(a1)
            return a1 - f / jnp.where(jnp.abs(slope) > 1e-12 * rb, slope, 1e-12 * rb), None

        a1, _ = jax.lax.scan(step, a1, None, length=30)
        tan_w = jnp.tan(p.working_pressure_angle)
        roll = a1 + a2
        return roll - tan_w if m == 0 else (tan_w - roll) * p.ratio


def mesh_stiffness(pair: GearPair, theta: Float[ArrayLike, "..."], **options) -> Float[Array, "..."]:
    """Functional form of ``MeshStiffness(pair, **options)(theta)``."""
    return MeshStiffness(pair, **options)(theta)
