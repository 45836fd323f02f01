"""Length of the contact line of a helical (or spur) pair over the mesh cycle, closed form.

In the plane of action the zone of action is the rectangle g_α × b (path of contact × face width). The contact line
of one tooth pair is straight and inclined at the base helix angle β_b to the axis: with s the roll distance its
front-face end has travelled since it entered the zone (s = r_b1 (θ_loc − θ_start)), the point at face position z
is at s − z tan β_b, and it is in contact for 0 ≤ s − z tan β_b < g_α. The contact line therefore covers the
axial span

    Δz(s) = min(b, s / tan β_b) − max(0, (s − g_α) / tan β_b)      (clipped at 0),

and has the length L = Δz / cos β_b. This is three straight pieces in both regimes of the pitted-helical-gear paper:

* ε_β ≤ ε_α (b tan β_b ≤ g_α): L rises as s / sin β_b up to b / cos β_b, stays there, falls to zero;
* ε_β ≥ ε_α (b tan β_b ≥ g_α): L rises as s / sin β_b up to g_α / sin β_b, stays there, falls to zero.

A pair stays in contact for s ∈ [0, g_α + b tan β_b), i.e. ε_γ base pitches, and the mean total length over the
cycle is ε_α b / cos β_b. For β = 0 the line is the whole face, L = b, while 0 ≤ s < g_α.

The pitted-helical-gear paper's printed piecewise forms are garbled: its rising piece is the constant W / sin β_b, and
its other pieces add angles (N₁ t) to the dimensionless 2π ε and divide by sin β_b without a length (r_b) factor; jgear
uses the form above, tested against the count of slices in contact.
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._pair import GearPair


def contact_line_length(pair: GearPair, theta_loc: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Contact-line length L (m) of one tooth pair at local pinion angle θ_loc (rad, relative to the instant its
    front-face transverse section passes the pitch point, as MeshStiffness does).

    Example:
        >>> p = GearPair((34, 52), 2e-3, math.radians(20), 0.012, math.radians(15))
        >>> float(contact_line_length(p, 0.0)) * 1e3  # doctest: +ELLIPSIS
        12.3...
    """
    start, end = pair.contact_window
    rb1 = pair.base_radius[0]
    s = rb1 * (jnp.asarray(theta_loc, dtype=float) - start)
    g = rb1 * (end - start)
    b = pair.face_width
    bb = pair.base_helix_angle
    t = jnp.tan(bb)
    helical = t > 0.0
    t_safe = jnp.where(helical, t, 1.0)
    span_h = jnp.minimum(b, s / t_safe) - jnp.maximum(0.0, (s - g) / t_safe)
    span_s = jnp.where((s >= 0.0) & (s < g), b, 0.0)
    span = jnp.where(helical, jnp.clip(span_h, 0.0, b), span_s)
    return span / jnp.cos(bb)


def total_contact_line_length(pair: GearPair, theta: Float[ArrayLike, "..."],
                              max_pairs: int = 6) -> Float[Array, "..."]:
    """Total contact-line length (m) of all tooth pairs in mesh at pinion angle θ (rad): Σ_n L(θ − 2πn/z₁).

    ``max_pairs`` (static) candidate pairs are summed; it must be at least ⌈ε_γ⌉.
    """
    theta = jnp.asarray(theta, dtype=float)
    start = pair.contact_window[0]
    pitch = pair.pitch_angle[0]
    newest = jnp.floor((theta - start) / pitch)
    n = newest[..., None] - jnp.arange(max_pairs)
    return contact_line_length(pair, theta[..., None] - n * pitch).sum(-1)
