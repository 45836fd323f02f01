"""Gear errors as Fourier series of the gear angle (Lees, Friswell & Litak 2011)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.dynamics import FourierGearError, eccentricity, mesh_harmonic, spacing_errors


def test_spacing_error_coefficients_are_those_of_the_step_function():
    rng = np.random.default_rng(2)
    z = 23
    dev = rng.normal(0, 5e-6, z)
    err = spacing_errors("pinion", dev)
    # reference: numerical Fourier coefficients of the step function F_k on [φ_k − π/z, φ_k + π/z)
    n_grid = z * 4000
    phi = (np.arange(n_grid) + 0.5) * 2 * np.pi / n_grid
    k = np.floor((phi + np.pi / z) / (2 * np.pi / z)).astype(int) % z
    f = dev[k] - dev.mean()
    for n in (1, 2, 7, 22):
        c = 2 * np.mean(f * np.exp(-1j * n * phi))
        i = err.harmonics.index(n)
        assert float(err.amplitudes[i]) == pytest.approx(abs(c), rel=1e-6, abs=1e-12)
        assert float(err.phases[i]) == pytest.approx(np.angle(c), abs=1e-6)
    # away from the steps, the truncated series is close to the step heights
    centres = 2 * np.pi * np.arange(z) / z
    recon = np.asarray(err(centres))
    assert np.corrcoef(recon, dev - dev.mean())[0, 1] > 0.9


def test_eccentricity_mesh_harmonic_and_derivative():
    e = eccentricity("gear", 20e-6, 0.3)
    phi = jnp.linspace(0, 2 * math.pi, 7)
    np.testing.assert_allclose(e(phi), 20e-6 * np.cos(np.asarray(phi) + 0.3), atol=1e-18)
    m = mesh_harmonic("pinion", 23, 2e-6)
    assert m.harmonics == (23,)
    combined = FourierGearError("pinion", (1, 23), [10e-6, 2e-6], [0.1, -0.4])
    d = jax.vmap(jax.grad(combined))(phi)
    np.testing.assert_allclose(d, combined.derivative(phi), rtol=1e-12, atol=1e-20)


def test_lees_tooth_phase_amplitudes_round_trip():
    """α in rad of tooth phase → m along the line of action: a = α r_b / N (Lees et al.'s boiler-feed-pump example)."""
    rb, z = 0.05, 40
    alphas = [0.01, 0.001]
    err = FourierGearError.from_tooth_phase("gear", (1, z), alphas, [0.0, 0.0], rb, z)
    np.testing.assert_allclose(err.amplitudes, np.array(alphas) * rb / z)
    np.testing.assert_allclose(err.tooth_phase(rb, z), alphas)
