"""Order tracking and per-shaft TSA lines (jgear.signals._orders) against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from jgear.errors import JGearError
from jgear.signals._orders import order_track, samples_per_revolution, shaft_average

FS = 20_000.0


def _speed_varying(n_sec=3.0, f0=25.0, depth=0.05):
    """A shaft whose speed varies sinusoidally by ±depth: its exact angle at every sample."""
    t = np.arange(int(n_sec * FS)) / FS
    fm = 0.7
    angle = 2 * np.pi * f0 * (t + depth * np.sin(2 * np.pi * fm * t) / (2 * np.pi * fm))
    return t, angle


def test_an_order_line_is_exact_at_varying_speed():
    """x = A cos(7θ + φ) + B sin(23θ): the TSA lines at orders 7 and 23 have amplitudes A and B and the phases of
    the angle-domain signal, although in time the lines are smeared over ±5 % of their frequency."""
    t, angle = _speed_varying()
    a, phi, b = 0.8, 0.4, 0.3
    x = a * np.cos(7 * angle + phi) + b * np.sin(23 * angle)
    spr = samples_per_revolution(FS, 25.0 * 1.05)
    avg = shaft_average(order_track(x[None], angle, spr))
    assert spr == 1024 and avg.revolutions == int(np.floor(angle[-1] / (2 * np.pi)))
    assert abs(avg.lines[0, 7]) == pytest.approx(a, rel=1e-4)
    assert np.angle(avg.lines[0, 7]) == pytest.approx(phi, abs=1e-4)
    assert abs(avg.lines[0, 23]) == pytest.approx(b, rel=1e-4)
    others = np.delete(np.abs(avg.lines[0]), [7, 23])
    assert others.max() < 1e-4 * a
    for half in avg.halves:  # each half holds the same synchronous lines
        assert abs(half[0, 7]) == pytest.approx(a, rel=1e-4)


def test_non_synchronous_noise_falls_with_the_revolutions():
    """White noise of rms σ: a (peak-scaled) TSA line over n revolutions of spr samples has rms 2σ/√(n·spr)."""
    t, angle = _speed_varying(6.0, f0=40.0, depth=0.0)
    rng = np.random.default_rng(3)
    x = rng.normal(size=t.size)
    spr = samples_per_revolution(FS, 40.0)
    avg = shaft_average(order_track(x[None], angle, spr))
    expected = 2 / np.sqrt(avg.revolutions * spr)
    measured = np.sqrt(np.mean(np.abs(avg.lines[0, 5:200]) ** 2))
    assert measured == pytest.approx(expected, rel=0.15)


def test_bad_angles_are_errors():
    t, angle = _speed_varying(0.1)
    with pytest.raises(JGearError, match="at least 3"):
        order_track(np.zeros((1, t.size)), angle, 256)
    with pytest.raises(JGearError, match="increase"):
        order_track(np.zeros((1, 10)), np.r_[0.0, 1.0, 0.5, np.arange(3, 10)], 256)
    with pytest.raises(JGearError, match="samples"):
        order_track(np.zeros((1, 10)), np.arange(9.0), 256)
