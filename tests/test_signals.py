"""Signal processing: known answers for spectra, PSD, envelope, TSA and the indicators."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.signal

from jgear import signals

FS = 51200.0


@pytest.mark.parametrize("window", ["rect", "hann", "flattop"])
def test_bin_centred_sine_reads_its_amplitude(window):
    n, a, k = 8192, 0.37, 345
    t = np.arange(n) / FS
    f, amp = signals.amplitude_spectrum(a * np.sin(2 * np.pi * k * FS / n * t + 0.4) + 0.1, FS, window)
    assert float(f[k]) == pytest.approx(k * FS / n)
    assert float(amp[k]) == pytest.approx(a, rel=1e-9)
    if window == "flattop":  # a flat top reads an off-bin sine within 0.01 dB
        _, amp2 = signals.amplitude_spectrum(a * np.sin(2 * np.pi * (k + 0.5) * FS / n * t), FS, window)
        assert float(jnp.max(amp2)) == pytest.approx(a, rel=2e-3)


def test_moments_of_a_sine_and_of_gaussian_noise():
    t = np.arange(100000) / FS
    x = 2.0 * np.sin(2 * np.pi * 64 * FS / 100000 * t)
    assert float(signals.kurtosis(x)) == pytest.approx(1.5, rel=1e-9)
    assert float(signals.crest_factor(x)) == pytest.approx(math.sqrt(2), rel=1e-6)
    assert float(signals.rms(x)) == pytest.approx(math.sqrt(2), rel=1e-9)
    noise = np.random.default_rng(0).standard_normal(400000)
    assert float(signals.kurtosis(noise)) == pytest.approx(3.0, abs=0.03)  # std of the estimate √(24/N) ≈ 0.008


def test_welch_psd_equals_scipy_and_integrates_to_the_variance():
    x = np.random.default_rng(1).standard_normal(65536) * 0.5 + np.sin(2 * np.pi * 1000 * np.arange(65536) / FS)
    f, p = signals.welch_psd(x, FS, segment=2048)
    fr, pr = scipy.signal.welch(x, FS, window="hann", nperseg=2048, noverlap=1024, detrend="constant")
    np.testing.assert_allclose(f, fr)
    np.testing.assert_allclose(p, pr, rtol=1e-10)
    assert float(jnp.sum(p) * (f[1] - f[0])) == pytest.approx(float(np.var(x)), rel=0.02)


def test_envelope_of_an_am_signal_is_its_modulation():
    n = 16384
    t = np.arange(n) / FS
    fc, fmod = 400 * FS / n, 8 * FS / n  # both on bins: the analytic signal is exact
    x = (1 + 0.3 * np.cos(2 * np.pi * fmod * t)) * np.cos(2 * np.pi * fc * t)
    np.testing.assert_allclose(signals.envelope(x), 1 + 0.3 * np.cos(2 * np.pi * fmod * t), atol=1e-9)


def test_tsa_improves_the_snr_by_10_log_n():
    """A shaft-periodic signal in white noise: averaging N revolutions divides the noise power by N."""
    shaft, per_rev, n_revs = 25.0, 256, 64
    rng = np.random.default_rng(2)
    fs = shaft * per_rev  # synchronous sampling: the TSA is exactly the mean of the revolutions
    t = np.arange(per_rev * n_revs) / fs
    clean = np.sin(2 * np.pi * shaft * 23 * t) + 0.3 * np.sin(2 * np.pi * shaft * t)
    sigma = 1.0
    x = clean + sigma * rng.standard_normal(t.size)
    tsa = signals.time_synchronous_average(x, fs, shaft, per_rev, n_revs)
    noise_power = float(np.mean((np.asarray(tsa) - clean[:per_rev]) ** 2))
    gain_db = 10 * np.log10(sigma**2 / noise_power)
    assert gain_db == pytest.approx(10 * np.log10(n_revs), abs=1.0)


def test_tachometer_angle_gives_the_known_speed_tsa():
    shaft, fs, n_revs = 24.7, FS, 20
    t = np.arange(int(fs * n_revs / shaft)) / fs
    x = np.cos(2 * np.pi * shaft * 23 * t) + 0.2 * np.cos(2 * np.pi * shaft * 3 * t)
    pulses = np.arange(n_revs + 1) / shaft
    angle = signals.angle_from_tachometer(pulses, t)
    np.testing.assert_allclose(angle, 2 * np.pi * shaft * t, rtol=1e-10, atol=1e-9)
    a = signals.resample_by_angle(x, angle, 512, n_revs - 1, sample_rate=fs).mean(0)
    b = signals.time_synchronous_average(x, fs, shaft, 512, n_revs - 1)
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_regular_residual_difference_and_indicators_on_a_synthetic_tsa():
    """A TSA of mesh harmonics + a shaft order + first sidebands + a local impulse: each signal keeps what its
    definition says, and the impulse raises FM4, NA4, M6A, M8A and the energy ratio."""
    z, n = 23, 1024
    phi = 2 * np.pi * np.arange(n) / n
    mesh = np.cos(z * phi) + 0.4 * np.cos(2 * z * phi + 0.3)
    shaft = 0.2 * np.cos(phi)
    side = 0.05 * np.cos((z + 1) * phi) + 0.05 * np.cos((z - 1) * phi)
    other = 0.01 * np.cos(7 * phi)
    tsa = mesh + shaft + side + other
    np.testing.assert_allclose(signals.regular_signal(tsa, z), mesh + shaft, atol=1e-12)
    np.testing.assert_allclose(signals.residual_signal(tsa, z), side + other, atol=1e-12)
    np.testing.assert_allclose(signals.difference_signal(tsa, z), other, atol=1e-12)
    assert float(signals.fm0(mesh, z)) == pytest.approx(float(np.ptp(mesh) / 1.4), rel=1e-9)
    impulse = 0.5 * np.exp(-0.5 * ((phi - 2.0) / 0.01) ** 2)
    healthy = tsa + 0.01 * np.random.default_rng(3).standard_normal(n)
    faulty = healthy + impulse
    for ind in (signals.fm4, signals.na4, signals.m6a, signals.m8a, signals.energy_ratio):
        assert float(ind(faulty, z)) > 2 * float(ind(healthy, z)), ind.__name__
    assert float(signals.fm4(healthy, z)) == pytest.approx(3.0, abs=0.5)  # noise-like difference signal


def test_indicators_vmap_jit_and_grad():
    x = jnp.asarray(np.random.default_rng(4).standard_normal((5, 4096)))
    batch = jax.jit(jax.vmap(signals.kurtosis))(x)
    np.testing.assert_allclose(batch, [float(signals.kurtosis(r)) for r in x], rtol=1e-12)
    g = jax.grad(lambda s: signals.rms(s * x[0]))(2.0)
    assert float(g) == pytest.approx(float(signals.rms(x[0])), rel=1e-12)


def test_sideband_table_and_level_factor():
    """A mesh carrier modulated by the pinion reads its sideband amplitudes at n·f_m ± k·f_p (one table per shaft);
    the sideband level factor is (a₋₁ + a₊₁) / RMS."""
    fp, z = 25.0, 23
    fs = fp * 2048
    t = np.arange(int(fs * 8 / fp)) / fs  # 8 pinion revolutions: every line on a bin
    fm = z * fp
    x = (np.cos(2 * np.pi * fm * t) + 0.1 * np.cos(2 * np.pi * (fm + fp) * t) + 0.05 * np.cos(2 * np.pi * (fm - fp) * t)
         + 0.2 * np.cos(2 * np.pi * 2 * fm * t))
    table = signals.sideband_table(x, fs, fm, {"pinion": fp, "gear": fp * 23 / 84}, harmonics=2, orders=2)
    p = np.asarray(table["pinion"])
    np.testing.assert_allclose(p[0], [0, 0.05, 1.0, 0.1, 0], atol=1e-9)
    np.testing.assert_allclose(p[1], [0, 0, 0.2, 0, 0], atol=1e-9)
    per_rev = 2048
    tsa = signals.time_synchronous_average(x, fs, fp, per_rev, 8)
    ref = (0.1 + 0.05) / np.sqrt(np.mean((np.asarray(tsa) - np.mean(tsa)) ** 2))
    assert float(signals.sideband_level_factor(tsa, z)) == pytest.approx(ref, rel=1e-9)
    assert np.asarray(table["gear"]).shape == (2, 5)


def test_acquisition_filter_is_flat_differentiates_and_stops_aliases():
    """The decimation FIR: a sine in the passband comes through (value, or ω² times it for an acceleration from the
    displacement) at the right delay; a tone that would fold into the passband is stopped by > 90 dB."""
    fs, r = 51200.0, 2
    t = np.arange(40000) / (r * fs)
    for d in (0, 2):
        h = signals.acquisition_filter(fs, r, d)
        for f in (920.0, 9000.0, 20000.0):
            w = 2 * np.pi * f
            y = np.asarray(signals.decimate(np.sin(w * t), h, r))
            tt = (np.arange(y.size) * r + h.size // 2) / (r * fs)
            ref = np.sin(w * tt) * (1.0 if d == 0 else -(w**2))
            np.testing.assert_allclose(y, ref, atol=3e-4 * np.abs(ref).max())
        alias = np.asarray(signals.decimate(np.sin(2 * np.pi * (fs - 15000.0) * t), h, r))  # would fold onto 15 kHz
        gain = (2 * np.pi * 15000.0) ** d
        assert np.abs(alias).max() < 3e-5 * gain


def test_nb4_and_envelope_spectrum_see_a_modulated_mesh():
    z, n = 23, 2048
    phi = 2 * np.pi * np.arange(n) / n
    carrier = np.cos(z * phi)
    burst = 1 + 2.0 * np.exp(-0.5 * ((phi - 3.0) / 0.05) ** 2)  # one tooth's local amplitude modulation
    noise = 0.01 * np.random.default_rng(5).standard_normal(n)
    assert float(signals.nb4(carrier * burst + noise, z)) > 3 * float(signals.nb4(carrier + noise, z))
    fs, fc, fmod = 51200.0, 4000.0, 25.0
    tt = np.arange(51200) / fs
    x = (1 + 0.5 * np.cos(2 * np.pi * fmod * tt)) * np.cos(2 * np.pi * fc * tt) + np.cos(2 * np.pi * 12000 * tt)
    f, a = signals.envelope_spectrum(x, fs, band=(3000.0, 5000.0), window_name="rect")
    assert float(a[25]) == pytest.approx(0.5, rel=1e-6)  # the modulation depth at the modulation frequency


def test_bad_records_and_tachometers_are_named():
    from jgear.errors import JGearError

    x = np.sin(np.arange(51200) * 0.1)
    x[1234] = np.nan
    with pytest.raises(JGearError, match="record: 1 NaN or infinite samples \\(first at index 1234\\)"):
        signals.time_synchronous_average(x, FS, 25.0, 512)
    with pytest.raises(JGearError, match="the TSA needs at least 3"):
        signals.time_synchronous_average(np.ones(4000), FS, 25.0, 512)  # 1.9 revolutions
    pulses = np.arange(21) / 25.0
    with pytest.raises(JGearError, match="missing or extra pulses"):
        signals.angle_from_tachometer(np.delete(pulses, 7), np.arange(1000) / FS)
    ramp = np.cumsum(1 / (25.0 * (1 + 0.3 * (np.arange(20) >= 10))))  # a 30 % speed step
    with pytest.raises(JGearError, match="the speed changes by 30 %"):
        signals.angle_from_tachometer(ramp, np.arange(1000) / FS)
