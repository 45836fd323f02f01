"""Change of the bending/shear/axial compliance of a tooth whose section is modified over part of its height.

With F = 1 at contact angle α₁ and the involute parameter α (see :mod:`._tooth`), the energies are
1/k_b = ∫ r_b³ m̃² j / (E I) dα, 1/k_s = ∫ 1.2 cos²α₁ r_b j / (G A) dα, 1/k_a = ∫ sin²α₁ r_b j / (E A) dα, with
m̃ = 1 + cos α₁ [(α₂ − α) sin α − cos α] and j = (α₂ − α) cos α. A fault that replaces the healthy rectangle
(A₀ = 2h w, I₀ = (2h)³ w / 12) by (A, I) over α ∈ [lo, hi] changes the compliances by the integrals of the
differences, computed with a fixed Gauss–Legendre rule on that interval. When the section is unchanged the
differences are exactly zero, so a zero-severity fault is the healthy tooth bit for bit.
"""

import jax.numpy as jnp

from ._quadrature import gauss_legendre


def section_change(lo, hi, alpha1, alpha2, base_radius, young, poisson, width, section, n_nodes: int = 16):
    """(Δ1/k_b, Δ1/k_s, Δ1/k_a) in m/N.

    Args:
        lo, hi: α interval of the modified section (any shape broadcasting with ``alpha1``); lo = hi gives zero.
        alpha1: contact angle α₁.
        alpha2, base_radius, young, poisson: tooth data.
        width: width of the slice (m).
        section: ``section(alpha, h) -> (A, I)``, the modified area and second moment at nodes α with healthy
            half thickness h (arrays of shape ``(..., n_nodes)``).
    """
    nodes, weights = gauss_legendre(lo, hi, n_nodes)
    a1 = jnp.asarray(alpha1)[..., None]
    s, c = jnp.sin(nodes), jnp.cos(nodes)
    t = alpha2 - nodes
    h = base_radius * (s + t * c)
    jac = t * c
    m = 1.0 + jnp.cos(a1) * (t * s - c)
    area0 = 2.0 * h * width
    inertia0 = (2.0 * h) ** 3 * width / 12.0
    area, inertia = section(nodes, h)
    shear_modulus = young / (2.0 * (1.0 + poisson))
    inv_i = 1.0 / inertia - 1.0 / inertia0
    inv_a = 1.0 / area - 1.0 / area0
    bend = (weights * base_radius**3 * m**2 * jac * inv_i).sum(-1) / young
    shear = (weights * 1.2 * jnp.cos(a1) ** 2 * base_radius * jac * inv_a).sum(-1) / shear_modulus
    axial = (weights * jnp.sin(a1) ** 2 * base_radius * jac * inv_a).sum(-1) / young
    return bend, shear, axial
