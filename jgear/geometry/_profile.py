"""The generated tooth profile: root fillet (trochoid envelope of the rack tip round) and involute.

Transverse section, coordinates in a tooth-centred frame: X along the tooth centre line from the gear centre,
Y the half thickness (one flank; the other is its mirror image). The pitted-helical-gear paper writes the fillet as the
curve x = r[cos φ + (A/r) sin φ − A/r], y = r[sin φ − (A/r) cos φ] traced by the rack; here it is built directly as the
envelope of the rack's tip circle (radius ρ_fP) rolling with the pitch line on the pitch circle, which is the same
curve with A fixed by the rack (h_fP, ρ_fP, profile shift). For helical gears the transverse rack round is taken
as a circle of radius ρ_fP (exact for spur gears; the true transverse round is slightly elliptical).
"""

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._involute import involute
from ._pair import GearPair


def _rack(pair: GearPair):
    m_t = pair.transverse_module
    a_t = pair.transverse_pressure_angle
    rho = pair.tip_radius_coeff * pair.module
    hfp = (pair.addendum_coeff + pair.clearance_coeff) * pair.module
    flat = pair.rack_tip_flat / jnp.cos(pair.helix_angle)
    return m_t, a_t, rho, hfp, flat


def _round(pair: GearPair, member: int):
    """Pitch radius, profile shift, the rack's pressure angle, tip-round radius and its centre (u_c, v_c) in rack
    coordinates (v into the gear)."""
    _, a_t, rho, hfp, flat = _rack(pair)
    return pair.pitch_radius[member], pair.profile_shift[member] * pair.module, a_t, rho, flat, hfp - rho


def _fillet_limits(pair: GearPair, member: int):
    """Rack-generation parameters of the fillet: φ at the root circle and at the involute start."""
    r, x_shift, a_t, _, u_c, v_c = _round(pair, member)
    phi0 = -u_c / r  # round centre right under the pitch point: generates the root circle
    phi1 = ((v_c - x_shift) / jnp.tan(a_t) - u_c) / r  # round normal = flank normal: the involute begins
    return phi0, phi1


def _fillet_xy(pair: GearPair, member: int, phi):
    """(X, Y) of the fillet point generated at the rolling angle ``phi`` (any shape)."""
    r, x_shift, _, rho, u_c, v_c = _round(pair, member)
    z = pair.teeth[member]
    cx = u_c + r * phi
    cy = r + x_shift - v_c
    dx, dy = cx, cy - r
    norm = jnp.hypot(dx, dy)
    px, py = cx + rho * dx / norm, cy + rho * dy / norm
    gx = jnp.cos(phi) * px - jnp.sin(phi) * py  # rotate into the gear frame
    gy = jnp.sin(phi) * px + jnp.cos(phi) * py
    radius = jnp.hypot(gx, gy)
    from_space_centre = jnp.abs(jnp.arctan2(gx, gy))
    half = jnp.pi / z - from_space_centre
    return radius * jnp.cos(half), radius * jnp.sin(half)


def fillet_profile(pair: GearPair, member: int, n: int = 40) -> tuple[Float[Array, " n"], Float[Array, " n"]]:
    """(X, Y) of the root fillet of ``member`` (0 pinion, 1 gear), from the root circle to the involute start."""
    phi0, phi1 = _fillet_limits(pair, member)
    return _fillet_xy(pair, member, jnp.linspace(phi0, phi1, n))


def fillet_point_at_tangent(pair: GearPair, member: int, angle_deg: float = 30.0,
                            iterations: int = 48) -> tuple[Float[Array, ""], Float[Array, ""]]:
    """(X, Y) (m, tooth frame) of the root-fillet point whose tangent makes ``angle_deg`` with the tooth centre line
    (ISO 6336's 30° critical section; the default mouth of a root crack).

    The tangent turns from across the centre line (90°, at the root circle) to along the involute (a few degrees) as
    the rolling angle φ runs over the fillet: bisection on φ (``iterations`` halvings, fixed), then one Newton step
    so that the point is differentiable in the pair's leaves (implicit function theorem)."""
    phi0, phi1 = _fillet_limits(pair, member)
    target = jnp.deg2rad(angle_deg)

    def angle(phi):
        (_, _), (dx, dy) = jax.jvp(lambda p: _fillet_xy(pair, member, p), (phi,), (jnp.ones_like(phi),))
        return jnp.arctan2(jnp.abs(dy), dx)  # from the +X axis (the centre line)

    def halve(_, bounds):
        lo, hi = bounds
        mid = 0.5 * (lo + hi)
        steep = angle(mid) > target  # still below the 30° point (nearer the root circle)
        return jnp.where(steep, mid, lo), jnp.where(steep, hi, mid)

    lo, hi = jax.lax.fori_loop(0, iterations, halve, (phi0, phi1))
    phi = jax.lax.stop_gradient(0.5 * (lo + hi))
    g, dg = jax.jvp(angle, (phi,), (jnp.ones_like(phi),))
    phi = phi - (g - target) / dg + jax.lax.stop_gradient((g - target) / dg)  # value kept, derivative implicit
    return _fillet_xy(pair, member, phi)


def involute_profile(
    pair: GearPair, member: int, start_radius: Float[Array, ""], n: int = 60
) -> tuple[Float[Array, " n"], Float[Array, " n"]]:
    """(X, Y) of the involute flank from ``start_radius`` (≥ r_b) to the tip circle."""
    rb = pair.base_radius[member]
    radius = jnp.linspace(jnp.maximum(start_radius, rb), pair.tip_radius[member], n)
    half = pair.half_tooth_angle_base[member] - involute(jnp.arccos(jnp.clip(rb / radius, -1.0, 1.0)))
    return radius * jnp.cos(half), radius * jnp.sin(half)


def tooth_profile(pair: GearPair, member: int, n_fillet: int = 40, n_involute: int = 60):
    """The whole flank, root to tip: ``(X, Y)`` arrays of length n_fillet + n_involute (m)."""
    fx, fy = fillet_profile(pair, member, n_fillet)
    ix, iy = involute_profile(pair, member, jnp.hypot(fx[-1], fy[-1]), n_involute)
    return jnp.concatenate([fx, ix]), jnp.concatenate([fy, iy])
