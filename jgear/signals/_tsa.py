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

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float


def angle_from_tachometer(pulse_times: Float[ArrayLike, " P"], t: Float[ArrayLike, " n"], pulses_per_rev: int = 1):
    """Shaft angle (rad) at times t from tachometer pulse times (one or more pulses per revolution), by linear
    interpolation of the pulse count (extrapolated at the ends with the nearest interval's speed)."""
    pulse_times = jnp.asarray(pulse_times, dtype=float)
    count = jnp.arange(pulse_times.size) * (2 * jnp.pi / pulses_per_rev)
    t = jnp.asarray(t, dtype=float)
    inside = jnp.interp(t, pulse_times, count)
    lo = count[0] + (t - pulse_times[0]) * (count[1] - count[0]) / (pulse_times[1] - pulse_times[0])
    hi = count[-1] + (t - pulse_times[-1]) * (count[-1] - count[-2]) / (pulse_times[-1] - pulse_times[-2])
    return jnp.where(t < pulse_times[0], lo, jnp.where(t > pulse_times[-1], hi, inside))


def resample_by_angle(x: Float[ArrayLike, " n"], angle: Float[ArrayLike, " n"], samples_per_rev: int, n_revs: int,
                      start: float = 0.0) -> Float[Array, "n_revs samples_per_rev"]:
    """The record at equal shaft angles: n_revs revolutions from ``start`` (rad), ``samples_per_rev`` per revolution
    (linear interpolation; the record must be sampled well above the highest order kept)."""
    grid = start + jnp.arange(n_revs * samples_per_rev) * (2 * jnp.pi / samples_per_rev)
    return jnp.interp(grid, jnp.asarray(angle, float), jnp.asarray(x, float)).reshape(n_revs, samples_per_rev)


def time_synchronous_average(x, sample_rate: float, shaft_hz: float, samples_per_rev: int, n_revs: int,
                             start: float = 0.0) -> Float[Array, " samples_per_rev"]:
    """TSA at a known constant shaft speed (Hz): the mean over n_revs revolutions of the angular resampling."""
    x = jnp.asarray(x, dtype=float)
    angle = 2 * jnp.pi * shaft_hz * jnp.arange(x.shape[-1]) / sample_rate
    return resample_by_angle(x, angle, samples_per_rev, n_revs, start).mean(0)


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
    return tsa - tsa.mean() - regular_signal(tsa, teeth, shaft_orders)


def difference_signal(tsa, teeth: int, shaft_orders: int = 3, sidebands: int = 1):
    """TSA minus its mean, the regular signal and the first ``sidebands`` orders of sidebands of each mesh harmonic."""
    mesh, near, shaft = _orders(tsa, teeth, shaft_orders, sidebands)
    return tsa - tsa.mean() - _keep_orders(tsa, mesh | near | shaft)
