"""The fit's parameters θ ↔ the physical support parameters, and the bounds.

θ = (ln k_xx/k̂_xx, ρ_kxy, ρ_kyx, ln k_yy/k̂_yy, ln c_xx/ĉ_xx, ρ_cxy, ρ_cyx, ln c_yy/ĉ_yy), in the order of
:data:`~jgear.updating.NAMES`: the direct terms by their logarithm about a reference (the initial guess k̂, ĉ), so
they stay positive and a factor of 10 is a step of 2.3 in any unit; the cross-coupled terms signed and scaled by
the direct ones, k_xy = ρ_kxy √(k_xx k_yy), c_xy = ρ_cxy √(c_xx c_yy), so ρ is dimensionless, O(0.1–1), and its
bound |ρ| ≤ ``coupling`` says "cross-coupling at most that fraction of the direct terms".
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..errors import JGearError
from ._support_frf import SupportParams


class SupportBounds(eqx.Module):
    """Box bounds of the support fit: direct stiffness (lo, hi) N/m and direct damping (lo, hi) N s/m per bearing,
    and the largest |cross-coupled / direct| ratio ``coupling``."""

    stiffness: tuple[float, float] = (1e3, 1e13)
    damping: tuple[float, float] = (1e-6, 1e8)
    coupling: float = 1.0


class SupportParameterisation(eqx.Module):
    """θ ↔ :class:`SupportParams` about the reference direct values (k̂_xx, k̂_yy, ĉ_xx, ĉ_yy) (module docstring)."""

    reference: Float[Array, "4"]
    mass: Float[Array, ""]
    bearings: int = eqx.field(static=True, default=2)

    @classmethod
    def about(cls, guess: SupportParams) -> "SupportParameterisation":
        """Reference = the guess's direct terms (which must be > 0)."""
        ref = jnp.stack([guess.stiffness[..., 0, 0], guess.stiffness[..., 1, 1], guess.damping[..., 0, 0],
                         guess.damping[..., 1, 1]], -1)
        if _concrete(ref) and not np.all(np.asarray(ref) > 0):
            raise JGearError(f"fit: the initial guess needs direct stiffness and damping > 0 (k_xx, k_yy, c_xx, c_yy), "
                             f"got {np.asarray(ref).tolist()}")
        return cls(ref, guess.mass, guess.bearings)

    def params(self, theta: Float[Array, "8"]) -> SupportParams:
        r = self.reference
        kxx, kyy = r[0] * jnp.exp(theta[0]), r[1] * jnp.exp(theta[3])
        cxx, cyy = r[2] * jnp.exp(theta[4]), r[3] * jnp.exp(theta[7])
        sk, sc = jnp.sqrt(kxx * kyy), jnp.sqrt(cxx * cyy)
        k = jnp.array([[kxx, theta[1] * sk], [theta[2] * sk, kyy]])
        c = jnp.array([[cxx, theta[5] * sc], [theta[6] * sc, cyy]])
        return SupportParams(k, c, self.mass, self.bearings)

    def values(self, theta: Float[Array, "8"]) -> Float[Array, "8"]:
        """The physical values (N/m, N s/m) in the order of :data:`NAMES`."""
        return self.params(theta).values()

    def theta(self, params: SupportParams) -> Float[Array, "8"]:
        k, c, r = params.stiffness, params.damping, self.reference
        sk, sc = jnp.sqrt(k[0, 0] * k[1, 1]), jnp.sqrt(c[0, 0] * c[1, 1])
        return jnp.stack([jnp.log(k[0, 0] / r[0]), k[0, 1] / sk, k[1, 0] / sk, jnp.log(k[1, 1] / r[1]),
                          jnp.log(c[0, 0] / r[2]), c[0, 1] / sc, c[1, 0] / sc, jnp.log(c[1, 1] / r[3])])

    def box(self, bounds: SupportBounds) -> tuple[Float[Array, "8"], Float[Array, "8"]]:
        """(lo, hi) of θ for the physical ``bounds``."""
        r = self.reference
        lk, hk = (jnp.log(b / r[:2]) for b in bounds.stiffness)
        lc, hc = (jnp.log(b / r[2:]) for b in bounds.damping)
        rho = jnp.full(2, float(bounds.coupling))
        lo = jnp.concatenate([lk[:1], -rho, lk[1:], lc[:1], -rho, lc[1:]])
        hi = jnp.concatenate([hk[:1], rho, hk[1:], hc[:1], rho, hc[1:]])
        return lo, hi


def _concrete(x) -> bool:
    import jax

    return not isinstance(x, jax.core.Tracer)
