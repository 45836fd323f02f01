"""The FRF error that the fits minimise.

For every measured entry (i, j) and frequency f_k the complex relative error

    e_ijk = w_ijk (A_ij(f_k; p) − Â_ij(f_k)) / s_ijk,   s_ijk = max(|Â_ij(f_k)|, ε ‖Â(f_k)‖_F)

(Â measured, A simulated; ε = ``floor``, 1e-3, keeps a nearly zero cross entry from dominating) enters the residual
vector r = (Re e, Im e) and the error E = ½ Σ r² / n over the n nonzero-weight real residuals. Relative to |Â|
it weighs a decade of response equally, so anti-resonances and the stiffness line count as much as the peaks; it is
the maximum-likelihood error when the FRF noise is proportional to |Â| (an H1 estimate: σ / |Â| ∝ √((1 − γ²) / γ²),
whence the coherence weight w = √(γ² / (1 − γ²)) of :class:`MeasuredFRF`) — and coherence is highest at the
resonances, so with measured coherence the peaks weigh most. ``resonance_weight`` γ_r > 0 multiplies w by
(s_ijk / ŝ_ij)^γ_r (ŝ_ij the RMS of s_ij over f), pulling the fit towards the peaks (γ_r = 1: absolute error);
use it when the model cannot fit every frequency, knowing that the reported intervals then assume the noise also
shrinks at the peaks.
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, Complex, Float

from ._measured import MeasuredFRF
from ._support_frf import SupportParams, support_frf


def residual_weight(measured: MeasuredFRF, resonance_weight: float = 0.0, floor: float = 1e-3) -> Float[Array, "F o i"]:
    """w / s of the module docstring, per entry (F, o, i); 0 where not measured."""
    a = jnp.abs(measured.frf)
    norm = jnp.sqrt(jnp.sum(a**2, axis=(-2, -1), keepdims=True))
    s = jnp.maximum(a, floor * norm)
    s = jnp.where(s > 0, s, 1.0)
    w = measured.weight / s
    if resonance_weight:
        rms = jnp.sqrt(jnp.mean(s**2, axis=-3, keepdims=True))
        w = w * (s / rms) ** resonance_weight
    return jnp.where(measured.weight > 0, w, 0.0)


def complex_residual(model_frf: Complex[Array, "F o i"], measured: MeasuredFRF, weight) -> Float[Array, " n"]:
    """r = (Re e, Im e) flattened, e = weight (A − Â)."""
    e = weight * (model_frf - measured.frf)
    return jnp.concatenate([e.real.ravel(), e.imag.ravel()])


def n_residuals(measured: MeasuredFRF) -> Array:
    """n: the number of real residuals with nonzero weight (2 per measured entry and frequency)."""
    return 2 * jnp.sum(measured.weight > 0)


def frf_residual(params: SupportParams, measured: MeasuredFRF, resonance_weight: float = 0.0,
                 floor: float = 1e-3) -> Float[Array, " n"]:
    """The residual vector r(p) of the support model against ``measured`` (module docstring); jit/vmap/grad."""
    w = residual_weight(measured, resonance_weight, floor)
    return complex_residual(support_frf(params, measured.frequency), measured, w)


def frf_error(params: SupportParams, measured: MeasuredFRF, resonance_weight: float = 0.0,
              floor: float = 1e-3) -> Float[Array, ""]:
    """E(p) = ½ Σ r² / n, the mean squared relative FRF error (a fit to 2 % noise ends near E = 2e-4 · w²/2)."""
    r = frf_residual(params, measured, resonance_weight, floor)
    return 0.5 * jnp.sum(r**2) / n_residuals(measured)
