"""The tachometer of a measured record: pulse detection, checks of the pulse train, and the shaft angle.

A tachometer gives a voltage that steps up once per mark passing the sensor (``pulses_per_rev`` marks per
revolution of its shaft). The rising edges are found at a threshold halfway between the signal's low and high levels
(robust percentiles, default the 5th and 95th), with hysteresis so that noise on a slow edge does not count twice;
each edge time is placed between samples by linear interpolation of the threshold crossing. The pulse train is then
checked: a missing pulse (an interval more than 1.5x the local median) or an extra one (less than 0.5x) is an error
naming its sample, as is a mean speed more than 10 % from the nominal one. The shaft angle at any time follows by
monotone cubic (PCHIP, Fritsch–Carlson) interpolation of the pulse count: pulse k at 2πk / pulses_per_rev.

These are NumPy functions of arrays: they run once at the boundary where a measured record enters (for the JAX
tachometer angle used inside traced code see :func:`jgear.signals.angle_from_tachometer`, linear, which works under
jit). Errors raise :class:`~jgear.errors.JGearError` with one line beginning ``tachometer:``.
"""

from __future__ import annotations

import numpy as np

from ..errors import JGearError

#: an interval longer than this many local medians is a missing pulse, shorter than MIN_INTERVAL an extra one
MAX_INTERVAL = 1.5
MIN_INTERVAL = 0.5
#: the relative difference between the measured mean speed and the nominal one that is an error
SPEED_TOLERANCE = 0.10
#: the fewest pulses a tachometer must give (at least two intervals; and one revolution, see check_pulses)
MIN_PULSES = 3


def detect_pulses(signal, sample_rate: float, levels: tuple[float, float] | None = None,
                  percentiles: tuple[float, float] = (5.0, 95.0), hysteresis: float = 0.1) -> np.ndarray:
    """Rising-edge times (s, sample 0 at t = 0) of a voltage tachometer signal, shape (P,).

    The threshold is v_mid = (v_lo + v_hi) / 2 with ``levels = (v_lo, v_hi)``, by default the ``percentiles`` of the
    signal (5th / 95th: robust to spikes; the pulses must be high for more than 5 % of the time, else give
    ``levels``). An edge counts when the signal rises above v_mid + h after having been below v_mid − h,
    h = ``hysteresis`` · (v_hi − v_lo); its time is the last crossing of v_mid before that, linearly interpolated
    between the two samples around it (sub-sample). A record that starts high does not count its first rise.

    >>> fs = 1000.0; t = np.arange(1000) / fs
    >>> detect_pulses(np.sin(2 * np.pi * 5 * t + 0.1), fs)[:2].round(4)
    array([0.1968, 0.3968])
    """
    x = np.asarray(signal, dtype=np.float64)
    if x.ndim != 1:
        raise JGearError(f"tachometer: expected a 1-D signal, got shape {x.shape}")
    if not x.size:
        raise JGearError("tachometer: the signal is empty")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise JGearError(f"tachometer: {bad.size} NaN or infinite samples (first at sample {int(bad[0])})")
    if not (np.isfinite(sample_rate) and sample_rate > 0):
        raise JGearError(f"tachometer: the sample rate must be a finite number > 0, got {sample_rate!r}")
    if not 0.0 <= hysteresis < 0.5:
        raise JGearError(f"tachometer: hysteresis must be in [0, 0.5) of the pulse height, got {hysteresis!r}")
    lo, hi = (np.percentile(x, percentiles) if levels is None else np.asarray(levels, dtype=np.float64))
    lo, hi = float(lo), float(hi)
    if not hi > lo:
        raise JGearError(f"tachometer: no pulses: the signal's low and high levels are equal ({lo:.6g} and "
                         f"{hi:.6g}; a constant signal, or pulses high for less than {percentiles[0]:g} % of the "
                         f"time)")
    mid = 0.5 * (lo + hi)
    h = hysteresis * (hi - lo)
    # state per sample: +1 above the upper threshold, -1 below the lower one, 0 in the band; carried forward
    state = np.where(x > mid + h, 1, np.where(x < mid - h, -1, 0)).astype(np.int8)
    idx = np.where(state != 0, np.arange(x.size), 0)
    np.maximum.accumulate(idx, out=idx)
    held = state[idx]  # 0 before the first sample outside the band: no state yet
    rise = np.flatnonzero((held[1:] == 1) & (held[:-1] == -1)) + 1  # first sample above after being below
    if not rise.size:
        return np.zeros(0)
    at_or_below = np.flatnonzero(x <= mid)
    j = at_or_below[np.searchsorted(at_or_below, rise) - 1]  # last sample <= v_mid before each rise: j < rise
    frac = (mid - x[j]) / (x[j + 1] - x[j])  # x[j] <= mid < x[j + 1]
    return (j + frac) / float(sample_rate)


def _local_median(d: np.ndarray, window: int) -> np.ndarray:
    """The running median of ``d`` over ``window`` (odd) neighbours, edges padded by reflection; the global median
    when there are fewer values than the window."""
    if d.size < window:
        return np.full(d.shape, np.median(d))
    half = window // 2
    padded = np.pad(d, half, mode="reflect")
    return np.median(np.lib.stride_tricks.sliding_window_view(padded, window), axis=-1)


def check_pulses(pulse_times, sample_rate: float, pulses_per_rev: int = 1) -> None:
    """Check a tachometer pulse train (times in s, sample 0 at t = 0): at least one revolution and
    :data:`MIN_PULSES` pulses; no missing pulse (an interval > :data:`MAX_INTERVAL` x the local median) and no extra
    one (< :data:`MIN_INTERVAL` x). The local median runs over max(5, 2·pulses_per_rev + 1) intervals (two
    revolutions: marks unevenly spaced around the shaft repeat within it). Errors name the sample of the pulse."""
    p = np.asarray(pulse_times, dtype=np.float64)
    needed = max(MIN_PULSES, pulses_per_rev + 1)
    if p.size < needed:
        raise JGearError(f"tachometer: {p.size} pulse(s) found; at least {needed} are needed (one revolution at "
                         f"{pulses_per_rev} pulse(s) per revolution, and {MIN_PULSES} pulses)")
    if not np.all(np.isfinite(p)):
        raise JGearError("tachometer: non-finite pulse times")
    d = np.diff(p)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0)) + 1
        raise JGearError(f"tachometer: pulse times must increase; pulse {k} at sample "
                         f"{int(round(p[k] * sample_rate))} does not")
    ref = _local_median(d, max(5, 2 * pulses_per_rev + 1))
    ratio = d / ref
    bad = (ratio > MAX_INTERVAL) | (ratio < MIN_INTERVAL)
    if not bad.any():
        return
    i = int(np.argmax(bad))  # the interval from pulse i to pulse i + 1
    sample = lambda k: int(round(p[k] * sample_rate))
    allowed = f"allowed {MIN_INTERVAL:g}x to {MAX_INTERVAL:g}x"
    if ratio[i] > MAX_INTERVAL:
        raise JGearError(f"tachometer: a missing pulse between samples {sample(i)} and {sample(i + 1)} "
                         f"(t = {p[i]:.6g} to {p[i + 1]:.6g} s): the interval is {ratio[i]:.2f}x the local median "
                         f"({ref[i] * sample_rate:.4g} samples); {allowed}")
    # the extra pulse is the end of the short interval whose removal leaves an interval nearest the local median
    n = d.size
    drop_first = abs((d[i - 1] + d[i] if i > 0 else d[i + 1] if i + 1 < n else np.inf) - ref[i])
    drop_second = abs((d[i] + d[i + 1] if i + 1 < n else d[i - 1] if i > 0 else np.inf) - ref[i])
    k = i if drop_first < drop_second else i + 1
    raise JGearError(f"tachometer: an extra pulse at sample {sample(k)} (t = {p[k]:.6g} s): the interval "
                     f"{'before' if k == i + 1 else 'after'} it is {ratio[i]:.2f}x the local median "
                     f"({ref[i] * sample_rate:.4g} samples); {allowed}")


def measured_speed_hz(pulse_times, pulses_per_rev: int = 1) -> float:
    """The mean speed (Hz) of the tachometer's shaft: (P − 1) / pulses_per_rev revolutions over the time from the
    first pulse to the last."""
    p = np.asarray(pulse_times, dtype=np.float64)
    if p.size < 2:
        raise JGearError(f"tachometer: {p.size} pulse(s); the speed needs at least 2")
    return float((p.size - 1) / pulses_per_rev / (p[-1] - p[0]))


def check_speed(pulse_times, pulses_per_rev: int, nominal_hz: float, key: str = "operating.input_speed_rpm",
                tolerance: float = SPEED_TOLERANCE, ratio: float = 1.0, what: str = "the tachometer") -> float:
    """The measured mean speed (Hz) of the tachometer's shaft; an error naming ``key`` when it differs from the
    nominal speed ``nominal_hz`` of that shaft by more than ``tolerance`` (relative). ``ratio``: that shaft's speed
    relative to the shaft ``key`` gives (1 for a tachometer on the input shaft), so that the message states both
    speeds in the key's terms (rpm); ``what`` names the tachometer in it."""
    f = measured_speed_hz(pulse_times, pulses_per_rev)
    if not nominal_hz > 0:
        raise JGearError(f"{key}: the nominal speed must be > 0, got {nominal_hz!r} Hz")
    if abs(f / nominal_hz - 1.0) > tolerance:
        on = "" if ratio == 1.0 else f"; the tachometer's shaft turns at {ratio:.6g}x that speed"
        raise JGearError(f"{key}: nominal {nominal_hz * 60.0 / ratio:.6g} rpm, but {what} measures "
                         f"{f * 60.0 / ratio:.6g} rpm ({100 * (f / nominal_hz - 1):+.1f} %, more than "
                         f"{100 * tolerance:g} %){on}; check the nominal speed and the tachometer's pulses_per_rev "
                         f"({pulses_per_rev})")
    return f


def _pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fritsch–Carlson slopes (as scipy's PchipInterpolator): the weighted harmonic mean of the neighbouring secants
    where they have one sign, 0 at an extremum; one-sided three-point ends limited to keep monotonicity."""
    h = np.diff(x)
    delta = np.diff(y) / h
    m = np.zeros_like(y)
    if x.size == 2:
        m[:] = delta[0]
        return m
    w1, w2 = 2 * h[1:] + h[:-1], h[1:] + 2 * h[:-1]
    same = delta[:-1] * delta[1:] > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        harmonic = (w1 + w2) / (w1 / delta[:-1] + w2 / delta[1:])
    m[1:-1] = np.where(same, harmonic, 0.0)

    def end(h0, h1, d0, d1):
        s = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
        if np.sign(s) != np.sign(d0):
            return 0.0
        if np.sign(d0) != np.sign(d1) and abs(s) > abs(3 * d0):
            return 3 * d0
        return s

    m[0] = end(h[0], h[1], delta[0], delta[1])
    m[-1] = end(h[-1], h[-2], delta[-1], delta[-2])
    return m


def tachometer_angle(pulse_times, t, pulses_per_rev: int = 1) -> np.ndarray:
    """The unwrapped angle (rad) of the tachometer's shaft at times ``t`` (s), shape of ``t``: pulse k (from 0) is
    at 2πk / pulses_per_rev, interpolated between pulses by a monotone cubic (PCHIP: C¹, never running backwards);
    outside the pulses extrapolated linearly with the end slopes (crop a record to the pulses to avoid it).

    The error for a smooth speed profile is O(Δt³) per interval; for 10 pulses per revolution of a shaft that
    speeds up from 30 to 45 Hz in 4 s it is below 1e-6 rad (tests/test_records.py)."""
    p = np.asarray(pulse_times, dtype=np.float64)
    if p.size < 2 or np.any(np.diff(p) <= 0):
        raise JGearError("tachometer: the angle needs at least 2 strictly increasing pulse times")
    theta = np.arange(p.size) * (2 * np.pi / pulses_per_rev)
    m = _pchip_slopes(p, theta)
    t = np.asarray(t, dtype=np.float64)
    i = np.clip(np.searchsorted(p, t, side="right") - 1, 0, p.size - 2)
    h = p[i + 1] - p[i]
    s = np.clip((t - p[i]) / h, 0.0, 1.0)
    h00, h10 = (1 + 2 * s) * (1 - s) ** 2, s * (1 - s) ** 2
    h01, h11 = s * s * (3 - 2 * s), s * s * (s - 1)
    inside = h00 * theta[i] + h10 * h * m[i] + h01 * theta[i + 1] + h11 * h * m[i + 1]
    before = theta[0] + m[0] * (t - p[0])
    after = theta[-1] + m[-1] * (t - p[-1])
    return np.where(t < p[0], before, np.where(t > p[-1], after, inside))


def tachometer_pulses(signal, sample_rate: float, pulses_per_rev: int = 1, nominal_hz: float | None = None,
                      key: str = "operating.input_speed_rpm", tolerance: float = SPEED_TOLERANCE,
                      ratio: float = 1.0, levels: tuple[float, float] | None = None) -> np.ndarray:
    """Detect (:func:`detect_pulses`) and check (:func:`check_pulses`, and with ``nominal_hz`` the speed of the
    tachometer's shaft, :func:`check_speed`) the pulses of a tachometer signal. Returns the pulse times (s, sample 0
    at t = 0), shape (P,)."""
    p = detect_pulses(signal, sample_rate, levels=levels)
    check_pulses(p, sample_rate, pulses_per_rev)
    if nominal_hz is not None:
        check_speed(p, pulses_per_rev, nominal_hz, key, tolerance, ratio)
    return p
