"""Geometry of the finite-element gear body: outline of every tooth, load points, crack mouth (plain NumPy, mm).

Frame of the loaded tooth (tooth 0): X along its centre line from the gear centre, Y across it, the loaded flank on
the +Y side (the other teeth are copies rotated by 2πk/z). The flank is jgear's generated profile
(:func:`jgear.geometry.tooth_profile`: trochoidal root fillet and involute), so the FE and the potential-energy tooth
share one geometry. Everything here is in mm (the FE works in mm, N, MPa).

Load at contact angle α₁ (jgear's convention): the contact point of the involute is
P = r_b [cos α₁ + (α₁+α₂) sin α₁, (α₁+α₂) cos α₁ − sin α₁], the force F n with n = −(sin α₁, cos α₁) is along the
line of action (normal to the flank, tangent to the base circle), and the load line crosses the centre line at
C = (P_X − P_Y tan α₁, 0), the point whose displacement along n defines the tooth compliance (no Hertz term).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..geometry import GearPair, tooth_profile

MM = 1e3


@dataclasses.dataclass(frozen=True)
class ToothShape:
    """Scalar geometry of one member (mm, rad)."""

    teeth: int
    module: float
    base_radius: float
    root_radius: float
    tip_radius: float
    bore_radius: float
    alpha2: float
    young: float  # MPa
    poisson: float
    face_width: float  # mm
    sap_radius: float

    @classmethod
    def of(cls, pair: GearPair, member: int) -> "ToothShape":
        f = lambda v: float(np.asarray(v))
        return cls(
            teeth=pair.teeth[member],
            module=f(pair.module) * MM,
            base_radius=f(pair.base_radius[member]) * MM,
            root_radius=f(pair.root_radius[member]) * MM,
            tip_radius=f(pair.tip_radius[member]) * MM,
            bore_radius=f(pair.bore_radius[member]) * MM,
            alpha2=f(pair.half_tooth_angle_base[member]),
            young=f(pair.young) * 1e-6,
            poisson=f(pair.poisson),
            face_width=f(pair.face_width) * MM,
            sap_radius=f(pair.active_profile_start_radius[member]) * MM,
        )

    def contact_point(self, alpha1):
        a1 = np.asarray(alpha1, dtype=float)
        t = a1 + self.alpha2
        rb = self.base_radius
        return np.stack([rb * (np.cos(a1) + t * np.sin(a1)), rb * (t * np.cos(a1) - np.sin(a1))], -1)

    def load_direction(self, alpha1):
        a1 = np.asarray(alpha1, dtype=float)
        return -np.stack([np.sin(a1), np.cos(a1)], -1)

    def crossing_point(self, alpha1):
        p = self.contact_point(alpha1)
        x = p[..., 0] - p[..., 1] * np.tan(np.asarray(alpha1, dtype=float))
        return np.stack([x, np.zeros_like(x)], -1)

    def alpha1_at_radius(self, radius):
        """Contact angle α₁ of the involute point at ``radius`` (mm): tan φ − α₂."""
        return np.sqrt((np.asarray(radius, dtype=float) / self.base_radius) ** 2 - 1.0) - self.alpha2

    def active_alpha1(self, n: int):
        """α₁ at ``n`` radii from the start of active profile to the tip (evenly spaced in roll angle)."""
        lo, hi = (math.sqrt((r / self.base_radius) ** 2 - 1.0) for r in (self.sap_radius, self.tip_radius))
        return np.linspace(lo, hi, n) - self.alpha2


def flank(pair: GearPair, member: int, n_fillet: int, n_involute: int) -> np.ndarray:
    """(n, 2) points of the +Y flank in the tooth frame, root circle to tip (mm)."""
    x, y = tooth_profile(pair, member, n_fillet, n_involute)
    pts = np.stack([np.asarray(x), np.asarray(y)], -1) * MM
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
    return pts[keep]


def fillet_point_at_tangent(pair: GearPair, member: int, angle_deg: float = 30.0) -> np.ndarray:
    """Point of the +Y root fillet whose tangent makes ``angle_deg`` with the tooth centre line (ISO 6336's 30°
    critical section), mm: :func:`jgear.geometry.fillet_point_at_tangent`, the mouth jgear's crack model uses."""
    from ..geometry import fillet_point_at_tangent as point

    return np.array([float(v) for v in point(pair, member, angle_deg)]) * MM


def flank_point_at_radius(pts: np.ndarray, radius: float) -> np.ndarray:
    """Point of the flank polyline ``pts`` at ``radius`` (mm), linear between vertices."""
    r = np.hypot(pts[:, 0], pts[:, 1])
    if not r[0] <= radius <= r[-1]:
        raise ValueError(f"radius {radius:g} mm lies outside the flank ({r[0]:g} … {r[-1]:g} mm)")
    i = int(np.clip(np.searchsorted(r, radius), 1, len(r) - 1))
    w = (radius - r[i - 1]) / (r[i] - r[i - 1])
    return pts[i - 1] + w * (pts[i] - pts[i - 1])


def insert_on_polyline(pts: np.ndarray, extra: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Insert points lying on the polyline ``pts`` (ordered by arc length); vertices closer than ``tol`` to an inserted
    point are dropped. Returns the new polyline and the indices of the inserted points in it."""
    seg = np.diff(pts, axis=0)
    s_cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(seg, axis=1))])
    s_extra = []
    for q in extra:
        d = q - pts[:-1]
        t = np.clip((d * seg).sum(1) / (seg * seg).sum(1), 0.0, 1.0)
        dist = np.linalg.norm(d - t[:, None] * seg, axis=1)
        j = int(np.argmin(dist))
        s_extra.append(s_cum[j] + t[j] * np.linalg.norm(seg[j]))
    s_extra = np.asarray(s_extra)
    keep = np.ones(len(pts), bool)
    for s in s_extra:
        keep &= np.abs(s_cum - s) > tol
    # the ends (root and tip points) are kept unless an inserted point replaces them
    keep[0] = keep[0] or not np.any(np.abs(s_extra - s_cum[0]) <= tol)
    keep[-1] = keep[-1] or not np.any(np.abs(s_extra - s_cum[-1]) <= tol)
    s_all = np.concatenate([s_cum[keep], s_extra])
    p_all = np.concatenate([pts[keep], extra])
    order = np.argsort(s_all, kind="stable")
    p_all = p_all[order]
    where = np.empty(len(order), int)
    where[order] = np.arange(len(order))
    return p_all, where[keep.sum():]


def rotate(pts: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return pts @ np.array([[c, s], [-s, c]])
