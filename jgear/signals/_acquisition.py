"""The acquisition chain of a simulated record: an oversampled converter with a linear-phase decimation filter.

A real record is band-limited below its Nyquist frequency by the anti-alias filter (design.md). A simulated channel
sampled directly is not: the mesh stiffness jumps at tooth engagement, so accelerations and forces jump too, their
spectra fall only as 1/f, and every mesh harmonic above Nyquist folds onto a non-mesh order (with 51.2 kHz and a
40 Hz pinion, harmonic 47 of a 23-tooth mesh lands on order 1280 − 1081 = 199). Those folded tones are deterministic
and shaft-synchronous: they survive time-synchronous averaging and ruin the difference signal (a healthy FM4 of ~30
instead of 3). Here the model is sampled at ``factor`` × the output rate, filtered by a linear-phase FIR that is flat
to ``passband`` and stops from ``stopband`` (fractions of the output rate), and decimated. For an acceleration the
filter also differentiates twice the sampled displacement, which is C¹ (its spectrum falls as 1/f³): what still
folds is far below the mesh fundamental (a directly sampled acceleration folds at ~−30 dB, a differentiated velocity
at ~−40 dB: both enough to make a healthy FM4 meaningless).
"""

from __future__ import annotations

import numpy as np
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float


def decimation_filter(output_rate: float, factor: int = 2, derivative: int = 0, taps: int = 383,
                      passband: float = 0.42, stopband: float = 0.5, beta: float = 10.0) -> np.ndarray:
    """FIR taps (odd length) at the input rate factor·output_rate: the band-limited ``derivative``-th derivative
    (d/dt)^n with a raised-cosine edge from ``passband`` to ``stopband`` × output_rate, by frequency sampling on a
    fine grid and a Kaiser window (defaults: flat to 4e-8 in the passband, a sine's derivative to 5e-9). Units: the output of a derivative is in x's units
    per second^n."""
    if taps % 2 == 0:
        raise ValueError(f"decimation_filter.taps: must be odd (linear phase, integer delay), got {taps}")
    rate = factor * output_rate
    n_fft = 1 << 16
    f = np.fft.rfftfreq(n_fft, 1.0 / rate)
    lo, hi = passband * output_rate, stopband * output_rate
    edge = np.clip((f - lo) / (hi - lo), 0.0, 1.0)
    amp = 0.5 * (1 + np.cos(np.pi * edge))
    resp = amp * (2j * np.pi * f) ** derivative
    h = np.fft.irfft(resp, n=n_fft)  # zero-phase impulse response, centred on sample 0
    half = taps // 2
    h = np.concatenate([h[-half:], h[: half + 1]]) * np.kaiser(taps, beta)
    return h


def decimate(x: Float[ArrayLike, "... n"], filt: np.ndarray, factor: int) -> Float[Array, "... m"]:
    """Filter by ``filt`` (its 'valid' part only: no edge effects) and keep every ``factor``-th sample. Output sample
    k sits at input sample factor·k + (len(filt) − 1)/2."""
    import jax

    x = jnp.asarray(x, dtype=float)
    h = jnp.asarray(filt)
    conv = lambda r: jnp.convolve(r, h, mode="valid")  # noqa: E731  y(i + half) = Σ_m h(m) x(i + half − m)
    y = conv(x) if x.ndim == 1 else jax.vmap(conv)(x.reshape(-1, x.shape[-1])).reshape(x.shape[:-1] + (-1,))
    return y[..., ::factor]


def acquisition_filter(output_rate: float, factor: int = 2, derivative: int = 0) -> np.ndarray:
    """The decimation filter jgear's sweeps use: for a value or a first derivative 383 Kaiser-windowed taps (flat to
    4e-8, a sine's derivative to 5e-9); for a second derivative 511 unwindowed taps (a window's smoothing adds a
    constant to −ω²: with none, a sine's second derivative is right to 2e-4 at 920 Hz, 5e-6 at 15 kHz, and the
    stopband from 0.58 of the output rate is ~100 dB down)."""
    if derivative == 2:
        return decimation_filter(output_rate, factor, 2, taps=511, beta=0.0)
    return decimation_filter(output_rate, factor, derivative)
