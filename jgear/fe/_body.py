"""The meshed gear body of one member: every tooth, the bore, the load and measuring points, an optional crack.

The loaded tooth (tooth 0, on the +X axis) and its flank are resolved finely, its neighbours moderately, the rest
coarsely (their flexibility hardly reaches the loaded tooth, but they close the body, so there is no sector cut to
choose). The bore circle is the fixed boundary. The contact points are mesh vertices on the flank, the points where
the load lines cross the centre line are interior vertices, the crack is a segment opened into a slit.
Sizes scale with the module and with ``refinement`` (1 the default, smaller finer).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..geometry import GearPair
from ._geometry import (
    ToothShape,
    fillet_point_at_tangent,
    flank,
    flank_point_at_radius,
    insert_on_polyline,
    rotate,
)
from ._mesh import Crack, Feature, open_crack, size_field, triangulate


@dataclasses.dataclass(frozen=True)
class CrackSpec:
    """A straight root crack on the loaded fillet: ``depth`` (mm) along a line at ``angle_deg`` from the tooth centre
    line, running inward and toward the root from the mouth (on the loaded flank at ``mouth_radius`` mm, or where the
    fillet tangent makes ``mouth_tangent_deg`` with the centre line)."""

    depth: float
    angle_deg: float = 45.0
    mouth_radius: float | None = None
    mouth_tangent_deg: float = 30.0


@dataclasses.dataclass
class Body:
    points: np.ndarray  # (N, 2) mm
    triangles: np.ndarray  # (M, 3)
    bore_nodes: np.ndarray
    load_nodes: np.ndarray  # one per load position
    cross_nodes: np.ndarray
    crack: Crack | None
    shape: ToothShape


def crack_segment(pair: GearPair, member: int, spec: CrackSpec, pts: np.ndarray | None = None) -> Crack:
    """Mouth and tip (mm, tooth frame) of the crack ``spec`` on the +Y flank."""
    if spec.mouth_radius is None:
        mouth = fillet_point_at_tangent(pair, member, spec.mouth_tangent_deg)
    else:
        mouth = flank_point_at_radius(flank(pair, member, 400, 400) if pts is None else pts, spec.mouth_radius)
    g = math.radians(spec.angle_deg)
    return Crack(mouth=mouth, tip=mouth + spec.depth * np.array([-math.cos(g), -math.sin(g)]))


def _arc(radius, a0, a1, step):
    n = max(int(math.ceil(abs(a1 - a0) * radius / step)), 1)
    a = np.linspace(a0, a1, n + 1)[1:-1]
    return radius * np.stack([np.cos(a), np.sin(a)], -1)


def _crosses(outline: np.ndarray, mouth: int, seg: Crack) -> bool:
    """Whether the crack segment cuts an outline edge other than the two at its mouth (it would sever the tooth)."""
    a, b = outline, np.roll(outline, -1, axis=0)
    keep = np.ones(len(a), bool)
    keep[[mouth, mouth - 1]] = False
    a, b = a[keep], b[keep]
    p, r = seg.mouth, seg.tip - seg.mouth
    e = b - a
    den = r[0] * e[:, 1] - r[1] * e[:, 0]
    ok = np.abs(den) > 1e-300
    w = a - p
    t = np.where(ok, (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / np.where(ok, den, 1.0), -1.0)
    u = np.where(ok, (w[:, 0] * r[1] - w[:, 1] * r[0]) / np.where(ok, den, 1.0), -1.0)
    return bool(np.any(ok & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)))


def build_body(
    pair: GearPair, member: int, alpha1: np.ndarray, crack: CrackSpec | None = None, refinement: float = 1.0
) -> Body:
    """Mesh of ``member`` loaded at the contact angles ``alpha1`` (one load case each), with ``crack``."""
    s = ToothShape.of(pair, member)
    m, r = s.module, float(refinement)
    alpha1 = np.atleast_1d(np.asarray(alpha1, dtype=float))
    z = s.teeth
    pitch = 2.0 * math.pi / z

    loads = s.contact_point(alpha1)
    cross = s.crossing_point(alpha1)
    fine = flank(pair, member, 120, 160)
    seg = None
    extra = [loads]
    if crack is not None:
        seg = crack_segment(pair, member, crack, fine)
        extra.append(seg.mouth[None])
    loaded_flank, where = insert_on_polyline(fine, np.concatenate(extra), tol=0.02 * m * r)
    other_flank = fine
    mid = flank(pair, member, 12, 16)
    coarse = flank(pair, member, 5, 6)

    h_tooth = 0.06 * m * r
    features = [Feature(np.array([x, 0.0]), h_tooth, 0.3)
                for x in np.linspace(s.root_radius - 0.5 * m, s.tip_radius, 12)]
    features += [Feature(p, 0.004 * m * r, 0.15) for p in loads]
    features += [Feature(p, 0.02 * m * r, 0.2) for p in cross]
    if seg is not None:
        features += [Feature(seg.tip, 0.002 * m * r, 0.12), Feature(seg.mouth, 0.01 * m * r, 0.15)]
        features += [Feature(p, 0.02 * m * r, 0.2) for p in np.linspace(seg.mouth, seg.tip, 6)]
    h_max = min(1.5 * m, 0.3 * (s.root_radius - s.bore_radius)) * r

    # outline, counter-clockwise: per tooth the −Y flank root→tip, the tip arc, the +Y flank tip→root, the root arc
    rings, load_idx = [], None
    count = 0
    for k in range(z):
        near = min(k, z - k)
        plus = loaded_flank if k == 0 else (mid if near == 1 else coarse)
        minus = other_flank if k == 0 else (mid if near == 1 else coarse)
        minus = minus * np.array([1.0, -1.0])
        # arcs: chords of at most 0.05 m near the loaded tooth, 0.2 m elsewhere (sagitta < 3e-4 m on the root circle
        # of a 20-tooth gear), so the boundary hardly depends on ``refinement``
        step_tip = min(h_tooth, 0.05 * m) if near <= 1 else 0.2 * m
        b_tip = math.atan2(plus[-1, 1], plus[-1, 0])
        tip = _arc(s.tip_radius, -math.atan2(-minus[-1, 1], minus[-1, 0]), b_tip, step_tip)
        a_root = math.atan2(plus[0, 1], plus[0, 0])
        step_root = min(h_tooth, 0.05 * m) if near == 0 or k == z - 1 else (0.1 * m if near <= 1 else 0.2 * m)
        root = _arc(s.root_radius, a_root, pitch + math.atan2(minus[0, 1], minus[0, 0]), step_root)
        tooth = np.concatenate([minus, tip, plus[::-1], root])
        if k == 0:
            load_idx = count + len(minus) + len(tip) + (len(plus) - 1 - where)
        rings.append(rotate(tooth, k * pitch))
        count += len(tooth)
    outer = np.concatenate(rings)
    if seg is not None:
        from matplotlib.path import Path

        if (not Path(outer).contains_point(seg.tip) or np.hypot(*seg.tip) <= s.bore_radius
                or _crosses(outer, load_idx[-1], seg)):
            raise ValueError(f"crack: a {crack.depth:g} mm crack at {crack.angle_deg:g} deg leaves the gear body")
    h_bore = float(size_field(np.array([[s.bore_radius, 0.0]]), features, h_max)[0])
    n_bore = max(int(math.ceil(2 * math.pi * s.bore_radius / h_bore)), 360)  # the fixed circle, sagitta < 4e-5 r
    a = np.linspace(0.0, 2 * math.pi, n_bore, endpoint=False)
    bore = s.bore_radius * np.stack([np.cos(a), np.sin(a)], -1)

    vertices = [outer, bore, cross]
    segments = [
        np.stack([np.arange(len(outer)), np.roll(np.arange(len(outer)), -1)], -1),
        len(outer) + np.stack([np.arange(n_bore), np.roll(np.arange(n_bore), -1)], -1),
    ]
    n0 = len(outer) + n_bore
    cross_idx = n0 + np.arange(len(cross))
    if seg is not None:
        mouth_idx = load_idx[-1]
        vertices.append(seg.tip[None])
        segments.append(np.array([[mouth_idx, n0 + len(cross)]]))
        load_idx = load_idx[:-1]
    v = np.concatenate(vertices)
    p, t = triangulate(v, np.concatenate(segments), np.zeros((1, 2)), features, h_max)
    # input vertices keep their indices in Triangle's output
    if not np.allclose(p[: len(v)], v):
        raise RuntimeError("the mesher renumbered the input vertices")
    if seg is not None:
        p, t = open_crack(p, t, seg, tol=1e-9 * s.tip_radius)
    rad = np.hypot(p[:, 0], p[:, 1])
    bore_nodes = np.flatnonzero(np.abs(rad - s.bore_radius) < 1e-9 * s.bore_radius)
    return Body(p, t, bore_nodes, load_idx, cross_idx, seg, s)
