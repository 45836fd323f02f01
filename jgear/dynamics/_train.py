"""Torsional gear trains: inertias joined by shafts (torsional springs) and gear meshes (after the profile-error
papers and Lees, Friswell & Litak 2011; docs/references.md).

Every angle θ_i is the vibratory rotation of inertia i in its own sense of rotation (the inertia turns at
Ω_i t + θ_i). A mesh s between driver i and driven j has the dynamic transmission error along its line of action

    δ_s = r_i θ_i − r_j θ_j,   elastic deflection  w_s = δ_s − e_s(φ_i, φ_j),

with e_s the gear errors of its two members, each a function of its own angle φ = Ω t (+ θ with ``parametric``).
The mesh force is F_s = Σ k(φ_i) f(w_s − g, b) + c_m ẇ_s (backlash f, :class:`MeshInterface`), with
c_m = 2ξ√(k̄ m_e), m_e = 1/(r_i²/I_i + r_j²/I_j). The equations follow from the potential ½k w² (Lagrange):

    I_i θ̈_i = T_i − Σ_shafts (k_s(θ_i − θ_j) + c_s(θ̇_i − θ̇_j)) − Σ_meshes F_s ∂w_s/∂θ_i,

with ∂w/∂θ_i = r_i − ∂e/∂φ_i and ∂w/∂θ_j = −r_j − ∂e/∂φ_j when the errors are evaluated at the actual angles
(``parametric=True``: the modified lever arm of an erroneous tooth; Lees et al.'s parametric terms D(t) come from
it), and r_i, −r_j otherwise. A shaft to ground (j = −1) is a spring to a reference turning at the nominal speed.

Built from it: the coupled two-inertia pair of the spur profile-error paper (shaft springs to ground), the two-stage
train of the profile-error papers (intermediate shaft), and the finite-mesh-stiffness form of Lees, Friswell &
Litak's four-inertia drive.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..errors import JGearError
from ._base import AbstractGearModel, check_positive, step_time
from ._mesh_interface import ConstantStiffness, MeshInterface


class MeshStage(eqx.Module):
    """One mesh of a train: ``members`` (driver, driven) inertia indices and the driver's ``teeth`` (static), base
    radii (r_i, r_j) m, the :class:`MeshInterface` (stiffness, backlash, gear errors) and the mesh damping ratio ξ."""

    mesh: MeshInterface
    base_radius: Float[Array, "2"]
    damping_ratio: Float[Array, ""]
    members: tuple[int, int] = eqx.field(static=True)
    teeth: int = eqx.field(static=True)

    def __init__(self, mesh, base_radius, members, teeth, damping_ratio=0.05):
        check_positive("stage.base_radius", base_radius)
        check_positive("stage.damping_ratio", damping_ratio, allow_zero=True)
        self.mesh = mesh
        self.base_radius = jnp.asarray(base_radius, dtype=float)
        self.damping_ratio = jnp.asarray(damping_ratio, dtype=float)
        self.members = (int(members[0]), int(members[1]))
        self.teeth = int(teeth)


def stages_at_mean_stiffness(stages, stiffness=None) -> tuple[MeshStage, ...]:
    """Every stage at constant stiffness (default: its mean; or a number / one per stage, N/m), no gear errors."""
    ks = ([None] * len(stages) if stiffness is None
          else list(jnp.broadcast_to(jnp.asarray(stiffness, float), (len(stages),))))
    out = []
    for s, k in zip(stages, ks):
        k = s.mesh.mean_stiffness() if k is None else k
        mesh = MeshInterface(ConstantStiffness(k), s.mesh.ratio, s.mesh.half_backlash)
        out.append(eqx.tree_at(lambda st: st.mesh, s, mesh))
    return tuple(out)


def _speed_ratios(n: int, shafts, stages) -> tuple[float, ...]:
    """Nominal speed of every inertia relative to inertia 0, propagated along shafts (equal speed) and meshes
    (Ω_j = Ω_i / ratio); a loop with a contradiction or an unconnected inertia is an error."""
    ratio = [None] * n
    ratio[0] = 1.0
    links = ([(i, j, 1.0) for i, j in shafts if j >= 0]
             + [(s.members[0], s.members[1], 1.0 / s.mesh.ratio) for s in stages])
    for _ in range(n):
        for i, j, r in links:
            for a, b, f in ((i, j, r), (j, i, 1.0 / r)):
                if ratio[a] is not None:
                    if ratio[b] is None:
                        ratio[b] = ratio[a] * f
                    elif not np.isclose(ratio[b], ratio[a] * f, rtol=1e-12):
                        raise JGearError(f"train: inertia {b} would turn at two speeds ({ratio[b]} and {ratio[a] * f})")
    missing = [i for i, r in enumerate(ratio) if r is None]
    if missing:
        raise JGearError(f"train: inertias {missing} are joined to inertia 0 by no shaft or mesh")
    return tuple(float(r) for r in ratio)


class TorsionalTrain(AbstractGearModel):
    """Args: inertia (n,) kg m²; shafts: static pairs (i, j), j = −1 for ground; shaft_stiffness, shaft_damping
    (S,) N m/rad and N m s/rad; stages: :class:`MeshStage` tuple; torque (n,) external constant torques, N m, in each
    inertia's sense of rotation (balanced: Σ T_i Ω_i = 0); speed Ω₀ of inertia 0 (rad/s); parametric (static)."""

    inertia: Float[Array, " n"]
    shaft_stiffness: Float[Array, " S"]
    shaft_damping: Float[Array, " S"]
    torque: Float[Array, " n"]
    speed: Float[Array, ""]
    stages: tuple[MeshStage, ...]
    shafts: tuple[tuple[int, int], ...] = eqx.field(static=True)
    parametric: bool = eqx.field(static=True)
    speed_ratios: tuple[float, ...] = eqx.field(static=True)

    def __init__(self, inertia, shafts, shaft_stiffness, shaft_damping, stages, torque, speed, parametric=False):
        check_positive("train.inertia", inertia)
        check_positive("train.shaft_stiffness", shaft_stiffness, allow_zero=True)
        check_positive("train.shaft_damping", shaft_damping, allow_zero=True)
        check_positive("train.speed", speed)
        self.inertia = jnp.asarray(inertia, dtype=float)
        n = self.inertia.shape[0]
        self.shafts = tuple((int(i), int(j)) for i, j in shafts)
        self.shaft_stiffness = jnp.asarray(shaft_stiffness, dtype=float).reshape(len(self.shafts))
        self.shaft_damping = jnp.asarray(shaft_damping, dtype=float).reshape(len(self.shafts))
        self.stages = tuple(stages)
        for s in self.stages:
            if not all(0 <= m < n for m in s.members) or s.members[0] == s.members[1]:
                raise JGearError(f"stage.members: need two different inertias in 0..{n - 1}, got {s.members}")
        self.torque = jnp.asarray(torque, dtype=float).reshape(n)
        self.speed = jnp.asarray(speed, dtype=float)
        self.parametric = bool(parametric)
        self.speed_ratios = _speed_ratios(n, self.shafts, self.stages)

    @property
    def speeds(self) -> Float[Array, " n"]:
        """Nominal speed of every inertia, rad/s."""
        return self.speed * jnp.asarray(self.speed_ratios)

    @property
    def mesh_frequencies(self) -> Float[Array, " M"]:
        return jnp.stack([s.teeth * self.speeds[s.members[0]] / (2 * jnp.pi) for s in self.stages])

    @property
    def mesh_frequency(self):
        return self.mesh_frequencies[0]

    def mesh_damping(self, stage: MeshStage) -> Float[Array, ""]:
        i, j = stage.members
        r1, r2 = stage.base_radius
        m_e = 1.0 / (r1**2 / self.inertia[i] + r2**2 / self.inertia[j])
        return 2.0 * stage.damping_ratio * jnp.sqrt(stage.mesh.mean_stiffness() * m_e)

    def _mesh(self, stage: MeshStage, t, q, qd):
        """(driver angle φ_i, w, ẇ, ∂w/∂θ_i, ∂w/∂θ_j, δ) of one mesh."""
        i, j = stage.members
        r1, r2 = stage.base_radius
        w_i, w_j = self.speeds[i], self.speeds[j]
        p = 1.0 if self.parametric else 0.0
        phi_i, phi_j = w_i * t + p * q[i], w_j * t + p * q[j]
        e, dp, dg = stage.mesh.member_excitation(phi_i, phi_j)
        delta = r1 * q[i] - r2 * q[j]
        rate = r1 * qd[i] - r2 * qd[j] - dp * (w_i + p * qd[i]) - dg * (w_j + p * qd[j])
        return phi_i, delta - e, rate, r1 - p * dp, -r2 - p * dg, delta

    def mesh_forces(self, t, q, qd) -> Float[Array, " M"]:
        """Dynamic mesh force of every stage, N."""
        out = []
        for s in self.stages:
            phi, w, rate, _, _, _ = self._mesh(s, t, q, qd)
            out.append(s.mesh.force(phi, w, rate, self.mesh_damping(s)))
        return jnp.stack(out)

    def _shaft_torques(self, q, qd):
        """Generalised forces of the shafts, (n,)."""
        gen = jnp.zeros_like(q)
        for k, (i, j) in enumerate(self.shafts):
            tw = q[i] - (q[j] if j >= 0 else 0.0)
            rt = qd[i] - (qd[j] if j >= 0 else 0.0)
            tau = self.shaft_stiffness[k] * tw + self.shaft_damping[k] * rt
            gen = gen.at[i].add(-tau)
            if j >= 0:
                gen = gen.at[j].add(tau)
        return gen

    def __call__(self, t, y, args=None):
        t = step_time(t, args)
        n = self.inertia.shape[0]
        q, qd = y[:n], y[n:]
        gen = self.torque + self._shaft_torques(q, qd)
        for s in self.stages:
            phi, w, rate, g_i, g_j, _ = self._mesh(s, t, q, qd)
            f = s.mesh.force(phi, w, rate, self.mesh_damping(s))
            i, j = s.members
            gen = gen.at[i].add(-f * g_i).at[j].add(-f * g_j)
        return jnp.concatenate([qd, gen / self.inertia])

    def initial_state(self):
        """Static equilibrium under the torques with each mesh at its stiffness of t = 0, in contact on the drive
        flank (δ = F/k + b + e). A train free of ground has a rigid-body mode: the minimum-norm solution is taken."""
        n = self.inertia.shape[0]
        kmat = jnp.zeros((n, n))
        rhs = self.torque
        for k, (i, j) in enumerate(self.shafts):
            g = jnp.zeros(n).at[i].set(1.0)
            if j >= 0:
                g = g.at[j].set(-1.0)
            kmat = kmat + self.shaft_stiffness[k] * jnp.outer(g, g)
        for s in self.stages:
            i, j = s.members
            r1, r2 = s.base_radius
            g = jnp.zeros(n).at[i].set(r1).at[j].set(-r2)
            k0 = s.mesh.stiffness(jnp.zeros(()))
            e0, _, _ = s.mesh.member_excitation(jnp.zeros(()), jnp.zeros(()))
            kmat = kmat + k0 * jnp.outer(g, g)
            rhs = rhs + k0 * (s.mesh.half_backlash + e0) * g
        q = jnp.linalg.lstsq(kmat, rhs)[0]
        return jnp.concatenate([q, jnp.zeros(n)])

    def at_mean_stiffness(self, stiffness=None):
        return eqx.tree_at(lambda m: m.stages, self, stages_at_mean_stiffness(self.stages, stiffness))

    def channels(self, t, y):
        n = self.inertia.shape[0]
        q, qd = y[:, :n], y[:, n:]
        acc = jax.vmap(self)(t, y)[:, n:]
        forces = jax.vmap(self.mesh_forces)(t, q, qd)
        out = {}
        for i in range(n):
            out[f"inertia{i}_angle"] = q[:, i]
            out[f"inertia{i}_angular_velocity"] = qd[:, i]
            out[f"inertia{i}_angular_acceleration"] = acc[:, i]
        for k, (i, j) in enumerate(self.shafts):
            out[f"shaft{k + 1}_twist"] = q[:, i] - (q[:, j] if j >= 0 else 0.0)
            out[f"shaft{k + 1}_twist_rate"] = qd[:, i] - (qd[:, j] if j >= 0 else 0.0)
        for m, s in enumerate(self.stages):
            delta = jax.vmap(lambda tt, qq, vv, s=s: self._mesh(s, tt, qq, vv)[5])(t, q, qd)
            out[f"stage{m + 1}_dte"] = delta
            out[f"stage{m + 1}_dynamic_mesh_force"] = forces[:, m]
        out["dte"] = out["stage1_dte"]
        out["dynamic_mesh_force"] = out["stage1_dynamic_mesh_force"]
        return out


def two_inertia_pair(mesh: MeshInterface, inertia, base_radius, torque, speed, teeth: int, damping_ratio=0.05,
                     shaft_stiffness=(0.0, 0.0), shaft_damping=(0.0, 0.0), parametric=False) -> TorsionalTrain:
    """The coupled torsional pair of the spur profile-error paper: pinion and gear, each on a shaft of torsional
    stiffness k_θi (N m/rad) and damping c_θi to ground; drive torque T₁ = ``torque`` (N m) on the pinion, load T₂ = T₁
    r_b2/r_b1 on the gear. With zero shaft stiffness it is the free pair (:class:`TorsionalPair`)."""
    r1, r2 = jnp.asarray(base_radius, dtype=float)
    torque = jnp.asarray(torque, dtype=float)
    stage = MeshStage(mesh, base_radius, (0, 1), teeth, damping_ratio)
    return TorsionalTrain(inertia, ((0, -1), (1, -1)), shaft_stiffness, shaft_damping, (stage,),
                          jnp.stack([torque, -torque * r2 / r1]), speed, parametric)


def two_stage_train(meshes: tuple[MeshInterface, MeshInterface], inertia, base_radius, teeth: tuple[int, int], torque,
                    speed, shaft_stiffness, shaft_damping=0.0, damping_ratio=0.05, parametric=False) -> TorsionalTrain:
    """Two spur stages joined by an intermediate shaft (profile-error papers): inertias (pinion 1, gear 1, pinion 2,
    gear 2) kg m², base radii ((r₁, r₂), (r₃, r₄)) m, driver teeth (z₁, z₃), drive torque on pinion 1 (N m), its speed
    (rad/s), intermediate-shaft stiffness (N m/rad) and damping. The output load balances the drive: T₄ = T₁
    (r₂/r₁)(r₄/r₃)."""
    rb = jnp.asarray(base_radius, dtype=float)
    torque = jnp.asarray(torque, dtype=float)
    zeta = jnp.broadcast_to(jnp.asarray(damping_ratio, dtype=float), (2,))
    stages = (MeshStage(meshes[0], rb[0], (0, 1), teeth[0], zeta[0]),
              MeshStage(meshes[1], rb[1], (2, 3), teeth[1], zeta[1]))
    load = -torque * (rb[0, 1] / rb[0, 0]) * (rb[1, 1] / rb[1, 0])
    torques = jnp.stack([torque, 0.0 * torque, 0.0 * torque, load])
    return TorsionalTrain(inertia, ((1, 2),), shaft_stiffness, shaft_damping, stages, torques, speed, parametric)
