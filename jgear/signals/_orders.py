"""Order tracking of measured records: channels resampled at equal angles of a shaft whose angle is known at every
sample (from a tachometer), and the shaft's time-synchronous average as complex order lines.

A record at varying speed smears every mesh line over a band in the frequency domain; at equal angles of the shaft
that carries the gear, the gear's mesh harmonics and its own sidebands are single order lines. The TSA over many
revolutions keeps what repeats once per revolution of that shaft and attenuates the rest (non-synchronous noise by
1/√revolutions, other shafts' content except at their common orders).
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
from jaxtyping import Float

from ..errors import JGearError
from ._tsa import sinc_interpolate

_interpolate_channels = jax.jit(jax.vmap(sinc_interpolate, in_axes=(0, None)))


def samples_per_revolution(sample_rate: float, shaft_hz: float) -> int:
    """The power of two at or above the record's samples per shaft revolution (no resampling below the record's
    own density, so nothing folds)."""
    return int(2 ** np.ceil(np.log2(sample_rate / shaft_hz)))


def order_track(values: Float[np.ndarray, "C n"], angle: Float[np.ndarray, " n"], samples_per_rev: int,
                ) -> Float[np.ndarray, "C revs samples_per_rev"]:
    """The channels at ``samples_per_rev`` equal angles per revolution over every whole revolution of ``angle``
    (rad, increasing, one value per sample) from its first value: band-limited (windowed-sinc) interpolation at the
    fractional sample of each target angle."""
    values = np.atleast_2d(np.asarray(values, float))
    angle = np.asarray(angle, float)
    if angle.shape != values.shape[-1:]:
        raise JGearError(f"order_track: angle has {angle.size} samples, the channels {values.shape[-1]}")
    if np.any(np.diff(angle) <= 0):
        raise JGearError("order_track: the shaft angle must increase at every sample")
    revs = int(np.floor((angle[-1] - angle[0]) / (2 * np.pi)))
    if revs < 3:
        raise JGearError(f"order_track: the record holds {revs} whole revolution(s) of the shaft; at least 3 needed")
    grid = angle[0] + np.arange(revs * samples_per_rev) * (2 * np.pi / samples_per_rev)
    position = np.interp(grid, angle, np.arange(angle.size, dtype=float))
    out = np.asarray(_interpolate_channels(values, position))
    return out.reshape(values.shape[0], revs, samples_per_rev)


@dataclasses.dataclass(frozen=True)
class ShaftAverage:
    """The time-synchronous average of a shaft as complex order lines: ``lines[c, o]`` is the amplitude (channel's
    unit, peak) and phase of shaft order o on channel c, for the whole record and for its first and second halves
    (the halves are independent data: what a fit on one half explains of the other is a held-out gain)."""

    lines: np.ndarray  # (C, O) complex, whole record
    halves: tuple[np.ndarray, np.ndarray]  # each (C, O)
    revolutions: int
    samples_per_rev: int

    @property
    def orders(self) -> int:
        return self.lines.shape[-1]

    def waveform(self, keep: np.ndarray | None = None) -> np.ndarray:
        """The TSA (C, samples_per_rev) from the lines (``keep``: a boolean mask of orders to keep)."""
        lines = self.lines if keep is None else np.where(keep, self.lines, 0.0)
        return np.fft.irfft(lines * self.samples_per_rev / 2, n=self.samples_per_rev, axis=-1)


def shaft_average(revolutions: Float[np.ndarray, "C revs samples_per_rev"]) -> ShaftAverage:
    """TSA and its halves' order lines from :func:`order_track`'s output (the mean of each channel removed)."""
    r = np.asarray(revolutions, float)
    r = r - r.mean(axis=(1, 2), keepdims=True)
    n, spr = r.shape[1], r.shape[2]

    def lines(rows):
        return np.fft.rfft(rows.mean(axis=1), axis=-1) * (2.0 / spr)

    return ShaftAverage(lines(r), (lines(r[:, : n // 2]), lines(r[:, n // 2:])), n, spr)
