"""Tooth profile errors (after the two profile-error papers, docs/references.md) and profile modifications (tip relief)
as flank deviations.

A deviation is measured along the flank normal (the line of action), positive where material is missing, as a
function of the position ξ ∈ [0, 1] along the active profile (0 at its start, 1 at the tip). Its effect on the mesh
comes from the loaded contact (:mod:`jgear.stiffness._contact`): a pair carries load only once the approach has
closed its gap, so errors lower the effective stiffness F / (loaded TE − unloaded TE) and add the static
transmission error.

The profile-error papers write the effect as an extra stiffness k = k_t + k_ω with k_ω = k₁k₂/(k₁ + k₂),
k_i = F/(b δ_i): adding a positive k_ω in parallel *stiffens* the mesh, the opposite of what the same papers report
(errors soften it). What is physical is a series gap that delays or removes a pair's share of the load; jgear
implements that.

Sources of the amplitudes (helpers below): tool error Δf_T as the root-sum-square of its components; machine-tool
error Δf_M = √(Δf_s² + Δf_r²), Δf_s = ΔS₂ cos α, Δf_r = r tan α φ_g; thermal error from the bulk and flash
temperatures (:class:`ThermalProfileError`).
"""

from __future__ import annotations

import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..errors import CaseError
from ._base import AbstractProfileDeviation

PROFILE_SHAPES = ("tip", "root", "convex", "concave")


def tool_error_amplitude(*components: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Δf_T = √(Σ Δf_i²) of the tool-error components (m): pressure-angle error Δf_α, non-radial deviation Δf_γ,
    radial and axial runout Δf_r, Δf_a, axis tilts Δf_θr, Δf_αθ (profile-error papers; the cylindrical-gear one lists
    Δf_α twice, the second is the axial runout; the spur-gear one adds Δf_θr). Pass any number of components."""
    return jnp.sqrt(sum(jnp.asarray(c, dtype=float) ** 2 for c in components))


def machine_error_amplitude(
    support_shift: Float[ArrayLike, ""], table_twist: Float[ArrayLike, ""], radius: Float[ArrayLike, ""],
    pressure_angle: Float[ArrayLike, ""],
) -> Float[Array, ""]:
    """Δf_M = √((ΔS₂ cos α)² + (r tan α φ_g)²), m: radial support displacement ΔS₂ (m), worktable torsional
    vibration φ_g (rad) at radius r (m), pressure angle α (rad) (profile-error papers)."""
    fs = jnp.asarray(support_shift) * jnp.cos(pressure_angle)
    fr = jnp.asarray(radius) * jnp.tan(pressure_angle) * jnp.asarray(table_twist)
    return jnp.sqrt(fs**2 + fr**2)


class ProfileError(AbstractProfileDeviation):
    """A profile error of amplitude ``amplitude`` (m; a scalar for every tooth or one value per tooth, shape (z,))
    and shape (static): ``"tip"`` grows linearly towards the tip (a pressure-angle error, ξ), ``"root"`` towards the
    root (1 − ξ), ``"convex"`` (profile crowning, 4(ξ − ½)²) and ``"concave"`` (1 − 4(ξ − ½)²)."""

    member: str = eqx.field(static=True)
    tooth: int | None = eqx.field(static=True)
    amplitude: Float[Array, "..."]
    shape: str = eqx.field(static=True)

    def __init__(self, member, amplitude, shape="tip", tooth=None):
        if shape not in PROFILE_SHAPES:
            raise CaseError(f"fault.shape: must be one of {PROFILE_SHAPES}, got {shape!r}")
        self.member, self.tooth, self.shape = member, None if tooth is None else int(tooth), shape
        self.amplitude = jnp.asarray(amplitude, dtype=float)

    def severities(self):
        return {"amplitude": self.amplitude}

    def check(self, geom):
        super().check(geom)
        if self.amplitude.ndim == 1 and self.amplitude.shape[0] != geom.teeth:
            raise CaseError(f"fault.amplitude: one value per tooth needs {geom.teeth} values, "
                            f"got {self.amplitude.shape[0]}")

    def deviation(self, geom, xi, tooth_index):
        x = jnp.clip(xi, 0.0, 1.0)
        form = {"tip": x, "root": 1.0 - x, "convex": 4.0 * (x - 0.5) ** 2, "concave": 1.0 - 4.0 * (x - 0.5) ** 2}
        return self._amplitude(self.amplitude, tooth_index) * form[self.shape]


class TipRelief(AbstractProfileDeviation):
    """Tip relief: ``amount`` C_a (m) at the tip, falling to zero ``length`` L_a (m of roll length along the line of
    action) below it, linearly (``exponent`` 1) or parabolically (2)."""

    member: str = eqx.field(static=True)
    tooth: int | None = eqx.field(static=True)
    amount: Float[Array, "..."]
    length: Float[Array, ""]
    exponent: float = eqx.field(static=True)

    def __init__(self, member, amount, length, exponent=1.0, tooth=None):
        self.member, self.tooth = member, None if tooth is None else int(tooth)
        self.amount, self.length = jnp.asarray(amount, dtype=float), jnp.asarray(length, dtype=float)
        self.exponent = float(exponent)

    def severities(self):
        return {"amount": self.amount, "length": self.length}

    def check(self, geom):
        super().check(geom)
        span = float(geom.tip_roll - geom.sap_roll)
        if not 0.0 < float(self.length) <= span * (1 + 1e-12):
            raise CaseError(f"fault.length: the relief length must lie in (0, {span:.4g}] m (the active profile)")

    def deviation(self, geom, xi, tooth_index):
        span = geom.tip_roll - geom.sap_roll
        s = jnp.maximum((jnp.asarray(xi) - 1.0) * span / self.length + 1.0, 0.0)
        return self._amplitude(self.amount, tooth_index) * s**self.exponent


def blok_flash_temperature(
    friction: Float[ArrayLike, "..."], load_per_width: Float[ArrayLike, "..."], v1: Float[ArrayLike, "..."],
    v2: Float[ArrayLike, "..."], half_width: Float[ArrayLike, "..."], contact_coefficient: Float[ArrayLike, ""]
    = 1.35e4,
) -> Float[Array, "..."]:
    """Blok's flash temperature rise (K): ΔT = 1.11 μ w |v₁ − v₂| / ((B₁√v₁ + B₂√v₂) √b_H).

    μ friction coefficient, w load per unit face width (N/m), v₁, v₂ rolling (surface) velocities (m/s), b_H the
    Hertz semi-width (m), B = √(λ ρ c) the thermal contact coefficient of both members (W s^½ / (m² K); 1.35e4 for
    steel). The profile-error papers print the formula without the square roots; it is then not a temperature (dimension
    check), so jgear uses Blok's published form.
    """
    v1, v2 = jnp.abs(jnp.asarray(v1)), jnp.abs(jnp.asarray(v2))
    denominator = contact_coefficient * (jnp.sqrt(v1) + jnp.sqrt(v2)) * jnp.sqrt(half_width)
    return 1.11 * jnp.asarray(friction) * load_per_width * jnp.abs(v1 - v2) / denominator


class ThermalProfileError(AbstractProfileDeviation):
    """Thermal profile deviation of every tooth of a member (profile-error papers):

        Δf_f(ξ) = λ (Δt + Δf(ξ) − Δ₀) [r_b (inv α_k − inv α) + S/2]

    with λ the expansion coefficient (1/K), Δt the bulk temperature rise, Δf the flash temperature along the profile
    (``flash`` values on even ξ in [0, 1], e.g. from :func:`blok_flash_temperature`; one value for a constant),
    Δ₀ the reference, α_k the pressure angle at the point, α the reference pressure angle and S the base tooth
    thickness. Expansion adds material, so the deviation (positive = gap) is −Δf_f; its constant part (S/2) shifts all
    pairs alike and changes the backlash only (b(t) = b_n − Δf_f, used by the dynamics).
    """

    member: str = eqx.field(static=True)
    tooth: int | None = eqx.field(static=True)
    bulk: Float[Array, ""]
    flash: Float[Array, " n"]
    reference: Float[Array, ""]
    expansion: Float[Array, ""]
    pressure_angle: Float[Array, ""]

    def __init__(self, member, bulk, flash=0.0, reference=0.0, expansion=11.5e-6, pressure_angle=math.radians(20)):
        self.member, self.tooth = member, None
        self.bulk, self.reference = jnp.asarray(bulk, float), jnp.asarray(reference, float)
        self.flash = jnp.atleast_1d(jnp.asarray(flash, float))
        self.expansion, self.pressure_angle = jnp.asarray(expansion, float), jnp.asarray(pressure_angle, float)

    def severities(self):
        return {"bulk": self.bulk, "flash": self.flash}

    def temperature(self, xi):
        x = jnp.clip(xi, 0.0, 1.0)
        n = self.flash.shape[0]
        flash = self.flash[0] if n == 1 else jnp.interp(x, jnp.linspace(0.0, 1.0, n), self.flash)
        return self.bulk + flash - self.reference

    def deviation(self, geom, xi, tooth_index):
        roll = geom.sap_roll + jnp.clip(xi, 0.0, 1.0) * (geom.tip_roll - geom.sap_roll)
        tan_k = roll / geom.base_radius
        inv_k = tan_k - jnp.arctan(tan_k)
        inv_ref = jnp.tan(self.pressure_angle) - self.pressure_angle
        half_base_thickness = geom.base_radius * geom.alpha2  # S/2 on the base circle
        grow = self.expansion * self.temperature(xi) * (geom.base_radius * (inv_k - inv_ref) + half_base_thickness)
        return -jnp.where(self.applies_to(tooth_index), grow, 0.0)
