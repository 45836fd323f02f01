"""Spectra with correct amplitude scaling, Welch's PSD and the Hilbert envelope."""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

_WINDOWS = ("rect", "hann", "flattop")


def window(name: str, n: int) -> Float[Array, " n"]:
    """Periodic (DFT-even) window of length n: "rect", "hann" or "flattop" (SRS flat top, 5 terms)."""
    k = jnp.arange(n) * (2 * jnp.pi / n)
    if name == "rect":
        return jnp.ones(n)
    if name == "hann":
        return 0.5 - 0.5 * jnp.cos(k)
    if name == "flattop":
        a = (0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368)
        return sum(((-1) ** i) * ai * jnp.cos(i * k) for i, ai in enumerate(a))
    raise ValueError(f"window: one of {_WINDOWS}, got {name!r}")


def amplitude_spectrum(x: Float[ArrayLike, "... n"], sample_rate: float, window_name: str = "hann"):
    """One-sided amplitude spectrum (f in Hz, amplitude in x's units): a sine of amplitude A on a bin reads A.

    The window's coherent gain Σw/n is divided out; the one-sided bins (not DC, not Nyquist) are doubled."""
    x = jnp.asarray(x, dtype=float)
    n = x.shape[-1]
    w = window(window_name, n)
    spec = jnp.abs(jnp.fft.rfft((x - x.mean(-1, keepdims=True)) * w, axis=-1)) / w.sum()
    double = jnp.ones(spec.shape[-1]).at[1:].set(2.0)
    if n % 2 == 0:
        double = double.at[-1].set(1.0)
    return jnp.fft.rfftfreq(n, 1.0 / sample_rate), spec * double


def welch_psd(x: Float[ArrayLike, "... n"], sample_rate: float, segment: int = 1024, overlap: float = 0.5,
              window_name: str = "hann"):
    """Welch's one-sided power spectral density (units²/Hz): mean of the windowed periodograms of segments of
    ``segment`` samples overlapping by ``overlap``, scaled by 1/(fs Σw²) so that its integral is the variance."""
    x = jnp.asarray(x, dtype=float)
    step = max(1, int(round(segment * (1 - overlap))))
    n_seg = 1 + (x.shape[-1] - segment) // step
    idx = jnp.arange(segment)[None, :] + step * jnp.arange(n_seg)[:, None]
    segs = x[..., idx]
    segs = segs - segs.mean(-1, keepdims=True)
    w = window(window_name, segment)
    p = jnp.abs(jnp.fft.rfft(segs * w, axis=-1)) ** 2 / (sample_rate * (w**2).sum())
    double = jnp.ones(p.shape[-1]).at[1:].set(2.0)
    if segment % 2 == 0:
        double = double.at[-1].set(1.0)
    return jnp.fft.rfftfreq(segment, 1.0 / sample_rate), (p * double).mean(-2)


def envelope(x: Float[ArrayLike, "... n"]) -> Float[Array, "... n"]:
    """|analytic signal| by the FFT Hilbert transform (the envelope of an amplitude-modulated carrier)."""
    x = jnp.asarray(x, dtype=float)
    n = x.shape[-1]
    h = jnp.zeros(n).at[0].set(1.0)
    if n % 2 == 0:
        h = h.at[1 : n // 2].set(2.0).at[n // 2].set(1.0)
    else:
        h = h.at[1 : (n + 1) // 2].set(2.0)
    return jnp.abs(jnp.fft.ifft(jnp.fft.fft(x, axis=-1) * h, axis=-1))


def band_pass(x: Float[ArrayLike, "... n"], sample_rate: float, low: float, high: float) -> Float[Array, "... n"]:
    """Zero-phase FFT band-pass: keeps the bins with low ≤ f ≤ high (Hz)."""
    x = jnp.asarray(x, dtype=float)
    f = jnp.fft.rfftfreq(x.shape[-1], 1.0 / sample_rate)
    keep = (f >= low) & (f <= high)
    return jnp.fft.irfft(jnp.where(keep, jnp.fft.rfft(x, axis=-1), 0.0), n=x.shape[-1], axis=-1)


def envelope_spectrum(x: Float[ArrayLike, "... n"], sample_rate: float, band: tuple[float, float] | None = None,
                      window_name: str = "hann"):
    """Amplitude spectrum of the Hilbert envelope, after an optional band-pass ``band`` = (low, high) Hz around a
    resonance or a mesh harmonic (the classic demodulation of bearing and local gear faults)."""
    if band is not None:
        x = band_pass(x, sample_rate, *band)
    return amplitude_spectrum(envelope(x), sample_rate, window_name)
