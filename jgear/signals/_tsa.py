"""Angular resampling and time-synchronous averaging (TSA), and the signals derived from the TSA.

The TSA of a shaft averages the record over whole revolutions of that shaft, sampled at ``samples_per_rev`` equal
angles: what is synchronous with the shaft adds coherently, the rest averages out (noise power falls as 1/N for N
revolutions, 10 log₁₀N dB). From the TSA of one revolution (orders = harmonics of the shaft):

* regular signal: the shaft orders and the mesh orders (n·z) — what a healthy gear gives;
* residual signal: TSA minus the shaft orders and the mesh harmonics;
* difference signal: TSA minus the regular signal and the first-order sidebands of the mesh harmonics (n·z ± 1)
  (Zakrajsek, Townsend & Decker 1993; Lebold et al. 2000).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..errors import JGearError

#: the largest ratio of consecutive tachometer intervals the resampler accepts: linear interpolation of the pulse
#: count assumes the speed nearly constant over one interval.
MAX_INTERVAL_RATIO = 1.2


def check_finite(x, name: str = "record"):
    """``x`` as a float array; NaN or inf samples are an error naming ``name`` and the first bad index (at once for
    a concrete array, when it runs under jit)."""
    x = jnp.asarray(x, dtype=float)
    if isinstance(x, jax.core.Tracer):
        return eqx.error_if(x, ~jnp.all(jnp.isfinite(x)), f"{name}: has NaN or infinite samples")
    bad = np.flatnonzero(~np.isfinite(np.asarray(x)))
    if bad.size:
        raise JGearError(f"{name}: {bad.size} NaN or infinite samples (first at index {int(bad[0])})")
    return x


def check_revolutions(n_revs, minimum: int = 3, name: str = "record"):
    """A TSA needs at least ``minimum`` whole revolutions of its shaft (three for the slowest shaft: the average of
    fewer does not separate synchronous from non-synchronous parts)."""
    if not isinstance(n_revs, jax.core.Tracer) and int(n_revs) < minimum:
        raise JGearError(f"{name}: holds {int(n_revs)} whole revolution(s) of the shaft; "
                         f"the TSA needs at least {minimum}")


def angle_from_tachometer(pulse_times: Float[ArrayLike, " P"], t: Float[ArrayLike, " n"], pulses_per_rev: int = 1):
    """Shaft angle (rad) at times t from tachometer pulse times (one or more pulses per revolution), by linear
    interpolation of the pulse count (extrapolated at the ends with the nearest interval's speed)."""
    pulse_times = check_finite(pulse_times, "tachometer")
    if not isinstance(pulse_times, jax.core.Tracer):
        p = np.asarray(pulse_times)
        if p.size < 3:
            raise JGearError(f"tachometer: needs at least 3 pulses, got {p.size}")
        d = np.diff(p)
        if np.any(d <= 0):
            raise JGearError(f"tachometer: pulse times must increase (pulse {int(np.argmax(d <= 0)) + 1})")
        ratio = np.maximum(d[1:] / d[:-1], d[:-1] / d[1:])
        if ratio.max() > 1.8:
            i = int(np.argmax(ratio))
            raise JGearError(f"tachometer: interval {i + 1} is {ratio[i]:.2f}x its neighbour: missing or extra pulses "
                             f"near t = {p[i + 1]:.6g} s")
        if ratio.max() > MAX_INTERVAL_RATIO:
            i = int(np.argmax(ratio))
            raise JGearError(f"tachometer: the speed changes by {100 * (ratio[i] - 1):.0f} % "
                             f"between consecutive pulses near t = {p[i + 1]:.6g} s; "
                             f"the resampler handles at most {100 * (MAX_INTERVAL_RATIO - 1):.0f} %")
    count = jnp.arange(pulse_times.size) * (2 * jnp.pi / pulses_per_rev)
    t = jnp.asarray(t, dtype=float)
    inside = jnp.interp(t, pulse_times, count)
    lo = count[0] + (t - pulse_times[0]) * (count[1] - count[0]) / (pulse_times[1] - pulse_times[0])
    hi = count[-1] + (t - pulse_times[-1]) * (count[-1] - count[-2]) / (pulse_times[-1] - pulse_times[-2])
    return jnp.where(t < pulse_times[0], lo, jnp.where(t > pulse_times[-1], hi, inside))


def sinc_interpolate(x: Float[ArrayLike, " n"], position: Float[ArrayLike, "..."], half_width: int = 16,
                     beta: float = 8.0) -> Float[Array, "..."]:
    """Band-limited interpolation of a uniformly sampled record at fractional sample ``position``s: a Kaiser-windowed
    sinc over 2·half_width samples (flat to ~1e-3 up to 0.4 of the sample rate; linear interpolation instead loses
    half the amplitude of a tone at 0.4·fs and leaves errors that are not synchronous with the shaft)."""
    x = jnp.asarray(x, dtype=float)
    position = jnp.asarray(position, dtype=float)
    i0 = jnp.floor(position).astype(int)
    j = jnp.arange(-half_width + 1, half_width + 1)
    idx = i0[..., None] + j
    u = position[..., None] - idx
    w = jnp.sinc(u) * jnp.i0(beta * jnp.sqrt(jnp.clip(1 - (u / half_width) ** 2, 0.0, 1.0))) / jnp.i0(beta)
    return (w * x[jnp.clip(idx, 0, x.shape[-1] - 1)]).sum(-1)


def resample_by_angle(x: Float[ArrayLike, " n"], angle: Float[ArrayLike, " n"], samples_per_rev: int, n_revs: int,
                      start: float = 0.0, sample_rate: float | None = None) -> Float[Array, "n_revs samples_per_rev"]:
    """The record at equal shaft angles: n_revs revolutions from ``start`` (rad), ``samples_per_rev`` per revolution.

    With ``sample_rate`` (a uniformly sampled record) the value at each target angle is the band-limited
    (windowed-sinc) interpolant at the time of that angle; without it, linear interpolation in angle (the record must
    then be sampled well above the highest order kept)."""
    grid = start + jnp.arange(n_revs * samples_per_rev) * (2 * jnp.pi / samples_per_rev)
    angle, x = jnp.asarray(angle, float), jnp.asarray(x, float)
    if sample_rate is None:
        return jnp.interp(grid, angle, x).reshape(n_revs, samples_per_rev)
    position = jnp.interp(grid, angle, jnp.arange(x.shape[-1], dtype=float))  # fractional sample of each angle
    rows = jax.lax.map(lambda p: sinc_interpolate(x, p), position.reshape(n_revs, samples_per_rev))
    return rows


def time_synchronous_average(x, sample_rate: float, shaft_hz, samples_per_rev: int, n_revs=None,
                             start: float = 0.0, max_revs: int | None = None,
                             antialias: bool = False) -> Float[Array, " samples_per_rev"]:
    """TSA at a known constant shaft speed (Hz): the mean over n_revs revolutions (default: all whole revolutions of
    the record; at least 3) of the band-limited angular resampling (:func:`resample_by_angle`).

    Under ``vmap`` over speeds the number of revolutions differs per case: give ``max_revs`` (static) and the mean
    is over the first n_revs ≤ max_revs rows. ``antialias`` first removes what lies above the TSA's Nyquist order
    (samples_per_rev / 2 shaft orders) by an FFT brick-wall filter, so that resampling below the record's own rate
    does not fold it down."""
    x = check_finite(x)
    if n_revs is None:
        n_revs = jnp.floor((x.shape[-1] - 1) * shaft_hz / sample_rate - start / (2 * jnp.pi)).astype(int)
        if not isinstance(n_revs, jax.core.Tracer):
            n_revs = int(n_revs)
    check_revolutions(n_revs)
    if antialias:
        f = jnp.fft.rfftfreq(x.shape[-1], 1.0 / sample_rate)
        x = jnp.fft.irfft(jnp.where(f < 0.5 * samples_per_rev * shaft_hz, jnp.fft.rfft(x), 0.0), n=x.shape[-1])
    angle = 2 * jnp.pi * shaft_hz * jnp.arange(x.shape[-1]) / sample_rate
    rows = max_revs if max_revs is not None else int(n_revs)
    revs = resample_by_angle(x, angle, samples_per_rev, rows, start, sample_rate)
    use = (jnp.arange(rows) < n_revs)[:, None]
    return jnp.where(use, revs, 0.0).sum(0) / jnp.minimum(n_revs, rows)


def _keep_orders(tsa, orders_mask):
    spec = jnp.fft.rfft(tsa)
    return jnp.fft.irfft(jnp.where(orders_mask, spec, 0.0), n=tsa.shape[-1])


def _orders(tsa, teeth: int, shaft_orders: int, sidebands: int):
    k = jnp.arange(tsa.shape[-1] // 2 + 1)
    mesh = (k % teeth == 0) & (k > 0)
    near = jnp.zeros_like(mesh)
    for s in range(1, sidebands + 1):
        near = near | (((k + s) % teeth == 0) | ((k - s) % teeth == 0)) & (k > s)
    shaft = (k >= 1) & (k <= shaft_orders)
    return mesh, near, shaft


def regular_signal(tsa, teeth: int, shaft_orders: int = 3):
    """The shaft orders 1..shaft_orders and the mesh harmonics n·z of a TSA of one revolution."""
    mesh, _, shaft = _orders(tsa, teeth, shaft_orders, 0)
    return _keep_orders(tsa, mesh | shaft)


def residual_signal(tsa, teeth: int, shaft_orders: int = 3):
    """TSA minus its mean, the shaft orders and the mesh harmonics."""
    return tsa - tsa.mean(-1, keepdims=True) - regular_signal(tsa, teeth, shaft_orders)


def difference_signal(tsa, teeth: int, shaft_orders: int = 3, sidebands: int = 1):
    """TSA minus its mean, the regular signal and the first ``sidebands`` orders of sidebands of each mesh harmonic."""
    mesh, near, shaft = _orders(tsa, teeth, shaft_orders, sidebands)
    return tsa - tsa.mean(-1, keepdims=True) - _keep_orders(tsa, mesh | near | shaft)
