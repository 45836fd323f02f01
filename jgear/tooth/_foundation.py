"""Fillet-foundation (gear body) compliance: Sainsot, Velex & Duverger (2004)."""

import abc

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

# Rows L*, M*, P*, Q*; columns A, B, C, D, E, F of X*(h, θ_f) = A/θ_f² + B h² + C h/θ_f + D/θ_f + E h + F.
# Sainsot et al. (2004), as transcribed identically by four public codes;
# D_Q = +7.8297e-3 (one manual prints a minus sign; every code, including that manual's own, uses +).
SAINSOT_COEFFS = np.array(
    [
        [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
        [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
        [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
        [-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904],
    ]
)


def sainsot_coefficients(h: Float[ArrayLike, "..."], theta_f: Float[ArrayLike, "..."]) -> Float[Array, "... 4"]:
    """(L*, M*, P*, Q*) at h = r_f/r_int and θ_f (rad). Fit valid for 1.4 ≤ h ≤ 7, 0.01 ≤ θ_f ≤ 0.12."""
    h = jnp.asarray(h)[..., None]
    t = jnp.asarray(theta_f)[..., None]
    A, B, C, D, E, F = (SAINSOT_COEFFS[:, i] for i in range(6))
    return A / t**2 + B * h**2 + C * h / t + D / t + E * h + F


def load_line_distance(alpha1, alpha2, base_radius, root_radius):
    """u_f: distance along the tooth centre line from the root circle to where the load line crosses it, m.

    u_f = x_c − h_c tan α₁ − r_f with the contact point x_c = r_b[cos α₁ + (α₁+α₂) sin α₁],
    h_c = r_b[(α₁+α₂) cos α₁ − sin α₁] (Sainsot's definition; as BGU's code does). ROSS uses the radial distance
    r_c − r_f instead, which omits the h_c tan α₁ term and is not the crossing point.
    """
    t = alpha1 + alpha2
    xc = base_radius * (jnp.cos(alpha1) + t * jnp.sin(alpha1))
    hc = base_radius * (t * jnp.cos(alpha1) - jnp.sin(alpha1))
    return xc - hc * jnp.tan(alpha1) - root_radius


class AbstractFoundation(eqx.Module):
    """Compliance of the gear body under one tooth, 1/k_f in m/N."""

    @abc.abstractmethod
    def compliance(self, alpha1, alpha2, base_radius, root_radius, root_angle, bore_radius, young, width):
        """1/k_f for contact angle α₁ (rad), with r_b, r_f, θ_f, r_int (m, rad), E (Pa), width L (m)."""


class SainsotFoundation(AbstractFoundation):
    """Sainsot, Velex & Duverger (2004), J. Mech. Des. 126(4):748–752:

    δ_f = F cos²α₁/(E L) [L* (u_f/S_f)² + M* (u_f/S_f) + P* (1 + Q* tan²α₁)],  S_f = 2 r_f θ_f.

    The pitted-helical-gear paper prints the bracket as "P*(u_f/S_f) + Q* tan²α"; that is a transcription slip
    (dimensionally the published form is P*(1 + Q* tan²α₁), as every implementation has it); jgear uses the
    published form.
    """

    def compliance(self, alpha1, alpha2, base_radius, root_radius, root_angle, bore_radius, young, width):
        coeffs = sainsot_coefficients(root_radius / bore_radius, root_angle)
        L, M, P, Q = (coeffs[..., i] for i in range(4))
        uf = load_line_distance(alpha1, alpha2, base_radius, root_radius)
        sf = 2.0 * root_radius * root_angle
        u = uf / sf
        return jnp.cos(alpha1) ** 2 / (young * width) * (L * u**2 + M * u + P * (1.0 + Q * jnp.tan(alpha1) ** 2))


class RigidFoundation(AbstractFoundation):
    """A rigid gear body (no fillet-foundation term): the classic Yang & Lin / Tian model."""

    def compliance(self, alpha1, alpha2, base_radius, root_radius, root_angle, bore_radius, young, width):
        return jnp.zeros_like(jnp.asarray(alpha1, dtype=float))
