"""Helical refinements of the sliced mesh stiffness (after *Mesh Stiffness and Dynamics of
Pitted Helical Gears*, the pitted-helical-gear paper, docs/references.md): load-dependent Hertz contact, the
multi-tooth fillet-foundation correction C_f*, and the transverse/normal direction of the stiffness.

**Load-dependent Hertz stiffness** (the paper's): k_h = E^0.9 L^0.8 F^0.1 / 1.275 for a contact line of
length L carrying F. Units: Pa^0.9 m^0.8 N^0.1 = N^0.9 m^-1.8 m^0.8 N^0.1 = N/m, so the formula is dimensionally
consistent in SI and 1.275 is a pure number (E in Pa, L in m, F in N give N/m). It is the secant F/δ of a
Palmgren-type line-contact law δ = 1.275 F^0.9 / (E^0.9 L^0.8); the source (usually credited to Wang & Howard /
Ma et al. 2015) is not verified. For steel (E = 206 GPa) it gives an approach
about 0.55 of Palmgren's roller formula δ = 3.84e-5 Q^0.9 / l^0.8 (mm, N; quoted from memory of Harris). Against
the load-independent k_h = π E L / (4 (1 − ν²)) it is much softer at gear loads: for the paper's 34/52 pair at 100 N·m
(F ≈ 3.0 kN on a 12 mm face) k_h = 7.5e8 vs 2.07e9 N/m (0.36×; equal only at F ≈ 75 MN), so the
load-dependent mesh stiffness is ~12 % below the constant-Hertz one (docs/helical.md).

**Slicing.** The law is not additive over slices: cutting one line contact of length L into m pieces of L/m,
each carrying F/m, gives Σ k = m^0.1 E^0.9 L^0.8 F^0.1 / 1.275, so the paper's per-slice use with Δw (k_h of a
slice from its own width and load) makes the mesh stiffness grow as m^0.1 with the number of slices (+35 % at
m = 20, +48 % at m = 50) and never converge. jgear applies the law to the contact line of each tooth pair (length
L_P = Σ_s Δl_s) and shares it among its slices by their load intensity, δ = 1.275 q^0.9 L_P^0.1 / E^0.9 with
q = F_s / Δl_s, i.e. k_h,s = E^0.9 Δl_s^0.9 F_s^0.1 / (1.275 L_P^0.1); for uniform load this sums to the paper's
k_h of the whole line for any m, and for a spur gear (one slice) it is the paper's formula.

For a helical slice of width Δw the contact line is Δl = Δw / cos β_b long and carries the normal force
F_n = F_t / cos β_b; its normal stiffness k_h,n converts to the transverse (line-of-action) stiffness
k_h,t = k_h,n cos²β_b. The paper writes Δw and F_i; both readings coincide for a spur gear.

**Multi-tooth foundation coupling** (the paper's k_f' = k_f / C_f*). When several pairs are loaded, each tooth's
base also moves under its neighbours' loads. With a coupling fraction λ (the deflection of tooth P's base under a
unit load on another tooth, relative to its own foundation compliance c_f,P), slice s of pair P deflects by
δ = c_s F_s + λ c_f,P (F − F_P), c_f,P = c_f,s Δw / b the whole-tooth foundation compliance. This is exactly
the paper's form with C_f* = 1 + λ (F − F_P) / F_P = 1 + λ (1/lsr_P − 1) (≥ 1: the single-tooth fit *over*estimates
the foundation stiffness in multi-tooth contact, and C_f* = 1 in single contact). The system is linear and solved
in closed form: with S_P = Σ_s 1/c_s, G_P = Σ_s g_s/c_s, g_s = λ c_f,s Δw / b,

    K = Σ_P S_P / (1 − G_P)  /  (1 + Σ_P G_P / (1 − G_P)),

and K = S for one pair. The paper gives no value of λ and the source (Xie et al. 2018) is unverified, so λ = 0
(no coupling) is the default.

**Direction.** A slice is a transverse spur slice loaded by the transverse force component: its stiffness K' is
the transverse one (force and deflection along the transverse line of action; torsional stiffness r_b1² K'). The
normal force F_n = F_t / cos β_b and the normal approach δ_n = δ_t cos β_b give the normal stiffness
K_n = K' / cos²β_b. The paper's "axial-force correction" K = K' cos²β_b is the conversion of a *normal* stiffness to
the transverse direction; applied to the transverse slice stiffness it counts the obliquity twice (−6 % at
β = 15°). jgear returns K' (``direction="transverse"``, the spur convention) or K' / cos²β_b
(``direction="normal"``, for models that write the mesh force along the flank normal, F_n = K_n δ_n).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

HERTZ_CONSTANT = 1.275


def load_dependent_hertz_stiffness(
    young: Float[ArrayLike, ""], length: Float[ArrayLike, "..."], load: Float[ArrayLike, "..."]
) -> Float[Array, "..."]:
    """k_h = E^0.9 L^0.8 F^0.1 / 1.275 (N/m) for E (Pa), contact length L (m) and load F (N)."""
    return jnp.asarray(young) ** 0.9 * jnp.asarray(length) ** 0.8 * jnp.asarray(load) ** 0.1 / HERTZ_CONSTANT


def _coupled(inv, found, coupling, n_slices):
    """Per-slice effective stiffness (..., P, S) of slices of compliance 1/inv with foundation coupling λ."""
    if coupling == 0.0:
        return inv
    g = coupling * found / n_slices
    S = inv.sum(-1, keepdims=True)
    G = (g * inv).sum(-1, keepdims=True)
    K = (S / (1.0 - G)).sum(-2, keepdims=True) / (1.0 + (G / (1.0 - G)).sum(-2, keepdims=True))
    share = (S - K * G) / (1.0 - G)  # F_P / δ
    return inv * (1.0 - g * (K - share))


def slice_stiffness(
    rest: Float[Array, "... P S"],
    found: Float[Array, "... P S"],
    hertz_ref: Float[ArrayLike, ""],
    width: Float[ArrayLike, ""],
    left: Float[Array, "... P S"],
    touching: Float[Array, "... P S"],
    *,
    hertz: str,
    coupling: float,
    n_slices: int,
    load=None,
    young=None,
    base_helix_angle=None,
    iterations: int = 12,
) -> Float[Array, "... P S"]:
    """Effective stiffness (N/m) of every slice of every candidate pair, zero where not touching.

    Args:
        rest: tooth compliance of both members, foundation included (m/N).
        found: foundation part of ``rest`` (m/N).
        hertz_ref: load-independent Hertz compliance of a whole slice of ``width`` (m/N).
        width: slice width Δw (m); ``left``: contact width the pits leave (m).
        touching: slice in contact with contact width left.
        hertz: ``"constant"`` or ``"load"``; coupling: λ ∈ [0, 1) (static); load: transverse force F_t (N).

    With ``hertz="load"`` the slice loads F_s = F_t k_s / Σ k (the load-sharing ratio) and the Hertz stiffness are
    solved by fixed-point iteration inside jit (``iterations`` steps, unrolled for autodiff; k_h ∝ F^0.1 makes the
    map a contraction with factor ≲ 0.1, so 12 steps reach machine precision).
    """
    safe_left = jnp.where(touching, left, width)
    if hertz == "constant":
        inv = jnp.where(touching, 1.0 / (rest + hertz_ref * width / safe_left), 0.0)
        return _coupled(inv, found, coupling, n_slices)

    cb = jnp.cos(base_helix_angle)
    count = jnp.maximum(touching.sum((-1, -2), keepdims=True), 1)
    tiny = 1e-12 * load

    seg = jnp.where(touching, safe_left / cb, 0.0)  # contact-line length of each slice
    line = jnp.maximum(seg.sum(-1, keepdims=True), 1e-30)  # of each pair

    def stiff(F):
        # k_h,s = E^0.9 Δl^0.9 F_s^0.1 / (1.275 L^0.1): the paper's law for the pair's line L, shared by its slices
        kh = cb**2 * load_dependent_hertz_stiffness(young, line, jnp.maximum(F, tiny) / cb) * (seg / line) ** 0.9
        kh = jnp.where(touching, kh, 1.0)
        inv = jnp.where(touching, 1.0 / (rest + 1.0 / kh), 0.0)
        return _coupled(inv, found, coupling, n_slices)

    def step(F, _):
        k = stiff(F)
        total = k.sum((-1, -2), keepdims=True)
        return load * k / jnp.where(total > 0.0, total, 1.0), None

    F0 = jnp.where(touching, load / count, 0.0)
    F, _ = jax.lax.scan(step, F0, None, length=iterations)
    return stiff(F)
