"""Condition indicators (Zakrajsek, Townsend & Decker 1993, NASA TM-105950; Decker 2002; Lebold, McClintic,
Campbell, Byington & Maynard 2000, "Review of vibration analysis methods for gearbox diagnostics"). Moments are
about the mean; a record is the last axis."""

from __future__ import annotations

import jax.numpy as jnp

from ._tsa import difference_signal, regular_signal, residual_signal


def _central(x, k):
    x = jnp.asarray(x, dtype=float)
    d = x - x.mean(-1, keepdims=True)
    return (d**k).mean(-1), (d**2).mean(-1)


def rms(x):
    """Root mean square (about zero)."""
    x = jnp.asarray(x, dtype=float)
    return jnp.sqrt((x**2).mean(-1))


def peak(x):
    """Largest absolute value."""
    return jnp.abs(jnp.asarray(x, dtype=float)).max(-1)


def crest_factor(x):
    """Peak / RMS (a sine: √2)."""
    return peak(x) / rms(x)


def kurtosis(x):
    """Normalised fourth moment m₄/m₂² (a sine: 1.5; Gaussian noise: 3)."""
    m4, m2 = _central(x, 4)
    return m4 / m2**2


def fm0(tsa, teeth: int, harmonics: int | None = None):
    """FM0 (Stewart 1977, as in Zakrajsek et al.): peak-to-peak of the TSA over the sum of the mesh-harmonic
    amplitudes (all harmonics n·z below Nyquist unless ``harmonics``)."""
    tsa = jnp.asarray(tsa, dtype=float)
    n = tsa.shape[-1]
    spec = jnp.abs(jnp.fft.rfft(tsa)) * 2 / n
    k = jnp.arange(spec.shape[-1])
    top = (spec.shape[-1] - 1) if harmonics is None else harmonics * teeth
    mask = (k % teeth == 0) & (k > 0) & (k <= top)
    return (tsa.max() - tsa.min()) / jnp.where(mask, spec, 0.0).sum()


def fm4(tsa, teeth: int, shaft_orders: int = 3):
    """FM4: the kurtosis of the difference signal (≈ 3 for a healthy gear)."""
    return kurtosis(difference_signal(tsa, teeth, shaft_orders))


def na4(tsa, teeth: int, shaft_orders: int = 3, reference_variance=None):
    """NA4: the fourth moment of the residual over the square of its variance. Zakrajsek et al. normalise by the mean
    variance of the residuals of the run so far (``reference_variance``; default this record's, which is then the
    residual's kurtosis)."""
    r = residual_signal(tsa, teeth, shaft_orders)
    m4, m2 = _central(r, 4)
    ref = m2 if reference_variance is None else reference_variance
    return m4 / ref**2


def m6a(tsa, teeth: int, shaft_orders: int = 3):
    """M6A (Martin 1989): normalised sixth moment of the difference signal, m₆/m₂³."""
    m6, m2 = _central(difference_signal(tsa, teeth, shaft_orders), 6)
    return m6 / m2**3


def m8a(tsa, teeth: int, shaft_orders: int = 3):
    """M8A (Martin 1989): normalised eighth moment of the difference signal, m₈/m₂⁴."""
    m8, m2 = _central(difference_signal(tsa, teeth, shaft_orders), 8)
    return m8 / m2**4


def energy_ratio(tsa, teeth: int, shaft_orders: int = 3):
    """Energy ratio (Swansson 1980): RMS of the difference signal over RMS of the regular signal."""
    return rms(difference_signal(tsa, teeth, shaft_orders)) / rms(regular_signal(tsa, teeth, shaft_orders))


def sideband_table(x, sample_rate: float, mesh_hz: float, shaft_hz: dict, harmonics: int = 3, orders: int = 3,
                   window_name: str = "hann"):
    """Levels of the mesh harmonics and their sidebands: for each shaft (name → Hz), an array (harmonics, 2·orders+1)
    of the amplitude at n·f_m + k·f_shaft, k = −orders … orders (k = 0: the mesh harmonic itself), read at the nearest
    bin of the amplitude spectrum (use whole revolutions of every shaft, so each line is on a bin)."""
    from ._spectrum import amplitude_spectrum

    f, amp = amplitude_spectrum(x, sample_rate, window_name)
    df = f[1] - f[0]
    n = jnp.arange(1, harmonics + 1)[:, None]
    k = jnp.arange(-orders, orders + 1)[None, :]
    out = {}
    for name, fs in shaft_hz.items():
        idx = jnp.clip(jnp.round((n * mesh_hz + k * fs) / df).astype(int), 0, f.size - 1)
        out[name] = amp[..., idx]
    return out


def sideband_level_factor(tsa, teeth: int):
    """Sideband level factor (Lebold et al. 2000): the sum of the first-order sideband amplitudes about the first mesh
    harmonic (orders z ± 1 of the TSA of one revolution) over the RMS of the TSA."""
    tsa = jnp.asarray(tsa, dtype=float)
    spec = jnp.abs(jnp.fft.rfft(tsa - tsa.mean())) * 2 / tsa.shape[-1]
    return (spec[teeth - 1] + spec[teeth + 1]) / rms(tsa - tsa.mean())
