"""ISO 6336-1:2019 method B: single-tooth stiffness c′ and mesh stiffness c_γα, c_γβ.

Units follow the standard: N/(mm·µm) per unit face width (1 N/(mm·µm) = 1e9 N/m²); multiply by b (m) and 1e9
for N/m. Constants as transcribed by several independent public implementations and reproduced on the
ISO/TR 6336-30 example.

    q′ = C1 + C2/z_n1 + C3/z_n2 + C4 x1 + C5 x1/z_n1 + C6 x2 + C7 x2/z_n2 + C8 x1² + C9 x2²   (mm·µm/N)
    c′_th = 1/q′,  c′ = c′_th C_M C_R C_B cos β (E/E_st),  c_γα = c′ (0.75 ε_α + 0.25),  c_γβ = 0.85 c_γα
    z_n = z/(cos²β_b cos β),  C_B = [1 + 0.5(1.2 − h_fP/m_n)][1 − 0.02(20° − α_n)]

Validity as the standard states it: x1 ≥ x2, −0.5 ≤ x1 + x2 ≤ 2; the factor 0.9 applies to c_γα when ε_α < 1.2.
The load correction for F_t K_A/b < 100 N/mm is not applied (it is not in the sources we could verify).
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ..geometry import GearPair

ISO_C = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)
E_STEEL = 206.0e9  # Pa, the reference modulus of method B


class IsoStiffness(eqx.Module):
    """Results of ISO 6336-1 method B, in N/(mm·µm); ``mesh_stiffness`` = c_γα·b in N/m."""

    normal_teeth: Float[Array, "2"]
    theoretical_single: Float[Array, ""]  # c′_th
    single: Float[Array, ""]  # c′
    mesh_alpha: Float[Array, ""]  # c_γα
    mesh_beta: Float[Array, ""]  # c_γβ
    face_width: Float[Array, ""]

    @property
    def mesh_stiffness(self) -> Float[Array, ""]:
        """c_γα b in N/m (the mean mesh stiffness ISO uses for the dynamic factor)."""
        return self.mesh_alpha * 1e9 * self.face_width

    @property
    def single_stiffness(self) -> Float[Array, ""]:
        """c′ b in N/m (one tooth pair, maximum)."""
        return self.single * 1e9 * self.face_width


def iso6336_stiffness(
    pair: GearPair,
    rack_dedendum_coeff: float | None = None,
    rim_factor: float = 1.0,
    body_factor: float = 0.8,
    transverse_contact_ratio: float | None = None,
) -> IsoStiffness:
    """ISO 6336-1 method B stiffness of ``pair``.

    Args:
        pair: the gear pair (E of both members taken equal; the modulus ratio E/206 GPa is applied).
        rack_dedendum_coeff: h_fP/m_n of the basic rack (default h_a* + c* of the pair).
        rim_factor: C_R (1 for solid gears).
        body_factor: C_M, the theoretical-to-measured correction (0.8 for solid disc gears).
        transverse_contact_ratio: ε_α to use (default: the pair's own).
    """
    c = ISO_C
    beta = pair.helix_angle
    cos_bb = jnp.cos(pair.base_helix_angle)
    zn = pair.z / (cos_bb**2 * jnp.cos(beta))
    x1, x2 = pair.profile_shift[0], pair.profile_shift[1]
    q = (
        c[0]
        + c[1] / zn[0]
        + c[2] / zn[1]
        + c[3] * x1
        + c[4] * x1 / zn[0]
        + c[5] * x2
        + c[6] * x2 / zn[1]
        + c[7] * x1**2
        + c[8] * x2**2
    )
    cth = 1.0 / q
    hfp = pair.addendum_coeff + pair.clearance_coeff if rack_dedendum_coeff is None else rack_dedendum_coeff
    cb = (1.0 + 0.5 * (1.2 - hfp)) * (1.0 - 0.02 * (20.0 - jnp.degrees(pair.pressure_angle)))
    cp = cth * body_factor * rim_factor * cb * jnp.cos(beta) * pair.young / E_STEEL
    eps = pair.transverse_contact_ratio if transverse_contact_ratio is None else transverse_contact_ratio
    cga = cp * (0.75 * eps + 0.25) * jnp.where(eps < 1.2, 0.9, 1.0)
    return IsoStiffness(zn, cth, cp, cga, 0.85 * cga, pair.face_width)
