"""Gear errors as Fourier series of the gear angle (Lees, Friswell & Litak 2011): an excitation of the dynamics
(the transmission error the mesh interface adds to the approach), not a fault of the tooth the stiffness reads.

Lees et al. write the errors of gear i as e_i(φ_i) = Σ_n α_in cos(n φ_i + β_in), in radians of tooth phase
(N φ − e(φ) counts the teeth through the mesh), so the constraint is N₂φ₂ + N₃φ₃ = e₂(φ₂) + e₃(φ₃). A tooth-phase
error e on a gear of N teeth and base radius r_b moves its flank along the line of action by r_b e / N = p_b e / 2π,
the same for both gears. jgear stores the series as displacement along the line of action (m), so the
transmission-error excitation of the mesh is simply e(θ) = e_pinion(θ) + e_gear(θ_gear), each a function of its own
gear's angle, not of time; :meth:`FourierGearError.tooth_phase` gives Lees' α_n back.

Built from: eccentricity/runout (harmonic 1), tooth spacing (pitch) errors (the Fourier series of the cumulative
pitch deviation, a step per tooth) and the tooth-meshing harmonic (harmonic z).
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .._members import member_index
from ..errors import CaseError
from ..faults._base import check_severities, concrete


class FourierGearError(eqx.Module):
    """e(φ) = Σ_k a_k cos(n_k φ + β_k), m along the line of action, φ the member's angle (rad).

    Args:
        member: "pinion" or "gear" (static).
        harmonics: the orders n_k (static tuple of positive integers).
        amplitudes, phases: a_k (m, ≥ 0) and β_k (rad), shape (K,).
    """

    member: str = eqx.field(static=True)
    harmonics: tuple[int, ...] = eqx.field(static=True)
    amplitudes: Float[Array, " K"]
    phases: Float[Array, " K"]

    def __init__(self, member, harmonics, amplitudes, phases=None):
        self.member = member
        self.harmonics = tuple(int(n) for n in np.atleast_1d(harmonics))
        if any(n < 1 for n in self.harmonics):
            raise CaseError(f"fault.harmonics: orders must be positive integers, got {self.harmonics}")
        self.amplitudes = jnp.atleast_1d(jnp.asarray(amplitudes, dtype=float))
        self.phases = jnp.zeros_like(self.amplitudes) if phases is None else jnp.atleast_1d(jnp.asarray(phases, float))
        if self.amplitudes.shape != (len(self.harmonics),) or self.phases.shape != self.amplitudes.shape:
            raise CaseError("fault.amplitudes: need one amplitude and one phase per harmonic")

    def check(self) -> None:
        """Concrete bounds (raise :class:`CaseError` naming the key): the member, finite amplitudes >= 0."""
        member_index(self.member)
        check_severities(f"fault.{type(self).__name__}", {"amplitude": self.amplitudes})

    def __call__(self, angle: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """e(φ), m."""
        n = jnp.asarray(self.harmonics, dtype=float)
        phi = jnp.asarray(angle)[..., None]
        return (self.amplitudes * jnp.cos(n * phi + self.phases)).sum(-1)

    def derivative(self, angle: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """de/dφ, m/rad (the parametric terms D(t) of Lees et al. come from it)."""
        n = jnp.asarray(self.harmonics, dtype=float)
        phi = jnp.asarray(angle)[..., None]
        return -(self.amplitudes * n * jnp.sin(n * phi + self.phases)).sum(-1)

    def second_derivative(self, angle: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """d²e/dφ², m/rad²."""
        n = jnp.asarray(self.harmonics, dtype=float)
        phi = jnp.asarray(angle)[..., None]
        return -(self.amplitudes * n**2 * jnp.cos(n * phi + self.phases)).sum(-1)

    def tooth_phase(self, base_radius: Float[ArrayLike, ""], teeth: int) -> Float[Array, " K"]:
        """Lees' amplitudes α_n in radians of tooth phase: α = a N / r_b."""
        return self.amplitudes * teeth / jnp.asarray(base_radius)

    @classmethod
    def from_tooth_phase(cls, member, harmonics, alphas, phases, base_radius, teeth) -> "FourierGearError":
        """From Lees' α_n (rad of tooth phase) and β_n: a_n = α_n r_b / N."""
        return cls(member, harmonics, jnp.asarray(alphas, float) * jnp.asarray(base_radius) / teeth, phases)


def eccentricity(member: str, amplitude: Float[ArrayLike, ""], phase: Float[ArrayLike, ""] = 0.0) -> FourierGearError:
    """Eccentricity or radial runout e (m): once per revolution along the line of action, e cos(φ + β)."""
    return FourierGearError(member, (1,), jnp.atleast_1d(amplitude), jnp.atleast_1d(phase))


def mesh_harmonic(member: str, teeth: int, amplitude, phase=0.0, order: int = 1) -> FourierGearError:
    """The tooth-meshing error: harmonic ``order``·z of the member's angle (m)."""
    return FourierGearError(member, (order * teeth,), jnp.atleast_1d(amplitude), jnp.atleast_1d(phase))


def spacing_errors(member: str, deviations: Float[ArrayLike, " z"], n_harmonics: int | None = None) -> FourierGearError:
    """Tooth spacing errors: the cumulative pitch deviation F_k (m along the line of action) of each tooth k, held
    while tooth k is in mesh (φ ∈ [2πk/z − π/z, 2πk/z + π/z)), as its Fourier series up to ``n_harmonics``
    (default z − 1, the mesh harmonic itself excluded: that is the tooth-meshing error).

    The mean of F_k is removed (it is a rigid rotation). Coefficients of the step function: for harmonic n,
    c_n = (2/z) sinc(n/z) Σ_k F_k e^{−i n φ_k}, so e(φ) = Σ_n |c_n| cos(nφ + arg c_n).
    """
    f = np.asarray(deviations, dtype=float) if concrete(deviations) else None
    if f is None or f.ndim != 1:
        raise CaseError("fault.deviations: expected one cumulative pitch deviation per tooth")
    z = f.size
    n_max = z - 1 if n_harmonics is None else int(n_harmonics)
    n = np.arange(1, n_max + 1)
    phik = 2 * np.pi * np.arange(z) / z
    f = f - f.mean()
    c = (2.0 / z) * np.sinc(n / z) * (f[None, :] * np.exp(-1j * n[:, None] * phik[None, :])).sum(-1)
    return FourierGearError(member, tuple(int(k) for k in n), np.abs(c), np.angle(c))
