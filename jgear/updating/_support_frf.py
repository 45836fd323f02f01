"""The 2-DOF support model and its acceleration FRF, after *Dynamic Modeling and Analysis of Cylindrical Gears with
Faults* (the cylindrical-gear fault study, docs/references.md).

A member's shaft, two bearings and the housing (as in the study) is a mass m on two identical bearings in x and y:

    m ẍ + 2 (c_xx ẋ + c_xy ẏ + k_xx x + k_xy y) = f_x
    m ÿ + 2 (c_yx ẋ + c_yy ẏ + k_yx x + k_yy y) = f_y

(k_ij, c_ij per bearing: the force in direction i due to a motion in direction j). With f = F e^{jωt} and the
steady state x = X e^{jωt}, the dynamic stiffness is D(ω) = −ω² m I + 2jω C + 2K and the acceleration FRF
(accelerance, m/s² per N) A(ω) = −ω² D(ω)⁻¹. Dividing D by −ω² gives B = m I − 2jC/ω − 2K/ω², so A = B⁻¹:

    A = 1/H [[m − 2jc_yy/ω − 2k_yy/ω²,  2k_xy/ω² + 2jc_xy/ω],
             [2k_yx/ω² + 2jc_yx/ω,       m − 2jc_xx/ω − 2k_xx/ω²]]
    H = det B = (m − 2jc_xx/ω − 2k_xx/ω²)(m − 2jc_yy/ω − 2k_yy/ω²) − (2k_xy/ω² + 2jc_xy/ω)(2k_yx/ω² + 2jc_yx/ω)

which is the study's printed form, entry for entry (the off-diagonal signs come from B_xy = −(2k_xy/ω² + 2jc_xy/ω)
and the adjugate's minus sign). Its left-hand side [X, Y] must be read as the complex *acceleration* amplitudes, and
the signs of the j terms hold for the e^{jωt} convention (with e^{−jωt} every j changes sign). The cross-coupled
k_xy ≠ k_yx make A non-symmetric (no reciprocity), as for fluid-film bearings.

The gear model (:class:`~jgear.dynamics.BendingTorsionPair`) takes the *total* support of a member, 2K and 2C:
:meth:`SupportParams.total_stiffness`.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Complex, Float

from ..dynamics._base import check_positive

#: The eight support parameters in the order of :meth:`SupportParams.values`.
NAMES = ("k_xx", "k_xy", "k_yx", "k_yy", "c_xx", "c_xy", "c_yx", "c_yy")
#: Their units.
UNITS = ("N/m",) * 4 + ("N s/m",) * 4
#: True for the direct (positive) terms.
DIRECT = (True, False, False, True, True, False, False, True)


class SupportParams(eqx.Module):
    """Per-bearing support of one member: stiffness K (2, 2) N/m, damping C (2, 2) N s/m, supported mass m (kg),
    ``bearings`` identical bearings (2 in the study, static). Entry (i, j) is the force in i due to motion in j.

    Example: ``SupportParams.from_values(k_xx=5e7, k_yy=8e7, c_xx=200.0, c_yy=300.0, mass=5.0, k_xy=1e7)``.
    """

    stiffness: Float[Array, "2 2"]
    damping: Float[Array, "2 2"]
    mass: Float[Array, ""]
    bearings: int = eqx.field(static=True, default=2)

    def __init__(self, stiffness, damping, mass, bearings: int = 2):
        stiffness = jnp.asarray(stiffness, dtype=float)
        damping = jnp.asarray(damping, dtype=float)
        check_positive("support.stiffness (diagonal)", jnp.diagonal(stiffness, axis1=-2, axis2=-1))
        check_positive("support.damping (diagonal)", jnp.diagonal(damping, axis1=-2, axis2=-1), allow_zero=True)
        check_positive("support.mass", mass)
        self.stiffness = stiffness
        self.damping = damping
        self.mass = jnp.asarray(mass, dtype=float)
        self.bearings = int(bearings)

    @classmethod
    def from_values(cls, k_xx, k_yy, c_xx, c_yy, mass, k_xy=0.0, k_yx=0.0, c_xy=0.0, c_yx=0.0, bearings: int = 2):
        """From the named per-bearing values (N/m, N s/m, kg)."""
        return cls.from_vector(jnp.stack([jnp.asarray(v, dtype=float) for v in
                                          (k_xx, k_xy, k_yx, k_yy, c_xx, c_xy, c_yx, c_yy)], -1), mass, bearings)

    @classmethod
    def from_vector(cls, values: Float[ArrayLike, "... 8"], mass, bearings: int = 2) -> "SupportParams":
        """From the eight values in the order :data:`NAMES`."""
        v = jnp.asarray(values, dtype=float)
        return cls(v[..., :4].reshape(v.shape[:-1] + (2, 2)), v[..., 4:].reshape(v.shape[:-1] + (2, 2)), mass, bearings)

    def values(self) -> Float[Array, "... 8"]:
        """(k_xx, k_xy, k_yx, k_yy, c_xx, c_xy, c_yx, c_yy), per bearing."""
        lead = self.stiffness.shape[:-2]
        return jnp.concatenate([self.stiffness.reshape(lead + (4,)), self.damping.reshape(lead + (4,))], -1)

    def total_stiffness(self) -> Float[Array, "2 2"]:
        """The member's support stiffness as the gear model takes it: bearings × K (N/m)."""
        return self.bearings * self.stiffness

    def total_damping(self) -> Float[Array, "2 2"]:
        """bearings × C (N s/m)."""
        return self.bearings * self.damping

    def natural_frequencies(self) -> Float[Array, "2"]:
        """Undamped natural frequencies √(eig(bearings K / m)) / 2π (Hz, ascending; real part for a
        non-symmetric K)."""
        lam = jnp.linalg.eigvals(self.total_stiffness() / self.mass)
        return jnp.sort(jnp.sqrt(lam.real)) / (2 * jnp.pi)

    def damping_ratios(self) -> Float[Array, "2"]:
        """Direct damping ratios ζ_i = n c_ii / (2 √(n k_ii m)) of the uncoupled x and y oscillators (n bearings)."""
        k = jnp.diagonal(self.stiffness, axis1=-2, axis2=-1)
        c = jnp.diagonal(self.damping, axis1=-2, axis2=-1)
        return c * self.bearings / (2 * jnp.sqrt(self.bearings * k * self.mass))


def _omega(frequency):
    return 2 * jnp.pi * jnp.asarray(frequency, dtype=float)


def dynamic_stiffness(params: SupportParams, frequency: Float[ArrayLike, " F"]) -> Complex[Array, "F 2 2"]:
    """D(ω) = −ω² m I + n jω C + n K (N/m) at the frequencies f (Hz), n = ``params.bearings`` (e^{jωt})."""
    w = _omega(frequency)[:, None, None]
    n = params.bearings
    return -(w**2) * params.mass * jnp.eye(2) + n * 1j * w * params.damping + n * params.stiffness


def support_frf(params: SupportParams, frequency: Float[ArrayLike, " F"],
                quantity: str = "acceleration") -> Complex[Array, "F 2 2"]:
    """The FRF matrix of the support at frequencies f (Hz, > 0), the study's closed form (module docstring).

    Entry (i, j) is the response in direction i to a force in direction j. ``quantity``: "acceleration" (m/s²/N,
    default), "velocity" (m/s/N) or "displacement" (m/N). Vectorised over f; differentiable in every parameter;
    works under jit/vmap/grad.
    """
    w = _omega(frequency)
    n = params.bearings
    k, c, m = params.stiffness, params.damping, params.mass
    b = lambda i, j: n * k[i, j] / w**2 + n * 1j * c[i, j] / w
    bxx, byy = m - b(0, 0), m - b(1, 1)
    bxy, byx = b(0, 1), b(1, 0)
    h = bxx * byy - bxy * byx
    acc = jnp.stack([jnp.stack([byy, bxy], -1), jnp.stack([byx, bxx], -1)], -2) / h[:, None, None]
    return convert(acc, frequency, "acceleration", quantity)


_POWER = {"displacement": 0, "velocity": 1, "acceleration": 2}


def convert(frf, frequency, source: str, target: str):
    """An FRF of one response quantity as another: multiply by (jω)^(p_target − p_source) with p = 0, 1, 2 for
    displacement, velocity, acceleration."""
    for q in (source, target):
        if q not in _POWER:
            raise ValueError(f"quantity: one of {tuple(_POWER)}, got {q!r}")
    p = _POWER[target] - _POWER[source]
    if p == 0:
        return frf
    jw = 1j * _omega(frequency)
    return frf * (jw**p).reshape((-1,) + (1,) * (jnp.ndim(frf) - 1))
