"""Triangle meshes of the gear body (Shewchuk's Triangle through the ``triangle`` package), graded by a size field,
with a straight crack opened as a slit (its nodes duplicated, tip excepted). All lengths in mm."""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class Feature:
    """A point where the mesh is refined: size ``size`` there, growing by ``grade`` per unit distance."""

    point: np.ndarray
    size: float
    grade: float = 0.25


@dataclasses.dataclass
class Crack:
    """A straight crack from ``mouth`` (on the boundary) to ``tip`` (inside), mm."""

    mouth: np.ndarray
    tip: np.ndarray


def size_field(points: np.ndarray, features: list[Feature], h_max: float) -> np.ndarray:
    h = np.full(len(points), float(h_max))
    for f in features:
        d = np.linalg.norm(points - f.point, axis=1)
        h = np.minimum(h, f.size + f.grade * d)
    return h


def polygon_segments(start: int, n: int, closed: bool = True) -> np.ndarray:
    i = np.arange(start, start + n)
    j = np.roll(i, -1) if closed else i[1:]
    return np.stack([i[: len(j)], j], -1)


def triangulate(
    vertices: np.ndarray,
    segments: np.ndarray,
    holes: np.ndarray,
    features: list[Feature],
    h_max: float,
    min_angle: float = 28.0,
    max_rounds: int = 12,
):
    """Quality triangulation of the PSLG refined until every triangle is below the area of the size field at its
    centroid (equilateral of side h). Returns (points (N, 2), triangles (M, 3), counter-clockwise)."""
    import triangle

    area = lambda h: np.sqrt(3.0) / 4.0 * h**2
    geo = {"vertices": vertices, "segments": segments}
    if len(holes):
        geo["holes"] = holes
    out = triangle.triangulate(geo, f"pq{min_angle}a{area(h_max):.12g}")
    for _ in range(max_rounds):
        p, t = out["vertices"], out["triangles"]
        target = area(size_field(p[t].mean(1), features, h_max))
        a = _areas(p, t)
        if np.all(a <= 1.05 * target):
            break
        geo = {
            "vertices": p,
            "triangles": t,
            "segments": out["segments"],
            "triangle_max_area": target[:, None],
        }
        if len(holes):
            geo["holes"] = holes
        out = triangle.triangulate(geo, f"rpq{min_angle}a")
    p, t = out["vertices"], out["triangles"].copy()
    neg = _areas(p, t, signed=True) < 0
    t[neg] = t[neg][:, ::-1]
    return p, t


def _areas(p, t, signed=False):
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    s = 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    return s if signed else np.abs(s)


def open_crack(p: np.ndarray, t: np.ndarray, crack: Crack, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Duplicate the nodes on the crack (mouth included, tip excluded) for the triangles on one side of it, so that
    its two faces are free and separate. Returns the new (points, triangles)."""
    d = crack.tip - crack.mouth
    length = float(np.linalg.norm(d))
    u = d / length
    rel = p - crack.mouth
    along = rel @ u
    off = rel[:, 0] * u[1] - rel[:, 1] * u[0]
    on = (np.abs(off) < tol) & (along > -tol) & (along < length - tol)
    idx = np.flatnonzero(on)
    if len(idx) < 2:
        raise RuntimeError("the crack is not resolved by the mesh (fewer than two nodes on it)")
    cen = p[t].mean(1) - crack.mouth
    side = (cen[:, 0] * u[1] - cen[:, 1] * u[0]) > 0.0
    new = np.full(len(p), -1)
    new[idx] = len(p) + np.arange(len(idx))
    t = t.copy()
    sel = side[:, None] & on[t]
    t[sel] = new[t[sel]]
    return np.concatenate([p, p[idx]]), t
