"""The tooth of one member as the faults see it: section, heights and roll positions (m, rad).

The tooth centre line runs from the gear centre; the involute flank point with parameter α (α = −α₁ at the contact
point, α₂ on the base circle) has half thickness h(α) = r_b [sin α + (α₂ − α) cos α] and lies at the distance
x(α) = r_b [cos α − (α₂ − α) sin α] from the gear centre. Fault positions on the profile are *heights*
u = x − r_f above the root circle along the centre line (the "distance from the tooth root" of the cylindrical-gear
fault study); positions across the face are z ∈ [0, b] from the front face.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .._members import MEMBERS as MEMBERS
from .._members import member_index as member_index
from ..geometry import GearPair, fillet_point_at_tangent
from ..tooth._tooth import involute_lower_limit


class ToothGeometry(eqx.Module):
    """Geometry of the teeth of one member, built by :meth:`of`."""

    base_radius: Float[Array, ""]
    root_radius: Float[Array, ""]
    tip_radius: Float[Array, ""]
    alpha2: Float[Array, ""]
    young: Float[Array, ""]
    poisson: Float[Array, ""]
    face_width: Float[Array, ""]
    sap_roll: Float[Array, ""]  # roll length at the start of active profile, m
    tip_roll: Float[Array, ""]
    mouth_height: Float[Array, ""]  # the root fillet's 30° tangent point: height above the root circle, m
    mouth_half_width: Float[Array, ""]  # ... and its half thickness, m (the default mouth of a root crack)
    teeth: int = eqx.field(static=True)

    @classmethod
    def of(cls, pair: GearPair, member: int) -> "ToothGeometry":
        i = member
        rho_tip = pair.tip_roll_length
        mouth_x, mouth_y = fillet_point_at_tangent(pair, i)
        return cls(
            base_radius=pair.base_radius[i],
            root_radius=pair.root_radius[i],
            tip_radius=pair.tip_radius[i],
            alpha2=pair.half_tooth_angle_base[i],
            young=pair.young,
            poisson=pair.poisson,
            face_width=pair.face_width,
            sap_roll=pair.line_of_action_length - rho_tip[1 - i],
            tip_roll=rho_tip[i],
            mouth_height=mouth_x - pair.root_radius[i],
            mouth_half_width=mouth_y,
            teeth=pair.teeth[i],
        )

    # ---- the section along the centre line ------------------------------------------------
    @property
    def root_end(self) -> Float[Array, ""]:
        """α at the root end of the modelled involute (α₂, or α₅ where the root circle lies above the base circle)."""
        return involute_lower_limit(self.base_radius, self.root_radius, self.alpha2)

    def half_thickness(self, alpha: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        a = jnp.asarray(alpha)
        return self.base_radius * (jnp.sin(a) + (self.alpha2 - a) * jnp.cos(a))

    def height(self, alpha: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """u(α) = x(α) − r_f, m."""
        a = jnp.asarray(alpha)
        return self.base_radius * (jnp.cos(a) - (self.alpha2 - a) * jnp.sin(a)) - self.root_radius

    def alpha_at_radius(self, radius: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        q = (jnp.asarray(radius) / self.base_radius) ** 2 - 1.0
        positive = q > 0.0
        return self.alpha2 - jnp.where(positive, jnp.sqrt(jnp.where(positive, q, 1.0)), 0.0)

    def alpha_at_height(self, u: Float[ArrayLike, "..."], iterations: int = 8) -> Float[Array, "..."]:
        """α of the involute point at height u (Newton on the monotone x(α); u on the involute part)."""
        u = jnp.asarray(u, dtype=float)
        a0 = self.alpha_at_radius(u + self.root_radius)

        def step(a, _):
            f = self.height(a) - u
            df = -self.base_radius * (self.alpha2 - a) * jnp.cos(a)
            return a - f / df, None

        a, _ = jax.lax.scan(step, a0, None, length=iterations)
        return a

    @property
    def tip_alpha(self) -> Float[Array, ""]:
        return self.alpha_at_radius(self.tip_radius)

    @property
    def widest_alpha(self) -> Float[Array, ""]:
        """α of the widest section of the modelled tooth: 0 (h = r_b α₂), or the root end if that lies above."""
        return jnp.minimum(0.0, self.root_end)

    def contact_height(self, alpha1: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Height u of the contact point for contact angle α₁."""
        return self.height(-jnp.asarray(alpha1))

    @property
    def active_heights(self) -> Float[Array, "2"]:
        """Heights of the start of active profile and of the tip, m."""
        sap = jnp.sqrt(self.base_radius**2 + self.sap_roll**2)
        return self.height(self.alpha_at_radius(jnp.stack([sap, self.tip_radius])))

    def roll_position(self, alpha1: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """ξ ∈ [0, 1]: position of the contact along the active profile, 0 at its start (SAP), 1 at the tip."""
        roll = self.base_radius * (jnp.asarray(alpha1) + self.alpha2)
        return (roll - self.sap_roll) / (self.tip_roll - self.sap_roll)
