"""Linearised analysis: natural frequencies and mode shapes about the static equilibrium at the mean mesh stiffness.

The model's vector field is linearised by automatic differentiation (A = ∂f/∂y at the equilibrium of the model
with its mesh replaced by the constant mean stiffness); the eigenvalues λ = −ζω ± iω_d of A give the damped
natural frequencies ω_d / 2π and the damping ratios, and the eigenvectors the mode shapes. Rigid-body modes
(λ = 0) are dropped.
"""

from __future__ import annotations

import equinox as eqx
import jax
import numpy as np


class Modes(eqx.Module):
    """Natural frequencies (Hz, ascending), damping ratios and mode shapes (displacement part, columns)."""

    frequencies: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray


def linearised(model, stiffness=None):
    """(A, y_eq): the state matrix of ``model`` with its mesh at constant ``stiffness`` (default: its mean)."""
    const = model.at_mean_stiffness(stiffness)
    y_eq = const.initial_state()
    return jax.jacfwd(lambda y: const(0.0, y))(y_eq), y_eq


_linearised = eqx.filter_jit(linearised)


def natural_frequencies(model, stiffness=None, rigid_tol: float = 1e-6) -> Modes:
    """Damped natural frequencies and mode shapes of the linearised model."""
    a, _ = _linearised(model, stiffness)  # compiled: eagerly, the Jacobian's many small operations cost seconds
    lam, vec = np.linalg.eig(np.asarray(a))
    n = a.shape[0] // 2
    scale = np.max(np.abs(lam))
    keep = (lam.imag > rigid_tol * scale) & (np.abs(lam) > rigid_tol * scale)
    lam, vec = lam[keep], vec[:n, keep]
    order = np.argsort(lam.imag)
    lam, vec = lam[order], vec[:, order]
    omega = np.abs(lam)
    return Modes(lam.imag / (2 * np.pi), -lam.real / omega, vec)
