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
    return (tsa.max(-1) - tsa.min(-1)) / jnp.where(mask, spec, 0.0).sum(-1)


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


def nb4(tsa, teeth: int, half_band: int | None = None, reference_variance=None):
    """NB4 (Zakrajsek et al. 1993): the NA4 statistic of the envelope of the TSA band-passed about the first mesh
    harmonic (orders z ± ``half_band``, default z // 2 − 1: the sidebands up to half way to the neighbours) — local
    tooth damage modulates the mesh carrier, and the envelope shows it. Normalised by ``reference_variance`` (the
    run's mean envelope variance) or by this record's."""
    from ._spectrum import envelope

    tsa = jnp.asarray(tsa, dtype=float)
    hb = max(1, teeth // 2 - 1) if half_band is None else int(half_band)
    k = jnp.arange(tsa.shape[-1] // 2 + 1)
    band = jnp.fft.irfft(jnp.where(jnp.abs(k - teeth) <= hb, jnp.fft.rfft(tsa), 0.0), n=tsa.shape[-1])
    m4, m2 = _central(envelope(band), 4)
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
    spec = jnp.abs(jnp.fft.rfft(tsa - tsa.mean(-1, keepdims=True))) * 2 / tsa.shape[-1]
    return (spec[..., teeth - 1] + spec[..., teeth + 1]) / rms(tsa - tsa.mean(-1, keepdims=True))


def sideband_level(tsa, teeth: int, orders: int = 3, max_order: int | None = None):
    """Sideband level: the RMS of the sidebands n·z ± k (k = 1 … ``orders``) of every mesh harmonic up to
    ``max_order`` over the RMS of those mesh harmonics. Unlike the sideband level factor (first harmonic only), it
    does not depend on which mesh harmonic a resonance amplifies (on the 23/84 pair at 1500 rpm the acceleration's
    first mesh harmonic is 60 dB below its 13th)."""
    tsa = jnp.asarray(tsa, dtype=float)
    spec = jnp.abs(jnp.fft.rfft(tsa - tsa.mean(-1, keepdims=True))) ** 2
    k = jnp.arange(spec.shape[-1])
    top = spec.shape[-1] - 1 if max_order is None else max_order
    mesh = (k % teeth == 0) & (k > 0) & (k <= top)
    side = jnp.zeros_like(mesh)
    for s in range(1, orders + 1):
        side = side | ((((k + s) % teeth == 0) | ((k - s) % teeth == 0)) & (k > s) & (k <= top))
    side = side & ~mesh
    return jnp.sqrt(jnp.where(side, spec, 0.0).sum(-1) / jnp.where(mesh, spec, 0.0).sum(-1))


def indicators(tsa, teeth: int, shaft_orders: int = 3) -> dict:
    """Every TSA-based indicator of a shaft's TSA (one revolution; ``teeth`` of that shaft's gear) as a dict of
    scalars: rms, peak, crest_factor, kurtosis, fm0, fm4, na4, nb4, m6a, m8a, energy_ratio, sideband_level_factor,
    sideband_level."""
    tsa = jnp.asarray(tsa, dtype=float)
    return {
        "rms": rms(tsa - tsa.mean(-1, keepdims=True)), "peak": peak(tsa - tsa.mean(-1, keepdims=True)),
        "crest_factor": crest_factor(tsa - tsa.mean(-1, keepdims=True)),
        "kurtosis": kurtosis(tsa), "fm0": fm0(tsa, teeth), "fm4": fm4(tsa, teeth, shaft_orders),
        "na4": na4(tsa, teeth, shaft_orders), "nb4": nb4(tsa, teeth), "m6a": m6a(tsa, teeth, shaft_orders),
        "m8a": m8a(tsa, teeth, shaft_orders), "energy_ratio": energy_ratio(tsa, teeth, shaft_orders),
        "sideband_level_factor": sideband_level_factor(tsa, teeth), "sideband_level": sideband_level(tsa, teeth),
    }
