"""The FRF of the whole 6-DOF gear model, linearised about its static equilibrium at the mean mesh stiffness.

The vector field of :class:`~jgear.dynamics.BendingTorsionPair` with its mesh at constant mean stiffness
(``model.at_mean_stiffness()``, no gear errors) is differentiated at its equilibrium (jacfwd, as in
:func:`jgear.dynamics.linearised`): A = ∂f/∂y = [[0, I], [−M⁻¹K, −M⁻¹C]]. With the diagonal mass matrix
M = diag(m_p, m_p, I_p, m_g, m_g, I_g) this gives K and C (support, mesh and mesh damping), and the receptance
H(ω) = (K − ω² M + jω C)⁻¹ (e^{jωt}); the accelerance is −ω² H. An input DOF takes a force (N; a torque, N m, on
θ) and an output DOF gives its acceleration (m/s²; rad/s² for θ). The two rotations carry a rigid-body mode
(K is singular), so ω > 0. Differentiable with respect to every array of the model (the supports, masses, mesh);
jit/vmap/grad.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Complex, Float

from ..dynamics import BendingTorsionPair
from ..errors import JGearError
from ._support_frf import convert

#: The model's DOFs, in the order of its state.
DOFS = ("pinion_x", "pinion_y", "pinion_theta", "gear_x", "gear_y", "gear_theta")


def dof_index(dof) -> int:
    """The index of a DOF given by name (:data:`DOFS`) or index."""
    if isinstance(dof, str):
        if dof not in DOFS:
            raise JGearError(f"dof: one of {DOFS}, got {dof!r}")
        return DOFS.index(dof)
    if not 0 <= int(dof) < len(DOFS):
        raise JGearError(f"dof: an index in [0, {len(DOFS) - 1}], got {dof!r}")
    return int(dof)


def linear_matrices(model: BendingTorsionPair) -> tuple[Float[Array, "6 6"], Float[Array, "6 6"], Float[Array, "6 6"]]:
    """(M, C, K) of the model linearised at the mean mesh stiffness (module docstring), SI units."""
    if not isinstance(model, BendingTorsionPair):
        raise JGearError(f"model FRF: needs a BendingTorsionPair (6 DOF), got {type(model).__name__}")
    const = model.at_mean_stiffness()
    y_eq = const.initial_state()
    a = jax.jacfwd(lambda y: const(0.0, y))(y_eq)
    mass = jnp.stack([model.mass[0], model.mass[0], model.inertia[0], model.mass[1], model.mass[1], model.inertia[1]])
    m = jnp.diag(mass)
    return m, -mass[:, None] * a[6:, 6:], -mass[:, None] * a[6:, :6]


def embed_supports(support: Float[Array, "2 2 2"]) -> Float[Array, "6 6"]:
    """The (member, 2, 2) support matrices placed on the (x, y) DOFs of each member in the 6×6 model matrices."""
    out = jnp.zeros((6, 6), dtype=support.dtype)
    out = out.at[0:2, 0:2].set(support[0])
    return out.at[3:5, 3:5].set(support[1])


def frf_from_matrices(m, c, k, frequency, inputs=DOFS, outputs=DOFS, quantity: str = "acceleration"):
    """The FRF (F, outputs, inputs) of M q̈ + C q̇ + K q = f at frequencies f (Hz), as :func:`model_frf`."""
    i_in = jnp.array([dof_index(d) for d in inputs])
    i_out = jnp.array([dof_index(d) for d in outputs])
    f = jnp.asarray(frequency, dtype=float)
    rhs = jnp.eye(m.shape[0], dtype=complex)[:, i_in]

    def one(wk):
        return jnp.linalg.solve(k - wk**2 * m + 1j * wk * c, rhs)[i_out]

    return convert(jax.vmap(one)(2 * jnp.pi * f), f, "displacement", quantity)


def model_frf(model: BendingTorsionPair, frequency: Float[ArrayLike, " F"], inputs=DOFS, outputs=DOFS,
              quantity: str = "acceleration") -> Complex[Array, "F o i"]:
    """The FRF matrix (F, len(outputs), len(inputs)) at frequencies f (Hz, > 0): entry (o, i) is the response of
    DOF outputs[o] to a unit harmonic force (torque) on inputs[i]; ``quantity`` "acceleration" (default),
    "velocity" or "displacement". DOFs by name (:data:`DOFS`) or index.

    Example: ``model_frf(model, f, inputs=["pinion_y"], outputs=["pinion_y", "gear_y"])``.
    """
    m, c, k = linear_matrices(model)
    return frf_from_matrices(m, c, k, frequency, inputs, outputs, quantity)
