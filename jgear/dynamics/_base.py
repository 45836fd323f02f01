"""Dynamic models: equinox Modules that are diffrax vector fields, ``model(t, y, args) -> dy/dt``.

A model also gives its equilibrium start (``initial_state``) and its named output channels (``channels(t, y)``,
arrays over the leading time axis). The state is flat: displacements then velocities.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..errors import JGearError
from ..stiffness import ConstantStiffness
from ._mesh_interface import MeshInterface


def check_positive(name: str, value, allow_zero: bool = False):
    """Raise :class:`JGearError` naming ``name`` unless every entry of ``value`` is finite and > 0 (≥ 0 with
    ``allow_zero``). Traced values (inside jit/vmap/grad) are not checked here; they were checked where they entered."""
    if any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(value)):
        return
    v = np.asarray(value, dtype=float)
    bad = ~np.isfinite(v) | ((v < 0) if allow_zero else (v <= 0))
    if np.any(bad):
        bound = ">= 0" if allow_zero else "> 0"
        raise JGearError(f"{name}: must be finite and {bound}, got {value!r}")


class StepWindow(eqx.Module):
    """Passed as the vector field's ``args`` by a jump-aligned fixed-grid solve: the mesh of the step [a, b] is
    evaluated at times clipped into [lo, hi] (lo = a, hi = b, each moved inwards by 1e-7 of the step where a jump
    sits on that end)."""

    lo: Float[Array, ""]
    hi: Float[Array, ""]


def step_time(t, args):
    """The time at which a model evaluates its mesh (stiffness, errors): t itself, or clipped into a
    :class:`StepWindow`, so that a jump at a step's end (tooth engagement on the grid) is seen from this step's side
    at its end stages too. The shift changes smooth terms by 1e-7 of one step's variation, at jumps only."""
    if isinstance(args, StepWindow):
        return jnp.clip(t, args.lo, args.hi)
    return t


class AbstractGearModel(eqx.Module):
    """Extension point for the lumped-parameter models."""

    @abc.abstractmethod
    def __call__(self, t: Float[Array, ""], y: Float[Array, " n"], args=None) -> Float[Array, " n"]:
        """dy/dt of the state y = (q, q̇) at time t (s)."""

    @abc.abstractmethod
    def initial_state(self) -> Float[Array, " n"]:
        """The static equilibrium under the mean load (no transient from an unloaded start)."""

    @abc.abstractmethod
    def channels(self, t: Float[Array, " T"], y: Float[Array, "T n"]) -> dict[str, Float[Array, " T"]]:
        """Named outputs (SI) at the times t for the states y."""

    @property
    @abc.abstractmethod
    def mesh_frequency(self) -> Float[Array, ""]:
        """Mesh frequency f_m = z₁ n₁ / 60 (Hz)."""

    @abc.abstractmethod
    def at_mean_stiffness(self, stiffness=None) -> AbstractGearModel:
        """The same model with its mesh(es) at constant stiffness (default: the mean) and no gear errors: the linear
        time-invariant system of the eigen-analysis."""


class AbstractSingleMeshModel(AbstractGearModel):
    """A model with one mesh (the field ``mesh``) driven at the pinion speed ``speed`` (rad/s): the shared jump
    times and constant-stiffness form."""

    mesh: eqx.AbstractVar[MeshInterface]
    speed: eqx.AbstractVar[Float[Array, ""]]

    @property
    def state_dependent_mesh(self) -> bool:
        """Whether the mesh is evaluated at the actual (state-dependent) pinion angle; then its jumps move with the
        state and cannot be given to the solver in advance."""
        return False

    def jump_times(self, t1: float) -> np.ndarray:
        """Times in (0, t1) where the mesh stiffness jumps (the ``jump_ts`` of :class:`AdaptiveStepping` and of
        :class:`GridStepping`'s jump-aligned grid); only with the stiffness at the nominal angle."""
        if self.state_dependent_mesh:
            raise JGearError("jump_times: the stiffness is evaluated at the actual angle (parametric=True); its jumps "
                             "depend on the state")
        return self.mesh.jump_times(self.speed, t1)

    def at_mean_stiffness(self, stiffness=None) -> AbstractGearModel:
        k = self.mesh.mean_stiffness() if stiffness is None else stiffness
        mesh = MeshInterface(ConstantStiffness(k), self.mesh.ratio, self.mesh.half_backlash)
        return eqx.tree_at(lambda m: m.mesh, self, mesh)
