"""The 13-DOF helical gear system with gearbox housing and mixed-EHL friction, after *Mesh Stiffness and
Dynamics of Pitted Helical Gears* (the pitted-helical-gear paper; docs/references.md).

q = {θ_M, θ_p, θ_g, θ_L, x_p, y_p, z_p, x_g, y_g, z_g, x_f, y_f, z_f}: motor, pinion, gear and load rotations
(vibratory, each in its own running sense: the pinion turns at Ω₁t + θ_p, the gear at Ω₁t z₁/z₂ + θ_g),
translations of pinion, gear and housing (x along the common pitch-circle tangent, y along the line of centres, z
axial). The transverse line of action is l = (cos α, sin α, 0), α the working transverse pressure angle, and the
tooth normal is
n = (cos β_b cos α, cos β_b sin α, sin β_b) (the paper's components F cos β_b cos α, F cos β_b sin α, F sin β_b).

The normal mesh deflection is the projection on n of the pinion's contact-point displacement minus the gear's,

    δ_t = r_bp θ_p − r_bg θ_g + (x_p − x_g) cos α + (y_p − y_g) sin α          (the paper's δ_t, transverse)
    δ_n = δ_t cos β_b + (z_p − z_g) sin β_b − e(θ)

and the normal mesh force F = Σ_slices k_i f(δ_n − g_i, b) + c_m δ̇_n (k_i of every slice of every pair from the
stiffness table, b the half backlash, c_m = 2ξ√(k̄ m_e / cos²β_b), m_e = I_p I_g / (I_p r_bg² + I_g r_bp²)). The gear
receives +F n, the pinion −F n; the moments on the rotations are ∓r_b F cos β_b. This is the virtual work of
½ k δ_n², so the equations are symmetric (the paper instead writes δ_m = δ_t / cos β_b with the moment R_b F, which is
not the gradient of any potential, and c_m with R_bp² R_bg² in the numerator, which is not a damping in N s/m).

Friction per slice: F_f,i = μ_i F_i, μ_i = Xu–Kahraman(SR_i, P_h,i, V_e,i, R_i, S) (:mod:`._ehl_friction`) with the
slice load F_i (its share of the mesh force), the contact point's roll lengths ρ₁ = r_bp (tan α + θ_loc),
ρ₂ = T₁T₂ − ρ₁, surface speeds V₁ = Ω₁ρ₁, V₂ = Ω₂ρ₂, V_e = (V₁ + V₂)/2, SR = (V₁ − V₂)/V_e, normal radius
R = ρ₁ρ₂ / ((ρ₁ + ρ₂) cos β_b), P_h the Hertz pressure of F_i on the slice's contact length (Δw − pit loss)/cos β_b,
and the pitted pair's roughness raised to S L / L_spall (the paper's; L, L_spall its contact length without and with
the pits). Friction acts along t = (sin α, −cos α, 0), the direction of both surfaces' transverse speeds: on the
pinion −Σ μ_i F_i sgn(V₁ − V₂) t, on the gear the opposite, which changes sign at the pitch point; its moments are
M_p = −Σ μ_i F_i sgn ρ₁ and M_g = +Σ μ_i F_i sgn ρ₂.

    I_M θ̈_M = T − c_M θ̇_M − k₁(θ_M − θ_p) − c₁(θ̇_M − θ̇_p)
    I_p θ̈_p = k₁(θ_M − θ_p) + c₁(…) − r_bp F cos β_b + M_p
    I_g θ̈_g = −k₂(θ_g − θ_L) − c₂(…) + r_bg F cos β_b + M_g
    I_L θ̈_L = k₂(θ_g − θ_L) + c₂(…) − T z₂/z₁
    m_p ẍ_p = −F n − F_fs t − K_p (x_p − x_f) − C_p (ẋ_p − ẋ_f)     (x = (x, y, z), K diagonal per direction)
    m_g ẍ_g = +F n + F_fs t − K_g (x_g − x_f) − C_g (ẋ_g − ẋ_f)
    m_f ẍ_f = K_p (x_p − x_f) + K_g (x_g − x_f) + C… − 4 K_bolt x_f − 4 C_bolt ẋ_f

c_M is the motor's speed droop (torque falls with speed), which sets the mean speed when friction takes power out;
with c_M = 0 the mean rotation drifts at the friction loss.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._members import MEMBERS
from ..errors import JGearError
from ..stiffness import MeshStiffnessTable
from ._base import AbstractSingleMeshModel, check_positive, step_time
from ._ehl_friction import MixedEHLFriction, hertz_line_pressure
from ._mesh_interface import MeshInterface, backlash

DOF = ("motor_angle", "pinion_angle", "gear_angle", "load_angle", "pinion_x", "pinion_y", "pinion_z", "gear_x",
       "gear_y", "gear_z", "housing_x", "housing_y", "housing_z")


def _per_member(value, name) -> Float[Array, "2 3"]:
    """(pinion, gear) × (x, y, z) from a scalar, a (3,) per direction or a (2, 3)."""
    v = jnp.asarray(value, dtype=float)
    v = jnp.broadcast_to(v, (2, 3)) if v.ndim < 2 else v
    if v.shape != (2, 3):
        raise JGearError(f"{name}: expected one value, (x, y, z) or [[pinion x, y, z], [gear x, y, z]], "
                         f"got shape {v.shape}")
    return v


def _three(value, name) -> Float[Array, "3"]:
    v = jnp.broadcast_to(jnp.asarray(value, dtype=float), (3,))
    return v


class MeshState(eqx.Module):
    """Mesh quantities at one instant: normal force F (N), signed friction F_fs along t (N), friction magnitude
    Σ μ_i F_i (N), friction moments on pinion and gear (N m, in their running senses), load-weighted mean μ, the
    transverse DTE δ_t (m) and the normal deflection δ_n − e (m)."""

    force: Float[Array, ""]
    friction_signed: Float[Array, ""]
    friction: Float[Array, ""]
    pinion_moment: Float[Array, ""]
    gear_moment: Float[Array, ""]
    coefficient: Float[Array, ""]
    dte: Float[Array, ""]
    deflection: Float[Array, ""]


class HelicalHousingSystem(AbstractSingleMeshModel):
    """The 13-DOF helical gear pair on bearings in a housing bolted to the ground, with mixed-EHL friction.

    Args:
        mesh: :class:`MeshInterface` whose stiffness is a :class:`~jgear.stiffness.MeshStiffnessTable` of the helical
            pair (its slices carry the per-slice loads and friction; a constant stiffness runs without friction).
        pair: the :class:`~jgear.geometry.GearPair` (base radii, working pressure angle, base helix angle, E, ν).
        inertia: (I_M, I_p, I_g, I_L), kg m².  mass: (m_p, m_g, m_f), kg.
        coupling_stiffness, coupling_damping: (motor–pinion, gear–load), N m/rad and N m s/rad.
        bearing_stiffness, bearing_damping: gear-to-housing supports, N/m and N s/m, per member and direction.
        bolt_stiffness, bolt_damping: per bolt and direction (x, y, z), N/m and N s/m; ``n_bolts`` bolts (static).
        torque: pinion torque T (N m); the load takes T z₂/z₁.  speed: pinion speed Ω₁ (rad/s).
        damping_ratio: mesh damping ratio ξ_g.  motor_damping: speed droop c_M (N m s/rad).
        friction: :class:`MixedEHLFriction` or None (no friction).

    Example:
        >>> model = helical_example_system()            # 34/52, m_n 2 mm, β 15°, 100 N m, 6000 rpm
        >>> r = simulate(model, 0.02, 51200.0, 0.01, GridStepping(steps_per_sample=2))
        >>> r.channels["housing_y_acceleration"]
    """

    mesh: MeshInterface
    pair: eqx.Module
    inertia: Float[Array, "4"]
    mass: Float[Array, "3"]
    coupling_stiffness: Float[Array, "2"]
    coupling_damping: Float[Array, "2"]
    bearing_stiffness: Float[Array, "2 3"]
    bearing_damping: Float[Array, "2 3"]
    bolt_stiffness: Float[Array, "3"]
    bolt_damping: Float[Array, "3"]
    torque: Float[Array, ""]
    speed: Float[Array, ""]
    damping_ratio: Float[Array, ""]
    motor_damping: Float[Array, ""]
    friction: MixedEHLFriction | None
    teeth: tuple[int, int] = eqx.field(static=True)
    n_bolts: int = eqx.field(static=True)

    def __init__(self, mesh, pair, inertia, mass, coupling_stiffness, coupling_damping, bearing_stiffness,
                 bearing_damping, bolt_stiffness, bolt_damping, torque, speed, damping_ratio=0.05, motor_damping=8.0,
                 friction=None, n_bolts=4):
        check_positive("system.inertia", inertia)
        check_positive("system.mass", mass)
        check_positive("system.coupling_stiffness", coupling_stiffness)
        check_positive("system.coupling_damping", coupling_damping, allow_zero=True)
        check_positive("system.bearing_stiffness", bearing_stiffness)
        check_positive("system.bearing_damping", bearing_damping, allow_zero=True)
        check_positive("system.bolt_stiffness", bolt_stiffness)
        check_positive("system.bolt_damping", bolt_damping, allow_zero=True)
        check_positive("operating.pinion_torque", torque)
        check_positive("operating.speed", speed)
        check_positive("operating.mesh_damping_ratio", damping_ratio, allow_zero=True)
        check_positive("operating.motor_damping", motor_damping, allow_zero=True)
        if int(n_bolts) < 1:
            raise JGearError(f"system.n_bolts: must be >= 1, got {n_bolts!r}")
        if np.shape(inertia) != (4,):
            raise JGearError(f"system.inertia: expected (I_M, I_p, I_g, I_L), got shape {np.shape(inertia)}")
        if np.shape(mass) != (3,):
            raise JGearError(f"system.mass: expected (m_pinion, m_gear, m_housing), got shape {np.shape(mass)}")
        if friction is not None and not isinstance(mesh.stiffness, MeshStiffnessTable):
            raise JGearError("system.friction: per-slice friction needs a MeshStiffnessTable mesh (jgear.stiffness."
                             "tabulate); pass friction=None for a constant stiffness")
        f = lambda v: jnp.asarray(v, dtype=float)
        self.mesh, self.pair = mesh, pair
        self.inertia, self.mass = f(inertia), f(mass)
        self.coupling_stiffness = jnp.broadcast_to(f(coupling_stiffness), (2,))
        self.coupling_damping = jnp.broadcast_to(f(coupling_damping), (2,))
        self.bearing_stiffness = _per_member(bearing_stiffness, "system.bearing_stiffness")
        self.bearing_damping = _per_member(bearing_damping, "system.bearing_damping")
        self.bolt_stiffness = _three(bolt_stiffness, "system.bolt_stiffness")
        self.bolt_damping = _three(bolt_damping, "system.bolt_damping")
        self.torque, self.speed = f(torque), f(speed)
        self.damping_ratio, self.motor_damping = f(damping_ratio), f(motor_damping)
        self.friction = friction
        self.teeth = tuple(int(z) for z in pair.teeth)
        self.n_bolts = int(n_bolts)

    # ---- geometry ---------------------------------------------------------------------------
    @property
    def mesh_frequency(self):
        return self.teeth[0] * self.speed / (2.0 * jnp.pi)

    @property
    def ratio(self) -> float:
        return self.teeth[1] / self.teeth[0]

    @property
    def load_torque(self) -> Float[Array, ""]:
        """T z₂/z₁ (N m): the load torque that balances T without friction."""
        return self.torque * self.ratio

    @property
    def static_force(self) -> Float[Array, ""]:
        """Transverse static mesh force T / r_bp (N); the normal force is this / cos β_b."""
        return self.torque / self.pair.base_radius[0]

    def _directions(self):
        a, bb = self.pair.working_pressure_angle, self.pair.base_helix_angle
        normal = jnp.stack([jnp.cos(bb) * jnp.cos(a), jnp.cos(bb) * jnp.sin(a), jnp.sin(bb)])
        tangent = jnp.stack([jnp.sin(a), -jnp.cos(a), 0.0])
        return normal, tangent

    def mesh_vector(self) -> Float[Array, "13"]:
        """∂δ_n/∂q: the row that projects the displacements on the tooth normal."""
        rb = self.pair.base_radius
        n, _ = self._directions()
        cb = jnp.cos(self.pair.base_helix_angle)
        z = jnp.zeros(())
        return jnp.concatenate([jnp.stack([z, rb[0] * cb, -rb[1] * cb, z]), n, -n, jnp.zeros(3)])

    @property
    def equivalent_mass(self) -> Float[Array, ""]:
        """Torsional equivalent mass along the normal, m_e / cos²β_b with m_e = I_p I_g / (I_p r_bg² + I_g r_bp²),
        kg."""
        rb = self.pair.base_radius
        ip, ig = self.inertia[1], self.inertia[2]
        return ip * ig / (ip * rb[1] ** 2 + ig * rb[0] ** 2) / jnp.cos(self.pair.base_helix_angle) ** 2

    @property
    def mesh_damping(self) -> Float[Array, ""]:
        return 2.0 * self.damping_ratio * jnp.sqrt(self.mesh.mean_stiffness() * self.equivalent_mass)

    # ---- mesh -------------------------------------------------------------------------------
    def mesh_state(self, t, q, qd, with_friction: bool = True) -> MeshState:
        """Mesh force, friction and deflections at time t (s) for displacements q and velocities qd."""
        theta = self.speed * t
        g = self.mesh_vector()
        e, de, _ = self.mesh.excitation(theta)
        cb = jnp.cos(self.pair.base_helix_angle)
        dte = (g[:10] @ q[:10] - jnp.sin(self.pair.base_helix_angle) * (q[6] - q[9])) / cb
        defl = g @ q - e
        rate = g @ qd - de * self.speed
        table = self.mesh.stiffness
        if isinstance(table, MeshStiffnessTable):
            k, gap, local, left = table.contact_details(theta)
        else:
            k, gap = table.contacts(theta)
        elastic = k * backlash(defl, self.mesh.half_backlash, gap)
        total = k.sum()
        share = k / jnp.where(total > 0, total, 1.0)
        in_contact = jnp.abs(defl) > self.mesh.half_backlash
        loads = elastic + jnp.where(in_contact, self.mesh_damping * rate, 0.0) * share  # (P, S)
        force = loads.sum()
        zero = jnp.zeros(())
        if self.friction is None or not with_friction or not isinstance(table, MeshStiffnessTable):
            return MeshState(force, zero, zero, zero, zero, zero, dte, defl)
        p = self.pair
        # The slice's contact width and its touching decision come from the stiffness (contact_details), not
        # recomputed here as slice_width − lost: with a pit edge on a slice boundary (6 slices, the 8 mm pit of
        # the helical example) the pit covers a slice up to rounding, the stiffness saw a 1-ulp width (4.3e-19 m,
        # k = 7.5e-8 N/m, touching) and this recomputation rounded to exactly 0, so P_h = √(F_i / 0 …) = inf and
        # μ = NaN, and the vmapped batch went non-finite. A width below 1e-9 of the slice is now no contact everywhere
        # (jgear.stiffness._mesh.remaining_width), and the width here is > 0 wherever the slice touches.
        touching = left > 0.0  # (P, S), exactly where k > 0
        inside = (local >= table.window[0]) & (local < table.window[1])
        pair_left = left.sum(-1)
        length = jnp.where(inside, table.slice_width, 0.0).sum(-1)
        rough = jnp.where(pair_left > 0, length / jnp.where(pair_left > 0, pair_left, 1.0), 1.0)  # L / L_spall per pair
        width = left
        rb, a = p.base_radius, p.working_pressure_angle
        rho1 = rb[0] * (jnp.tan(a) + local)
        rho2 = p.line_of_action_length - rho1
        ok = touching & (rho1 > 0) & (rho2 > 0)
        rho1, rho2 = jnp.where(ok, rho1, 1.0), jnp.where(ok, rho2, 1.0)
        v1, v2 = self.speed * rho1, self.speed / self.ratio * rho2
        ve = 0.5 * (v1 + v2)
        sr = (v1 - v2) / ve
        radius = rho1 * rho2 / ((rho1 + rho2) * cb)
        fi = jnp.where(ok, jnp.maximum(loads, 0.0), 0.0)
        contact_length = jnp.where(ok, width, 1.0) / cb
        ph = hertz_line_pressure(fi / contact_length, radius, p.young, p.poisson) * 1e-9  # GPa
        mu = jnp.where(ok, self.friction(sr, ph, ve, radius, rough[:, None]), 0.0)
        ff = mu * fi
        sgn = jnp.sign(sr)
        signed = (ff * sgn).sum()
        magnitude = ff.sum()
        coefficient = magnitude / jnp.where(fi.sum() > 0, fi.sum(), 1.0)
        return MeshState(force, signed, magnitude, -(ff * sgn * rho1).sum(), (ff * sgn * rho2).sum(), coefficient,
                         dte, defl)

    # ---- equations of motion ----------------------------------------------------------------
    def _accelerations(self, t, q, qd, with_friction=True):
        s = self.mesh_state(t, q, qd, with_friction)
        n, tan = self._directions()
        rb = self.pair.base_radius
        cb = jnp.cos(self.pair.base_helix_angle)
        k1, k2 = self.coupling_stiffness
        c1, c2 = self.coupling_damping
        tw1 = k1 * (q[0] - q[1]) + c1 * (qd[0] - qd[1])
        tw2 = k2 * (q[2] - q[3]) + c2 * (qd[2] - qd[3])
        rot = jnp.stack([
            self.torque - self.motor_damping * qd[0] - tw1,
            tw1 - rb[0] * s.force * cb + s.pinion_moment,
            -tw2 + rb[1] * s.force * cb + s.gear_moment,
            tw2 - self.load_torque,
        ]) / self.inertia
        xp, xg, xf = q[4:7], q[7:10], q[10:13]
        vp, vg, vf = qd[4:7], qd[7:10], qd[10:13]
        bp = self.bearing_stiffness[0] * (xp - xf) + self.bearing_damping[0] * (vp - vf)
        bg = self.bearing_stiffness[1] * (xg - xf) + self.bearing_damping[1] * (vg - vf)
        mesh = s.force * n + s.friction_signed * tan  # on the gear
        bolts = self.n_bolts * (self.bolt_stiffness * xf + self.bolt_damping * vf)
        acc = jnp.concatenate([(-mesh - bp) / self.mass[0], (mesh - bg) / self.mass[1],
                               (bp + bg - bolts) / self.mass[2]])
        return jnp.concatenate([rot, acc]), s

    def __call__(self, t, y, args=None):
        t = step_time(t, args)
        q, qd = y[:13], y[13:]
        qdd, _ = self._accelerations(t, q, qd)
        return jnp.concatenate([qd, qdd])

    def initial_state(self):
        """Static equilibrium at the stiffness of t = 0, without friction and backlash (θ_L = 0; the backlash is
        taken up by turning motor and pinion)."""
        no_gap = eqx.tree_at(lambda m: m.mesh.half_backlash, self, jnp.zeros(()))
        zero = jnp.zeros(13)
        f = lambda q: no_gap._accelerations(jnp.zeros(()), q, zero, with_friction=False)[0]
        # linearise inside the contact (the backlash function has zero slope at δ = 0); the system is affine there
        guess = zero.at[1].set(self.static_force / (self.mesh.stiffness(jnp.zeros(())) * self.pair.base_radius[0]))
        b, lin = jax.linearize(f, guess)
        a = jax.vmap(lin, out_axes=1)(jnp.eye(13))
        keep = jnp.array([i for i in range(13) if i != 3])
        step = jnp.linalg.solve(a[keep][:, keep], -b[keep])
        q = guess.at[keep].add(step)
        shift = self.mesh.half_backlash / (self.pair.base_radius[0] * jnp.cos(self.pair.base_helix_angle))
        q = q.at[0].add(shift).at[1].add(shift)
        # the rigid rotation's steady speed offset under the friction loss, (M_p + M_g z₁/z₂) / c_M (mean over a pitch)
        rigid = jnp.array([1.0, 1.0, 1.0 / self.ratio, 1.0 / self.ratio])
        if self.friction is not None and isinstance(self.mesh.stiffness, MeshStiffnessTable):
            ts = (jnp.arange(16) + 0.5) / 16 / self.mesh_frequency
            s = jax.vmap(lambda t: self.mesh_state(t, q, zero))(ts)
            loss = jnp.mean(s.pinion_moment + s.gear_moment / self.ratio)
            omega = jnp.where(self.motor_damping > 0,
                              loss / jnp.where(self.motor_damping > 0, self.motor_damping, 1.0), 0.0)
        else:
            omega = jnp.zeros(())
        return jnp.concatenate([q, (omega * rigid), jnp.zeros(9)])

    def at_mean_stiffness(self, stiffness=None):
        """Constant mesh stiffness (default the mean), no gear errors and no friction: the LTI system."""
        model = super().at_mean_stiffness(stiffness)
        return eqx.tree_at(lambda m: m.friction, model, None, is_leaf=lambda x: x is None)

    def channels(self, t, y):
        q, qd = y[:, :13], y[:, 13:]
        qdd, s = jax.vmap(self._accelerations)(t, q, qd)
        bb = self.pair.base_helix_angle
        out = {
            "dte": s.dte,
            "mesh_deflection": s.deflection,
            "dynamic_mesh_force": s.force,
            "transverse_mesh_force": s.force * jnp.cos(bb),
            "axial_mesh_force": s.force * jnp.sin(bb),
            "friction_force": s.friction,
            "sliding_friction_force": s.friction_signed,
            "pinion_friction_moment": s.pinion_moment,
            "gear_friction_moment": s.gear_moment,
            "friction_coefficient": s.coefficient,
        }
        for i, name in enumerate(("motor", "pinion", "gear", "load")):
            out[f"{name}_angular_velocity"] = qd[:, i]
            out[f"{name}_angular_acceleration"] = qdd[:, i]
        for m, name in enumerate((*MEMBERS, "housing")):
            for k, axis in enumerate("xyz"):
                i = 4 + 3 * m + k
                out[f"{name}_{axis}_displacement"] = q[:, i]
                out[f"{name}_{axis}_velocity"] = qd[:, i]
                out[f"{name}_{axis}_acceleration"] = qdd[:, i]
        return out


def _disc(pair, member, density):
    """(mass, polar inertia) of a solid disc between the bore and the pitch circle, face width b."""
    r, ri, b = pair.pitch_radius[member], pair.bore_radius[member], pair.face_width
    m = density * jnp.pi * (r**2 - ri**2) * b
    return m, 0.5 * m * (r**2 + ri**2)


def helical_example_pair(helix_angle_deg: float = 15.0):
    """The pitted-helical-gear paper's Table 1 pair: 34/52, m_n 2 mm, b 12 mm, α_n 20°, β 15°, E 2.0e11 Pa, ν 0.3,
    bore radius 15 mm."""
    from ..geometry import GearPair

    return GearPair((34, 52), 2e-3, math.radians(20.0), 12e-3, helix_angle=math.radians(helix_angle_deg),
                    young=2.0e11, poisson=0.3, bore_radius=(0.015, 0.015))


def helical_example_system(faults=(), n_slices: int = 8, friction=None, pair=None, torque=100.0, rpm=6000.0,
                           n_nodes: int = 65, table=None, **overrides) -> HelicalHousingSystem:
    """The pitted-helical-gear paper's 13-DOF system: its Table 1 pair (100 N m, 6000 rpm: f_m = 3400 Hz) with the
    values the paper does not give chosen here (``overrides`` replaces any :class:`HelicalHousingSystem` argument):

    * gear bodies: steel discs (7850 kg/m³) between the 15 mm bore and the pitch circle: m_p 0.301 kg,
      I_p 2.20e-4 kg m², m_g 0.785 kg, I_g 1.23e-3 kg m²; motor I_M 0.02 kg m², load I_L 0.05 kg m²;
    * couplings: the torsional stiffness G π D⁴ / (32 L) of the paper's Table 4 shafts (70 mm × Ø50 mm and
      85 mm × Ø60 mm, G = 80 GPa): 7.01e5 and 1.20e6 N m/rad, damping 2 N m s/rad;
    * bearings (pinion and gear to housing): 1e8, 1e8, 5e7 N/m in x, y, z, damping 1e3, 1e3, 5e2 N s/m;
    * housing 10 kg on four bolts of 5e7, 5e7, 1e8 N/m and 2e3 N s/m each (x, y, z);
    * mesh damping ratio ξ_g 0.05, motor speed droop 8 N m s/rad (2 % slip at 100 N m and 6000 rpm);
    * friction (default): Xu–Kahraman with ν₀ = 10 mPa·s and S = 0.3 µm (``friction=False`` for none).

    The stiffness is the jgear slicing model (``n_slices`` slices, tabulated on ``n_nodes`` angles) with ``faults``,
    or a ready ``table`` (:func:`~jgear.stiffness.tabulate`) of ``pair``.
    """
    from ..stiffness import MeshStiffness, tabulate

    pair = helical_example_pair() if pair is None else pair
    mp, ip = _disc(pair, 0, 7850.0)
    mg, ig = _disc(pair, 1, 7850.0)
    shaft = lambda d, length: 8.0e10 * math.pi * d**4 / 32.0 / length
    if table is None:  # any stiffness with ``contacts`` (a ConstantStiffness runs without friction)
        table = tabulate(MeshStiffness(pair, n_slices=n_slices, faults=tuple(faults)), n_nodes)
    if friction is None:
        friction = MixedEHLFriction(10.0, 0.3)
    if friction is False or not isinstance(table, MeshStiffnessTable):
        friction = None
    args = dict(
        mesh=MeshInterface(table, pair.teeth[1] / pair.teeth[0]),
        pair=pair,
        inertia=jnp.stack([jnp.asarray(0.02), ip, ig, jnp.asarray(0.05)]),
        mass=jnp.stack([mp, mg, jnp.asarray(10.0)]),
        coupling_stiffness=(shaft(0.05, 0.07), shaft(0.06, 0.085)),
        coupling_damping=2.0,
        bearing_stiffness=(1e8, 1e8, 5e7),
        bearing_damping=(1e3, 1e3, 5e2),
        bolt_stiffness=(5e7, 5e7, 1e8),
        bolt_damping=2e3,
        torque=torque,
        speed=rpm * 2.0 * math.pi / 60.0,
        damping_ratio=0.05,
        motor_damping=8.0,
        friction=friction,
    )
    args.update(overrides)
    return HelicalHousingSystem(**args)
