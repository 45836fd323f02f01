"""Mixed-EHL tooth friction: the Xu & Kahraman (2007) regression and the Hertz line-contact pressure it takes.

    μ = exp(f) · P_h^{b2} · |SR|^{b3} · V_e^{b6} · ν₀^{b7} · R^{b8}
    f = b1 + b4 |SR| P_h log₁₀ν₀ + b5 exp(−|SR| P_h log₁₀ν₀) + b9 exp(S)

with SR the slide-to-roll ratio (V_s / V_e, i.e. 2 V_s / (V₁ + V₂)), P_h the maximum Hertz pressure in **GPa**, V_e the
entraining velocity (V₁ + V₂)/2 in m/s, ν₀ the inlet dynamic viscosity in mPa·s, R the effective radius of curvature
in m and S the composite RMS roughness in µm (Xu, Kahraman, Anderson & Maddock, J. Mech. Des.
129 (2007) 58–68, as transcribed by a thesis and public code). With P_h in MPa, as one transcription's table
says, μ would be ~1e−77: the GPa reading is the one the authors' code uses.

The pitted-helical-gear paper prints the same nine rounded numbers in a different product, e^{b1} S^{b2} P_h^{b3}
V_e^{b4} v_r^{b5} R^{b6} (S/S₀)^{b7} (P_h/P_h0)^{b8} (V_e/V_e0)^{b9}, whose reference values S₀, P_h0, V_e0 it never
gives and which puts the viscosity nowhere; jgear follows the reference form above (two independent transcriptions agree
on it). μ → 0 at the pitch point (SR → 0) through |SR|^{b3}: the friction changes sign there continuously, no clamp is
needed. The fit covers roughly SR ≤ 1, P_h 0.5–1.5 GPa, V_e 1–25 m/s; outside that the regression is an extrapolation.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..errors import JGearError
from ._base import check_positive

XU_KAHRAMAN = (-8.916465, 1.03303, 1.036077, -0.354068, 2.812084, -0.100601, 0.752755, -0.390958, 0.620305)


def xu_kahraman(
    slide_roll: Float[ArrayLike, "..."],
    hertz_pressure: Float[ArrayLike, "..."],
    entraining_velocity: Float[ArrayLike, "..."],
    radius: Float[ArrayLike, "..."],
    viscosity: Float[ArrayLike, ""],
    roughness: Float[ArrayLike, "..."],
    coefficients=XU_KAHRAMAN,
) -> Float[Array, "..."]:
    """Mixed-EHL friction coefficient μ (dimensionless).

    Args: slide_roll SR (sign ignored), hertz_pressure P_h (GPa), entraining_velocity V_e (m/s, > 0), radius R (m,
    > 0), viscosity ν₀ (mPa·s), roughness S (µm), coefficients b1…b9.

    Example (a plausibility check of the published coefficients): ``xu_kahraman(0.1, 0.5, 10.0, 0.02, 10.0, 0.3)`` ≈
    0.0041.
    """
    b1, b2, b3, b4, b5, b6, b7, b8, b9 = coefficients
    sr = jnp.abs(jnp.asarray(slide_roll, dtype=float))
    ph = jnp.asarray(hertz_pressure, dtype=float)
    x = sr * ph * jnp.log10(viscosity)
    f = b1 + b4 * x + b5 * jnp.exp(-x) + b9 * jnp.exp(jnp.asarray(roughness, dtype=float))
    return jnp.exp(f) * ph**b2 * sr**b3 * jnp.asarray(entraining_velocity, float) ** b6 * viscosity**b7 * radius**b8


def hertz_line_pressure(
    load_per_length: Float[ArrayLike, "..."], radius: Float[ArrayLike, "..."], young, poisson
) -> Float[Array, "..."]:
    """Maximum Hertz pressure of a line contact of two equal materials, P_h = √(w E′ / (2π R)) with E′ = E/(1 − ν²),
    in Pa (w: N/m of contact line, R: effective radius of curvature, m; E: Pa)."""
    e_prime = young / (1.0 - poisson**2)
    return jnp.sqrt(jnp.maximum(load_per_length, 0.0) * e_prime / (2.0 * jnp.pi * radius))


class MixedEHLFriction(eqx.Module):
    """The Xu–Kahraman friction law of a lubricated contact: inlet viscosity ν₀ (mPa·s) and healthy composite RMS
    roughness S (µm). ``model(SR, P_h [GPa], V_e, R, roughness_ratio)`` gives μ with S × roughness_ratio (the
    pitted-helical-gear paper's pitting roughness change S_spall = S L / L_spall enters as the ratio L / L_spall)."""

    viscosity: Float[Array, ""]
    roughness: Float[Array, ""]
    coefficients: tuple = eqx.field(static=True)

    def __init__(self, viscosity=10.0, roughness=0.3, coefficients=XU_KAHRAMAN):
        check_positive("friction.viscosity", viscosity)
        check_positive("friction.roughness", roughness)
        if len(coefficients) != 9:
            raise JGearError(f"friction.coefficients: expected 9 values b1…b9, got {len(coefficients)}")
        self.viscosity = jnp.asarray(viscosity, dtype=float)
        self.roughness = jnp.asarray(roughness, dtype=float)
        self.coefficients = tuple(float(b) for b in coefficients)

    def __call__(self, slide_roll, hertz_pressure, entraining_velocity, radius, roughness_ratio=1.0):
        return xu_kahraman(slide_roll, hertz_pressure, entraining_velocity, radius, self.viscosity,
                           self.roughness * roughness_ratio, self.coefficients)
