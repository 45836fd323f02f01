"""Tooth root crack. Two models (static ``model``): ``"section"`` (default, below) and ``"root"`` (cracked root):
the crack does not thin the beam; the cracked root is an edge-cracked strip of width W = γ·2h_c with a crack of
depth a = q sin α_c (s = a/W), whose energy-release integral (Tada's F_M, F_N for bending and tension) gives the
extra compliance ΔC = β (2π a²/(E B)) ∫₀¹ t (σ_M F_M(st) + σ_N F_N(st))² dt, σ_M = 6 cos α₁ (u_f + λ q cos α_c)/W²,
σ_N = −sin α₁/W (u_f: the load line's crossing height, Sainsot's). Calibrated on the project's FE (ratio
cracked/healthy; 23/84 both members, 45-tooth pinion): β = 3.5, γ = 1.5, λ = 0.5, κ = 0 (no thinned zone).
Domain: 45° cracks, q₀ ≤ 2 mm at m = 2 mm (≤ 3 mm at m = 3), z 23–84, s < 1 (checked: q < max_depth).

Tooth root crack (the cylindrical-gear fault study, after Tian 2004 and Chen & Shao 2011: the "limit line" model),
across the face and past the tooth centre line.

A straight crack of depth q₀ starts at the root of the loaded flank at angle α_c to the tooth centre line; its tip
lies at the signed distance h_q = h_c − q₀ sin α_c from the centre line. The material beyond the limit line (the
parallel to the centre line through the crack tip) carries no stress, so the effective section at half thickness h
is t = h + min(h, h_q) (the study's I_x = (h_x + h_q)³ w / 12 where h_x > h_q, intact 2h_x elsewhere; the study prints
the intact branch as "(h_x + h_x)", i.e. 2h_x). Then A = t w, I = t³ w / 12 in the bending, shear and axial energies;
Hertz and foundation terms are unchanged (the crack is inside the tooth).

**Reference thickness h_c.** jgear measures h_q from the widest section of the modelled tooth, h_c = r_b α₂
(r_f < r_b) rather than from the half thickness at the root, r_b sin α₂: the involute just above the base circle is
wider by r_b(α₂ − sin α₂) ≈ r_b α₂³ / 6 (≈ 2 µm for 23 teeth, m = 2), and with the root value a vanishing crack would
cut off that sliver and leave a jump at q₀ = 0. With the widest section, q₀ → 0 is exactly healthy and continuous.

**Past the centre line** (q₀ sin α_c > h_c, h_q < 0). The parallel limit line would cross the far flank and sever
the tooth, which is not what a deep root crack does. jgear uses a limit curve from the crack tip to the tooth tip
that follows the flank, y = h_q h / h_c (at the tip distance |h_q| beyond the centre line where h = h_c, on the
centre line at the tooth tip): t = h (1 + h_q / h_c), continuous with the first case at h_q = 0 and monotone in q₀;
the tooth is severed only when
the crack reaches the far flank (q₀ sin α_c = 2 h_c, rejected as too deep).

**Start position.** A crack may start higher on the flank (``start_height`` u_s above the root circle): only sections
at or above its start lie in the stress-free zone, h_c is the widest of them, and the root segment stays intact. A
contact below the start sees no change.

**Across the face** the depth follows q(z) = q₀ (1 − z / L_c)^p for 0 ≤ z < L_c from the front face (z = 0) and 0
beyond: p = 0 a uniform crack over L_c, p = 0.5 the parabolic crack front of Chen & Shao (2011); each transverse
slice takes the depth at its centre (use ``n_slices`` > 1 to resolve a partial crack on a spur gear).

**Validity.** Linear beam theory on the centre line with a stress-free zone bounded by a straight limit line; no
crack-tip singularity or crack closure; the crack does not open the gear body (the foundation term is healthy).
The parallel limit line overestimates the loss for shallow, steep cracks; results past the centre line depend on
the limit-line assumption (published models differ) and should be read as trends.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..errors import CaseError
from ..tooth._foundation import load_line_distance
from ..tooth._section import section_change
from ..tooth._tooth import root_segment_compliance, root_segment_start
from ._base import AbstractToothFault, concrete
from ._geometry import ToothGeometry


def _solve_profile(geom: ToothGeometry, value, target, slope, top, before, iterations: int = 48):
    """α ∈ [α_tip, top] with value(α) = target, where ``before(value(α), target)`` holds on the tip side of the root
    (value is monotone there); bisection, then one Newton step with ``slope`` = dvalue/dα that carries the implicit
    derivative dα/dtarget = 1/slope into the gradient; clipped at both ends."""
    lo0 = jnp.broadcast_to(geom.tip_alpha, jnp.shape(target))
    hi0 = jnp.broadcast_to(top, jnp.shape(target))
    target_s = jax.lax.stop_gradient(target)

    def bisect(_, bounds):
        lo, hi = bounds
        mid = 0.5 * (lo + hi)
        tip_side = before(value(mid), target_s)
        return jnp.where(tip_side, mid, lo), jnp.where(tip_side, hi, mid)

    lo, hi = jax.lax.fori_loop(0, iterations, bisect, (lo0, hi0))
    a = 0.5 * (lo + hi)
    d = slope(a)
    safe = jnp.where(jnp.abs(d) > 0, d, 1.0)
    a = a - (value(a) - target) / safe
    return jnp.clip(a, lo0, hi0)


def _solve_limit(geom: ToothGeometry, hq, top, iterations: int = 48):
    """α_q ∈ [α_tip, top] with h(α_q) = h_q (h increases monotonically there, top ≤ α_widest)."""
    slope = lambda a: -geom.base_radius * (geom.alpha2 - a) * jnp.sin(a)  # dh/dα
    return _solve_profile(geom, geom.half_thickness, hq, slope, top, jnp.less, iterations)



def _tada(s):
    """Tada's edge-crack geometry factors of a strip (pure bending F_M, tension F_N, and the shear F_V = 1.122 g:
    the small-crack mode II factor with the same finite-width factor g), crack depth ratio s = a/W."""
    x = 0.5 * math.pi * s
    g = jnp.sqrt(jnp.tan(x) / x) / jnp.cos(x)
    fm = g * (0.923 + 0.199 * (1.0 - jnp.sin(x)) ** 4)
    fn = g * (0.752 + 2.02 * s + 0.37 * (1.0 - jnp.sin(x)) ** 3)
    return fm, fn, TADA_SHEAR * g


def edge_crack_integrals(s, n: int = 24):
    """∫₀¹ t F_i(st) F_j(st) dt for (M,M), (M,N), (N,N) and the mode II (V,V), F_V = 1.122 g
    (Gauss-Legendre; s in [0, 1))."""
    x, w = np.polynomial.legendre.leggauss(n)
    t = jnp.asarray(0.5 * (x + 1.0))
    w = jnp.asarray(0.5 * w)
    s = jnp.asarray(s)
    safe = jnp.where(s > 0.0, s, 0.5)[..., None]
    fm, fn, fv = _tada(safe * t)
    return ((w * t * fm * fm).sum(-1), (w * t * fm * fn).sum(-1), (w * t * fn * fn).sum(-1),
            (w * t * fv * fv).sum(-1))


def partial_root_segment(alpha1, alpha2, base_radius, root_radius, top):
    """root_segment_compliance over the part of the root segment below the distance ``top`` from the gear centre.

    The segment starts where the healthy one does, x₀ = r_f (:func:`~jgear.tooth._tooth.root_segment_start`; not
    r_f cos α₃: the strip below the root circle is Sainsot's foundation, docs/faults.md), so a zone of zero height is
    empty and the whole segment is the healthy one."""
    inside = root_radius < base_radius
    ratio = jnp.where(inside, root_radius / base_radius, 1.0)
    c1 = jnp.cos(alpha1)
    xa = root_segment_start(alpha2, ratio)
    xb = jnp.clip(top / base_radius, xa, jnp.cos(alpha2))
    length = xb - xa
    bend = ((1.0 - c1 * xa) ** 3 - (1.0 - c1 * xb) ** 3) / (2.0 * c1 * jnp.sin(alpha2) ** 3)
    shear = 1.2 * c1**2 * length / jnp.sin(alpha2)
    axial = jnp.sin(alpha1) ** 2 * length / (2.0 * jnp.sin(alpha2))
    zero = jnp.zeros_like(bend)
    return tuple(jnp.where(inside, v, zero) for v in (bend, shear, axial))


CRACK_MODELS = ("root", "section")
DEFAULT_CRACK_MODEL = "root"  # the model that follows the FE (docs/faults.md); "section" is Tian's textbook model
CRACK_ZONE_FACTOR = 0.0  # κ: height of a thinned zone (q sin α_c units) of the "root" model; 0 in the calibrated model
# The "root" model's fitted constants (docs/faults.md, "The root crack model"): Tada's LEFM of the mouth section as it
# stands (β = 1, strip width = the section's own 2 y_m); λ, μ place the cracked section's pivot on the lever arm, η
# weighs the mode II (shear) term. Fitted by least squares on log(ΔC_jgear/ΔC_FE) of the project's FE (23/84 pinion
# and gear, 45-tooth pinion; q₀ = 0.5…2 mm, 7 positions); 45/60 gear and 30/60 (m = 3 mm) held out.
CRACK_ROOT_FACTOR = 1.0  # β
CRACK_ARM_FACTOR = -0.886  # λ (per q₀ cos α_c)
CRACK_PIVOT_FACTOR = 0.857  # μ (per y_m)
CRACK_SHEAR_FACTOR = 1.833  # η
TADA_SHEAR = 1.122  # mode II edge-crack factor at s → 0 (Tada), scaled by the finite-width factor g(s)

def _solve_height(geom: ToothGeometry, u, top, iterations: int = 48):
    """α ∈ [α_tip, top] with height(α) = u (the height decreases monotonically in α there)."""
    slope = lambda a: -geom.base_radius * (geom.alpha2 - a) * jnp.cos(a)  # du/dα
    return _solve_profile(geom, geom.height, u, slope, top, jnp.greater, iterations)


MAX_CRACK_ANGLE_DEG = 75.0  # the largest crack angle the section model is used for (see RootCrack.check)

class RootCrack(AbstractToothFault):
    """A root crack on one tooth.

    Args:
        member: "pinion" or "gear" (static).
        tooth: tooth index (static; see design.md: tooth k is at the pitch point k pitches after t = 0).
        depth: q₀, m (largest depth across the face).
        angle: α_c, rad, between the crack and the tooth centre line (default 45°).
        crack_width: L_c, m, extent across the face from the front face (None: the whole face).
        front_exponent: p of the depth profile across the face (0: uniform, 0.5: parabolic front).
        start_height: height u_s (m) above the root circle where the crack starts on the flank (0: at the root).
            Only sections above the start lie in the stress-free zone; h_c is the widest section at or above it.
    """

    member: str = eqx.field(static=True)
    tooth: int | None = eqx.field(static=True)
    depth: Float[Array, ""]
    angle: Float[Array, ""]
    crack_width: Float[Array, ""] | None
    front_exponent: Float[Array, ""]
    start_height: Float[Array, ""]
    model: str = eqx.field(static=True)

    def __init__(
        self, member, tooth, depth, angle=math.radians(45.0), crack_width=None, front_exponent=0.0, start_height=0.0,
        model=None,
    ):
        model = DEFAULT_CRACK_MODEL if model is None else model
        if model not in CRACK_MODELS:
            raise CaseError(f"fault.model: must be one of {CRACK_MODELS}, got {model!r}")
        self.model = model
        self.member = member
        self.tooth = None if tooth is None else int(tooth)
        self.depth = jnp.asarray(depth, dtype=float)
        self.angle = jnp.asarray(angle, dtype=float)
        self.crack_width = None if crack_width is None else jnp.asarray(crack_width, dtype=float)
        self.front_exponent = jnp.asarray(front_exponent, dtype=float)
        self.start_height = jnp.asarray(start_height, dtype=float)

    def severities(self):
        s = {"depth": self.depth, "front_exponent": self.front_exponent, "start_height": self.start_height}
        if self.crack_width is not None:
            s["crack_width"] = self.crack_width
        return s

    def at_root(self, geom: ToothGeometry):
        """Whether the crack starts at the root (below the involute: the root segment is cracked too). A crack from the
        root circle is one also where the involute meets the root circle (r_f ≥ r_b, whose root-end height is 0 only
        to round-off)."""
        return self.start_height <= jnp.maximum(geom.height(geom.root_end), 0.0)

    def start_alpha(self, geom: ToothGeometry) -> Float[Array, ""]:
        """α of the crack start (the root end of the involute for a root crack)."""
        at_root = self.at_root(geom)
        # a root crack never evaluates the inverse at the base circle (0/0 there would poison the gradients)
        safe = jnp.where(at_root, geom.height(0.5 * (geom.tip_alpha + geom.widest_alpha)), self.start_height)
        return jnp.where(at_root, geom.root_end, jnp.minimum(geom.alpha_at_height(safe), geom.root_end))

    def reference_alpha(self, geom: ToothGeometry) -> Float[Array, ""]:
        return jnp.minimum(self.start_alpha(geom), geom.widest_alpha)

    def reference_thickness(self, geom: ToothGeometry) -> Float[Array, ""]:
        """h_c: half thickness of the widest section at or above the crack start, m."""
        return geom.half_thickness(self.reference_alpha(geom))

    def mouth(self, geom: ToothGeometry) -> tuple[Float[Array, ""], Float[Array, ""]]:
        """(height above the root circle, half thickness) of the crack's mouth, m: the fillet's 30° tangent point
        for a root crack, the flank point at ``start_height`` otherwise."""
        at_root = self.at_root(geom)
        return (jnp.where(at_root, geom.mouth_height, self.start_height),
                jnp.where(at_root, geom.mouth_half_width, geom.half_thickness(self.start_alpha(geom))))

    def max_depth(self, geom: ToothGeometry) -> Float[Array, ""]:
        """Depth at which the crack reaches the far flank, 2 h_c / sin α_c (m); the "root" model also stops where
        it crosses its own mouth section (2 y_m / sin α_c) if that is narrower."""
        half = self.reference_thickness(geom)
        if self.model == "root":
            half = jnp.minimum(half, self.mouth(geom)[1])
        return 2.0 * half / jnp.sin(self.angle)

    def check(self, geom: ToothGeometry) -> None:
        super().check(geom)
        if concrete(self.angle):
            a = float(np.degrees(np.asarray(self.angle)))
            # The straight-crack section model describes a crack that runs from the loaded fillet into the tooth
            # and toward the root, as measured crack paths do (about 20-70 deg from the centre line). Near 90 deg
            # the crack would run along the root circle, across the foundation, which the section model cannot see.
            if not 0.0 < a <= MAX_CRACK_ANGLE_DEG:
                raise CaseError(f"fault.angle_deg: the crack angle must lie in (0, {MAX_CRACK_ANGLE_DEG:g}] degrees "
                                f"from the tooth centre line (the straight-crack model's range), got {a:g}")
        if concrete(self.start_height, geom):
            tip = float(geom.active_heights[1])
            if float(self.start_height) >= tip:
                raise CaseError(f"fault.start_height: must lie in [0, {tip:.4g}) m (below the tip), "
                                f"got {float(self.start_height):g}")
        if concrete(self.depth, self.angle, self.start_height, geom):
            q, qmax = float(np.max(np.asarray(self.depth))), float(self.max_depth(geom))
            bound = "2 min(h_c, y_m)" if self.model == "root" else "2 h_c"  # y_m: the mouth's half thickness
            if q >= qmax:
                raise CaseError(
                    f"fault.depth: a crack of {q:.4g} m at {float(np.degrees(self.angle)):g} deg crosses the whole "
                    f"{self.member} tooth; depth must be < {bound} / sin(angle) = {qmax:.4g} m"
                )
        if self.crack_width is not None and concrete(self.crack_width, geom):
            w, b = float(np.asarray(self.crack_width)), float(geom.face_width)
            if not 0.0 < w <= b * (1 + 1e-12):
                raise CaseError(f"fault.crack_width: must lie in (0, face width {b:g} m], got {w:g}")

    def slice_depth(self, geom: ToothGeometry, z_mid: Float[ArrayLike, " S"]) -> Float[Array, " S"]:
        """q at the slice centres z (m)."""
        width = geom.face_width if self.crack_width is None else self.crack_width
        frac = 1.0 - jnp.asarray(z_mid) / width
        inside = frac > 0.0
        shape = jnp.where(inside, jnp.where(inside, frac, 1.0) ** self.front_exponent, 0.0)
        return self.depth * shape

    def compliance_change(self, geom, alpha1, z_lo, z_hi, n_nodes, contact_zone=False):
        if self.model == "section":
            return self.section_change(geom, alpha1, z_lo, z_hi, n_nodes, contact_zone=contact_zone)
        root = self.root_change(geom, alpha1, z_lo, z_hi)
        if CRACK_ZONE_FACTOR == 0.0:  # the calibrated model: no thinned zone, the section part is exactly zero
            zero = jnp.zeros_like(root)
            return (root, zero, zero, zero) + ((zero,) if contact_zone else ())
        out = self.section_change(geom, alpha1, z_lo, z_hi, n_nodes, zone=True, contact_zone=contact_zone)
        return (out[0] + root,) + tuple(out[1:])

    def zone_height(self, q):
        """Height (m, above the root circle) of the top of the stress-free zone of the "root" model, κ q sin α_c."""
        return CRACK_ZONE_FACTOR * q * jnp.sin(self.angle)

    def root_change(self, geom, alpha1, z_lo, z_hi):
        """Cracked-root compliance (m/N) of the "root" model: the energy release of an edge-cracked strip, the
        mouth section (width W = 2 y_m) under the load line's moment, axial and shear force (Tada's factors)."""
        width = z_hi - z_lo
        q = self.slice_depth(geom, 0.5 * (z_lo + z_hi))
        h_m, y_m = self.mouth(geom)
        w_strip = 2.0 * y_m
        s = q * jnp.sin(self.angle) / w_strip
        a1 = jnp.asarray(alpha1)
        uf = load_line_distance(a1, geom.alpha2, geom.base_radius, geom.root_radius)
        # lever of the load line about the cracked section's pivot: from the mouth (u_f − h_m), moved by μ y_m and
        # λ q₀ cos α_c (fitted, see the constants)
        arm = uf - h_m + CRACK_PIVOT_FACTOR * y_m + CRACK_ARM_FACTOR * q * jnp.cos(self.angle)
        sig_m = 6.0 * jnp.cos(a1) * arm / w_strip**2
        sig_n = -jnp.sin(a1) / w_strip
        tau = jnp.cos(a1) / w_strip
        mm, mn, nn, vv = edge_crack_integrals(s)
        # ΔC = (2/(E B)) π a² ∫₀¹ t [(σ_M F_M + σ_N F_N)² + η (τ F_V)²] dt (per unit width stresses σ·B), a = s W
        a = s * w_strip
        c = 2.0 * math.pi * a**2 / (geom.young * width)
        out = c * (CRACK_ROOT_FACTOR * (sig_m**2 * mm + 2.0 * sig_m * sig_n * mn + sig_n**2 * nn)
                   + CRACK_SHEAR_FACTOR * tau**2 * vv)
        return jnp.where(q > 0.0, out, 0.0)

    def section_change(self, geom, alpha1, z_lo, z_hi, n_nodes, zone=False, contact_zone=False):
        """The section part (Tian's stress-free zone above the limit line; ``zone``: cut at :meth:`zone_height`);
        ``contact_zone``: also the change of the contact-zone strip (:meth:`AbstractToothFault.compliance_change`)."""
        width = z_hi - z_lo  # (S,)
        q = self.slice_depth(geom, 0.5 * (z_lo + z_hi))
        hc = self.reference_thickness(geom)
        hq = hc - q * jnp.sin(self.angle)
        beyond = hq < 0.0  # past the centre line

        def thickness(h, hq, beyond):
            return h + jnp.where(beyond, h * hq / hc, jnp.minimum(h, hq))

        def section(alpha, h):
            t = thickness(h, hq[:, None], beyond[:, None])
            return t * width[:, None], t**3 * width[:, None] / 12.0

        start = self.start_alpha(geom)
        limit = _solve_limit(geom, jnp.maximum(hq, 0.0), self.reference_alpha(geom))
        alpha_q = jnp.where(beyond, geom.tip_alpha, limit)
        alpha_q = jnp.where(q > 0.0, alpha_q, start)  # zero depth: an empty interval
        lo = jnp.maximum(-alpha1, alpha_q)
        if zone:
            uz = self.zone_height(q)
            u_lo = geom.height(start) + 1e-7  # the involute's root end (+0.1 µm: α_at_height is singular at r_b)
            u_hi = geom.height(geom.tip_alpha)
            usafe = jnp.clip(uz, u_lo, u_hi)
            alpha_z = jnp.where(uz <= u_lo, start, _solve_height(geom, usafe, start))
            lo = jnp.maximum(lo, alpha_z)
        hi = jnp.maximum(lo, start)
        out = section_change(lo, hi, alpha1, geom.alpha2, geom.base_radius, geom.young, geom.poisson, width[:, None],
                             section, n_nodes, contact_zone=contact_zone)
        bend, shear, axial = out[:3]
        # the constant-thickness segment between root and base circle (r_f < r_b): t₁ = h₁ + ligament(h₁);
        # root_segment_compliance gives E·L-normalised energies (shear without its 1 + ν factor)
        h1 = geom.base_radius * jnp.sin(geom.alpha2)
        ratio = jnp.where(self.at_root(geom), 2.0 * h1 / thickness(h1, hq, beyond), 1.0)
        if zone:
            seg = partial_root_segment(alpha1, geom.alpha2, geom.base_radius, geom.root_radius,
                                       geom.root_radius + self.zone_height(q))
        else:
            seg = root_segment_compliance(alpha1, geom.alpha2, geom.base_radius, geom.root_radius)
        ew = geom.young * width
        bend = bend + seg[0] * (ratio**3 - 1.0) / ew
        shear = shear + (1.0 + geom.poisson) * seg[1] * (ratio - 1.0) / ew
        axial = axial + seg[2] * (ratio - 1.0) / ew
        keep = q > 0.0
        zero = jnp.zeros_like(bend)
        strip = tuple(jnp.where(keep, out[3], zero) for _ in range(contact_zone))  # the segment lies below C
        return tuple(jnp.where(keep, v, zero) for v in (bend, shear, axial)) + (zero,) + strip

    def edges(self, geom: ToothGeometry) -> Float[Array, " E"]:
        """The contact height where the contact point enters the reduced section (a kink of the pair stiffness)."""
        hc = self.reference_thickness(geom)
        hq = hc - self.depth * jnp.sin(self.angle)
        a = _solve_limit(geom, jnp.maximum(hq, 0.0), self.reference_alpha(geom))
        return jnp.stack([geom.height(a), geom.height(self.start_alpha(geom))])

