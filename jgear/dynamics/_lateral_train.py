"""A multi-stage lateral–torsional gear train on bearings in a housing: the 6-DOF bending–torsion pair
(:class:`~jgear.dynamics.BendingTorsionPair`) extended to S stages, with the housing accelerations at the shaft
locations as the measured channels.

Shafts 0 … S (0 the input, S the output); stage k = 1 … S meshes the pinion on shaft k − 1 with the gear on shaft k.
Each shaft is laterally rigid and carries the lateral DOF (x, y) of its gears (an intermediate shaft's two gears move
together laterally; its lateral mass is theirs, the shaft's own mass is not added); each gear turns on its own (θ),
and the two gears of an intermediate shaft are joined by a torsional spring k_s, c_s. Every rotation θ is the vibratory
rotation of that gear in its own running sense (it turns at Ω t + θ). The DOF, shaft by shaft, then the housing:

    q = (x₀, y₀, θ_p1,  x₁, y₁, θ_g1, θ_p2,  …,  x_S, y_S, θ_gS,  X₀, Y₀, …, X_S, Y_S)

(X_j, Y_j: the housing plate at shaft j; absent with ``housing=None``). With S = 1 and no housing this is the order
of the 6-DOF pair, whose gear rotation is counted against the running sense: θ_g(pair) = −θ_g1 here.

Stage k's line of action has the unit direction n_k = (cos ψ_k, sin ψ_k) in the housing frame: the direction of the
mesh force on its gear (ψ = 90°: along y, as the 6-DOF pair has it; :func:`jgear.case.build_train` computes ψ from
the working pressure angle, the position of the stage and its sense of rotation). The dynamic transmission error
along it and the mesh force are

    δ_k = n_k · (u_{k−1} − u_k) + r_pk θ_pk − r_gk θ_gk,     u_j = (x_j, y_j),
    F_k = Σ_i k_i(φ_k) f(δ_k − e_k − g_i, b_k) + c_mk (δ̇_k − ė_k),   φ_k = Ω_{k−1} t,

with the stage's own faulty stiffness table k_i, gear errors e_k (each member at its own nominal angle), half
backlash b_k and c_mk = 2 ξ_k √(k̄_k m_ek), m_ek = 1/(r_pk²/I_pk + r_gk²/I_gk) (:class:`MeshInterface`). The
equations are those of the potential ½ Σ k δ² of the meshes, bearings, housing and shafts:

    m_j ü_j = Σ_stages ∓F_k n_k − K_bj (u_j − U_j) − C_bj (u̇_j − U̇_j),     m_j = Σ masses of the gears on shaft j
    I_pk θ̈_pk = T_pk − r_pk F_k (+ shaft torque),   I_gk θ̈_gk = r_gk F_k + T_gk (+ shaft torque),
    M_j Ü_j = K_bj (u_j − U_j) + C_bj (u̇_j − U̇_j) − K_hj U_j − C_hj U̇_j,

(−F_k n_k on the pinion's shaft, +F_k n_k on the gear's; T_p1 = T, T_gS the load, the others 0), the shaft torque
τ_j = k_sj (θ_gj − θ_p,j+1) + c_sj (θ̇_gj − θ̇_p,j+1) acting −τ on the gear and +τ on the pinion.
The drive is a constant torque T on the input pinion, the load −T Π (r_g / r_p) on the output gear (balanced, as in
the 6-DOF pair: the mean mesh force of stage k is T_k / r_pk with T_{k+1} = T_k r_gk / r_pk). The train is free in
rotation (one rigid-body mode); the bearings and the housing are tied to ground. No tooth friction (the 6-DOF pair's
μ) and no parametric (state-dependent) mesh angle.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..errors import JGearError
from ._base import AbstractGearModel, check_positive, step_time
from ._train import MeshStage, stages_at_mean_stiffness

AXES = ("x", "y")


def default_shaft_names(n_stages: int) -> tuple[str, ...]:
    """("input", "output") for one stage, ("input", "idler", "output") for two, ("input", "shaft2", …, "output")."""
    if n_stages == 1:
        return ("input", "output")
    if n_stages == 2:
        return ("input", "idler", "output")
    return ("input", *(f"shaft{j + 1}" for j in range(1, n_stages)), "output")


def _per_shaft(value, n: int, name: str) -> Float[Array, "n 2 2"]:
    """(n, 2, 2) support matrices from a scalar, an (n,) per location, a 2×2 [[xx, xy], [yx, yy]] for every
    location or an (n, 2, 2) (with n = 2 a (2, 2) is the matrix)."""
    v = jnp.asarray(value, dtype=float)
    if v.ndim == 0:
        return v * jnp.broadcast_to(jnp.eye(2), (n, 2, 2))
    if v.ndim == 2 and v.shape == (2, 2):
        return jnp.broadcast_to(v, (n, 2, 2))
    if v.ndim == 1 and v.shape == (n,):
        return v[:, None, None] * jnp.eye(2)
    if v.shape == (n, 2, 2):
        return v
    raise JGearError(f"{name}: expected a number, one value per shaft ({n},), a 2x2 matrix or ({n}, 2, 2), "
                     f"got shape {v.shape}")


def _check_support(name: str, mat, allow_zero: bool):
    check_positive(name, jnp.diagonal(mat, axis1=-2, axis2=-1), allow_zero=allow_zero)


class Housing(eqx.Module):
    """The housing as one rigid plate per shaft location, each on its own springs to ground (its modes).

    Args:
        mass: plate mass M_j, kg (the same in x and y): a number or one per shaft location (S+1,).
        stiffness: plate-to-ground K_hj, N/m: a number, (S+1,), a 2×2 [[xx, xy], [yx, yy]] or (S+1, 2, 2).
        damping: plate-to-ground C_hj, N s/m, the same forms (default 0).

    The shapes are broadcast to the train's shaft locations when the train is built.
    """

    mass: Float[Array, "..."]
    stiffness: Float[Array, "..."]
    damping: Float[Array, "..."]

    def __init__(self, mass, stiffness, damping=0.0):
        check_positive("housing.mass", mass)
        self.mass = jnp.asarray(mass, dtype=float)
        self.stiffness = jnp.asarray(stiffness, dtype=float)
        self.damping = jnp.asarray(damping, dtype=float)

    def at_locations(self, n: int) -> Housing:
        """The same housing with mass (n,), stiffness and damping (n, 2, 2); shapes and bounds checked."""
        mass = jnp.asarray(self.mass, dtype=float)
        if mass.shape not in ((), (n,)):
            raise JGearError(f"housing.mass: expected a number or one per shaft ({n},), got shape {mass.shape}")
        stiffness = _per_shaft(self.stiffness, n, "housing.stiffness")
        damping = _per_shaft(self.damping, n, "housing.damping")
        _check_support("housing.stiffness", stiffness, False)
        _check_support("housing.damping", damping, True)
        out = Housing(jnp.broadcast_to(mass, (n,)), stiffness, damping)
        return out


class _Layout(NamedTuple):
    """Static DOF indices: lateral (N, 2), rotations (S, 2) [pinion, gear] per stage, housing plates (N, 2) or None,
    the number of displacement DOF and the intermediate shafts' (gear, pinion) rotation pairs."""

    lateral: np.ndarray
    rotation: np.ndarray
    plate: np.ndarray | None
    n: int
    twist: np.ndarray


def _layout(n_stages: int, housing: bool) -> _Layout:
    lateral, rotation, i = [], np.zeros((n_stages, 2), dtype=int), 0
    for j in range(n_stages + 1):
        lateral.append((i, i + 1))
        i += 2
        if j > 0:  # the gear of stage j (1-based) sits on shaft j
            rotation[j - 1, 1] = i
            i += 1
        if j < n_stages:  # the pinion of stage j + 1
            rotation[j, 0] = i
            i += 1
    plate = None
    if housing:
        plate = i + np.arange(2 * (n_stages + 1)).reshape(n_stages + 1, 2)
        i += plate.size
    twist = np.stack([rotation[:-1, 1], rotation[1:, 0]], axis=1)
    return _Layout(np.asarray(lateral), rotation, plate, i, twist)


class LateralTorsionalTrain(AbstractGearModel):
    """An S-stage spur/helical train with lateral (x, y) and torsional DOF, bearings and a housing (module docstring).

    Args:
        stages: S :class:`MeshStage` values, stage k (0-based) with ``members=(k, k + 1)`` (pinion shaft, gear
            shaft), base radii (r_p, r_g) m, the pinion's teeth, its :class:`MeshInterface` (faulty stiffness table,
            gear errors, backlash) and mesh damping ratio ξ.
        mass: gear masses (S, 2) kg, [pinion, gear] per stage ((2,) for one stage); a shaft's lateral mass is the sum
            of its gears'.
        inertia: polar moments (S, 2) kg m², same layout.
        bearing_stiffness, bearing_damping: shaft-to-housing (or to ground without a housing), N/m and N s/m: a
            number, (S+1,) per shaft, a 2×2 [[xx, xy], [yx, yy]] or (S+1, 2, 2).
        torque: input torque T on the input pinion, N m (> 0: drive flank).
        speed: input speed Ω₀, rad/s.
        housing: :class:`Housing` or ``None`` (bearings to ground).
        shaft_stiffness, shaft_damping: torsional stiffness (N m/rad) and damping (N m s/rad) of the S − 1
            intermediate shafts between their gear and pinion.
        line_of_action_angle: ψ_k (S,) rad, the direction of each stage's mesh force on its gear from the housing x
            axis (default 90°: along y).
        shaft_names: S + 1 names for the channels (default :func:`default_shaft_names`), static.

    Example:
        >>> from jgear.dynamics import ConstantStiffness, Housing, LateralTorsionalTrain, MeshInterface, MeshStage
        >>> mesh = MeshInterface(ConstantStiffness(3e8), 84 / 23)
        >>> stage = MeshStage(mesh, (0.0108, 0.0395), (0, 1), 23)
        >>> train = LateralTorsionalTrain((stage,), (0.22, 1.9), (4.9e-5, 3.5e-3), 1e8, 1e3, 20.0, 157.0,
        ...                               housing=Housing(5.0, 2e8, 2e3))
        >>> sorted(train.channels(jnp.zeros(1), train.initial_state()[None]))[:2]
        ['dte', 'dynamic_mesh_force']
    """

    stages: tuple[MeshStage, ...]
    mass: Float[Array, "S 2"]
    inertia: Float[Array, "S 2"]
    bearing_stiffness: Float[Array, "N 2 2"]
    bearing_damping: Float[Array, "N 2 2"]
    housing: Housing | None
    shaft_stiffness: Float[Array, " S1"]
    shaft_damping: Float[Array, " S1"]
    line_of_action_angle: Float[Array, " S"]
    torque: Float[Array, ""]
    speed: Float[Array, ""]
    shaft_names: tuple[str, ...] = eqx.field(static=True)

    def __init__(self, stages, mass, inertia, bearing_stiffness, bearing_damping, torque, speed, housing=None,
                 shaft_stiffness=None, shaft_damping=0.0, line_of_action_angle=math.pi / 2, shaft_names=None):
        stages = tuple(stages)
        if not stages or not all(isinstance(s, MeshStage) for s in stages):
            raise JGearError(f"train.stages: expected one or more MeshStage values, got {stages!r}")
        n_st = len(stages)
        for k, s in enumerate(stages):
            if s.members != (k, k + 1):
                raise JGearError(f"train.stages: stage {k + 1} must mesh shaft {k} with shaft {k + 1} "
                                 f"(members=({k}, {k + 1})), got members={s.members}")
        self.stages = stages

        def per_gear(value, name):
            v = jnp.asarray(value, dtype=float)
            if n_st == 1 and v.shape == (2,):
                v = v[None]
            if v.shape != (n_st, 2):
                raise JGearError(f"{name}: expected [pinion, gear] for each of the {n_st} stages, shape ({n_st}, 2), "
                                 f"got shape {v.shape}")
            check_positive(name, v)
            return v

        self.mass = per_gear(mass, "train.mass")
        self.inertia = per_gear(inertia, "train.inertia")
        self.bearing_stiffness = _per_shaft(bearing_stiffness, n_st + 1, "train.bearing_stiffness")
        self.bearing_damping = _per_shaft(bearing_damping, n_st + 1, "train.bearing_damping")
        _check_support("train.bearing_stiffness", self.bearing_stiffness, False)
        _check_support("train.bearing_damping", self.bearing_damping, True)
        if housing is not None and not isinstance(housing, Housing):
            raise JGearError(f"train.housing: expected a Housing or None, got {housing!r}")
        self.housing = None if housing is None else housing.at_locations(n_st + 1)
        if shaft_stiffness is None:
            if n_st > 1:
                raise JGearError(f"train.shaft_stiffness: missing (needed for the {n_st - 1} intermediate shafts)")
            shaft_stiffness = jnp.zeros(0)
        for name, v in (("train.shaft_stiffness", shaft_stiffness), ("train.shaft_damping", shaft_damping)):
            v = jnp.asarray(v, dtype=float)
            if v.ndim > 1 or (v.ndim == 1 and v.shape[0] != n_st - 1):
                raise JGearError(f"{name}: expected one value per intermediate shaft ({n_st - 1},), "
                                 f"got shape {v.shape}")
        check_positive("train.shaft_stiffness", shaft_stiffness)
        check_positive("train.shaft_damping", shaft_damping, allow_zero=True)
        self.shaft_stiffness = jnp.broadcast_to(jnp.asarray(shaft_stiffness, dtype=float), (n_st - 1,))
        self.shaft_damping = jnp.broadcast_to(jnp.asarray(shaft_damping, dtype=float), (n_st - 1,))
        angle = jnp.asarray(line_of_action_angle, dtype=float)
        if angle.ndim > 1 or (angle.ndim == 1 and angle.shape[0] != n_st):
            raise JGearError(f"train.line_of_action_angle: expected a number or one per stage ({n_st},), "
                             f"got shape {angle.shape}")
        self.line_of_action_angle = jnp.broadcast_to(angle, (n_st,))
        check_positive("train.torque", torque)
        check_positive("train.speed", speed)
        self.torque = jnp.asarray(torque, dtype=float)
        self.speed = jnp.asarray(speed, dtype=float)
        names = default_shaft_names(n_st) if shaft_names is None else tuple(str(x) for x in shaft_names)
        if len(names) != n_st + 1 or len(set(names)) != len(names):
            raise JGearError(f"train.shaft_names: expected {n_st + 1} different names (one per shaft), got {names!r}")
        self.shaft_names = names

    # ---- structure -------------------------------------------------------------------------------------------
    @property
    def layout(self) -> _Layout:
        """Static DOF indices (module docstring)."""
        return _layout(len(self.stages), self.housing is not None)

    @property
    def speed_ratios(self) -> tuple[float, ...]:
        """Nominal speed of every shaft relative to the input, Π 1/u (static)."""
        out = [1.0]
        for s in self.stages:
            out.append(out[-1] / s.mesh.ratio)
        return tuple(out)

    @property
    def speeds(self) -> Float[Array, " N"]:
        """Nominal speed of every shaft, rad/s."""
        return self.speed * jnp.asarray(self.speed_ratios)

    @property
    def mesh_frequencies(self) -> Float[Array, " S"]:
        """Mesh frequency of every stage, z_pk Ω_{k−1} / 2π (Hz)."""
        return jnp.stack([s.teeth * self.speeds[k] / (2 * jnp.pi) for k, s in enumerate(self.stages)])

    @property
    def mesh_frequency(self) -> Float[Array, ""]:
        """The input stage's mesh frequency (Hz); every stage's: :attr:`mesh_frequencies`."""
        return self.mesh_frequencies[0]

    @property
    def stage_torques(self) -> Float[Array, " S"]:
        """Mean torque on each stage's pinion, N m: T₁ = T, T_{k+1} = T_k r_gk / r_pk."""
        out = [self.torque]
        for s in self.stages[:-1]:
            out.append(out[-1] * s.base_radius[1] / s.base_radius[0])
        return jnp.stack(out)

    @property
    def mean_mesh_forces(self) -> Float[Array, " S"]:
        """Mean (static) mesh force of each stage, T_k / r_pk, N."""
        return self.stage_torques / jnp.stack([s.base_radius[0] for s in self.stages])

    def mesh_damping(self, k: int) -> Float[Array, ""]:
        """c_m of stage k (0-based), 2ξ√(k̄ m_e), N s/m."""
        s = self.stages[k]
        r1, r2 = s.base_radius
        m_e = 1.0 / (r1**2 / self.inertia[k, 0] + r2**2 / self.inertia[k, 1])
        return 2.0 * s.damping_ratio * jnp.sqrt(s.mesh.mean_stiffness() * m_e)

    def mesh_gradients(self) -> Float[Array, "S n"]:
        """∂δ_k/∂q: row k holds n_k at the pinion shaft, −n_k at the gear shaft, r_pk and −r_gk at the rotations."""
        lay = self.layout
        normal = jnp.stack([jnp.cos(self.line_of_action_angle), jnp.sin(self.line_of_action_angle)], axis=-1)
        g = jnp.zeros((len(self.stages), lay.n))
        for k, s in enumerate(self.stages):
            g = (g.at[k, lay.lateral[k]].set(normal[k]).at[k, lay.lateral[k + 1]].set(-normal[k])
                 .at[k, lay.rotation[k, 0]].set(s.base_radius[0]).at[k, lay.rotation[k, 1]].set(-s.base_radius[1]))
        return g

    def _mass_vector(self) -> Float[Array, " n"]:
        lay = self.layout
        lateral = jnp.concatenate([self.mass[:1, 0], self.mass[:-1, 1] + self.mass[1:, 0], self.mass[-1:, 1]])
        m = jnp.zeros(lay.n).at[lay.lateral].set(jnp.broadcast_to(lateral[:, None], lay.lateral.shape))
        m = m.at[lay.rotation].set(self.inertia)
        if lay.plate is not None:
            m = m.at[lay.plate].set(jnp.broadcast_to(self.housing.mass[:, None], lay.plate.shape))
        return m

    def _external(self) -> Float[Array, " n"]:
        """The drive T on the input pinion and the balancing load on the output gear (running senses), N m."""
        lay = self.layout
        load = self.mean_mesh_forces[-1] * self.stages[-1].base_radius[1]
        return jnp.zeros(lay.n).at[lay.rotation[0, 0]].add(self.torque).at[lay.rotation[-1, 1]].add(-load)

    def _structure_forces(self, q, qd) -> Float[Array, " n"]:
        """Generalised forces of the bearings, the housing and the intermediate shafts (linear in q, q̇)."""
        lay = self.layout
        u, v = q[lay.lateral], qd[lay.lateral]
        if lay.plate is None:
            big_u = big_v = jnp.zeros_like(u)
        else:
            big_u, big_v = q[lay.plate], qd[lay.plate]
        bearing = (jnp.einsum("jab,jb->ja", self.bearing_stiffness, u - big_u)
                   + jnp.einsum("jab,jb->ja", self.bearing_damping, v - big_v))
        gen = jnp.zeros_like(q).at[lay.lateral].add(-bearing)
        if lay.plate is not None:
            ground = (jnp.einsum("jab,jb->ja", self.housing.stiffness, big_u)
                      + jnp.einsum("jab,jb->ja", self.housing.damping, big_v))
            gen = gen.at[lay.plate].add(bearing - ground)
        if lay.twist.size:
            gear, pinion = lay.twist[:, 0], lay.twist[:, 1]
            tau = self.shaft_stiffness * (q[gear] - q[pinion]) + self.shaft_damping * (qd[gear] - qd[pinion])
            gen = gen.at[gear].add(-tau).at[pinion].add(tau)
        return gen

    # ---- meshes ----------------------------------------------------------------------------------------------
    def _mesh_forces(self, t, delta, rate) -> Float[Array, " S"]:
        """Mesh force of every stage (N) at time t for the DTEs δ (S,) and their rates."""
        out = []
        for k, s in enumerate(self.stages):
            w_p, w_g = self.speeds[k], self.speeds[k + 1]
            phi = w_p * t
            e, dp, dg = s.mesh.member_excitation(phi, w_g * t)
            out.append(s.mesh.force(phi, delta[k] - e, rate[k] - dp * w_p - dg * w_g, self.mesh_damping(k)))
        return jnp.stack(out)

    def mesh_forces(self, t, q, qd) -> Float[Array, " S"]:
        """Dynamic mesh force of every stage, N, at the state (q, q̇)."""
        g = self.mesh_gradients()
        return self._mesh_forces(t, g @ q, g @ qd)

    def __call__(self, t, y, args=None):
        t = step_time(t, args)
        n = self.layout.n
        q, qd = y[:n], y[n:]
        g = self.mesh_gradients()
        force = self._mesh_forces(t, g @ q, g @ qd)
        gen = self._external() + self._structure_forces(q, qd) - g.T @ force
        return jnp.concatenate([qd, gen / self._mass_vector()])

    def initial_state(self):
        """Static equilibrium under the torques with each mesh at its stiffness of t = 0, in contact on the drive
        flank (k₀(δ − e₀ − b) = F), the output gear's rotation held at 0 (the rigid-body mode's gauge)."""
        lay = self.layout
        g = self.mesh_gradients()
        zero = jnp.zeros(())
        k0 = jnp.stack([s.mesh.stiffness(zero) for s in self.stages])
        e0 = jnp.stack([s.mesh.member_excitation(zero, zero)[0] for s in self.stages])
        b = jnp.stack([s.mesh.half_backlash for s in self.stages])
        z = jnp.zeros(lay.n)
        kmat = -jax.jacfwd(lambda q: self._structure_forces(q, z))(z) + g.T @ (k0[:, None] * g)
        rhs = self._external() + g.T @ (k0 * (b + e0))
        free = np.delete(np.arange(lay.n), lay.rotation[-1, 1])
        q = z.at[free].set(jnp.linalg.solve(kmat[np.ix_(free, free)], rhs[free]))
        return jnp.concatenate([q, z])

    def jump_times(self, t1: float) -> np.ndarray:
        """Times in (0, t1) where any stage's stiffness jumps (the union over the stages; s, NumPy, concrete)."""
        if isinstance(self.speed, jax.core.Tracer):
            raise JGearError("jump_times: the speed is traced (jit/vmap); compute the jump times outside")
        speeds = float(self.speed) * np.asarray(self.speed_ratios)  # NumPy: concrete inside jit too
        times = [s.mesh.jump_times(float(w), t1) for s, w in zip(self.stages, speeds)]
        return np.unique(np.concatenate(times))

    def at_mean_stiffness(self, stiffness=None) -> LateralTorsionalTrain:
        """Every stage at constant stiffness (default: its mean; or a number / one per stage, N/m), no gear errors."""
        return eqx.tree_at(lambda m: m.stages, self, stages_at_mean_stiffness(self.stages, stiffness))

    def channels(self, t, y):
        """Per stage k = 1 … S: ``stage<k>_dte`` (δ_k, m), ``stage<k>_mesh_force`` (N),
        ``stage<k>_{pinion,gear}_angular_acceleration`` (rad/s²); per shaft <name>:
        ``shaft_<name>_{x,y}_{displacement,velocity,acceleration}``, ``housing_<name>_{x,y}_{…}`` (with a
        housing), ``shaft_<name>_twist`` (intermediate shafts, θ_g − θ_p, rad); ``dte`` and ``dynamic_mesh_force``
        are stage 1's."""
        lay = self.layout
        n = lay.n
        q, qd = y[:, :n], y[:, n:]
        acc = jax.vmap(self)(t, y)[:, n:]
        g = self.mesh_gradients()
        delta, rate = q @ g.T, qd @ g.T
        force = jax.vmap(self._mesh_forces)(t, delta, rate)
        out = {}
        for k in range(len(self.stages)):
            out[f"stage{k + 1}_dte"] = delta[:, k]
            out[f"stage{k + 1}_mesh_force"] = force[:, k]
            for m, member in enumerate(("pinion", "gear")):
                out[f"stage{k + 1}_{member}_angular_acceleration"] = acc[:, lay.rotation[k, m]]
        out["dte"], out["dynamic_mesh_force"] = out["stage1_dte"], out["stage1_mesh_force"]
        groups = [("shaft", lay.lateral)] + ([] if lay.plate is None else [("housing", lay.plate)])
        for j, name in enumerate(self.shaft_names):
            for kind, idx in groups:
                for a, axis in enumerate(AXES):
                    i = idx[j, a]
                    out[f"{kind}_{name}_{axis}_displacement"] = q[:, i]
                    out[f"{kind}_{name}_{axis}_velocity"] = qd[:, i]
                    out[f"{kind}_{name}_{axis}_acceleration"] = acc[:, i]
        for j, (gear, pinion) in enumerate(lay.twist):
            out[f"shaft_{self.shaft_names[j + 1]}_twist"] = q[:, gear] - q[:, pinion]
        return out
