"""Single-tooth compliance by finite elements: the reference jgear's potential-energy tooth is checked against.

For each contact angle α₁ the force F (whole face width) acts at the involute contact point along the line of
action, n = −(sin α₁, cos α₁) in the tooth frame; the compliance is the displacement along n of the point where the
load line crosses the tooth centre line, divided by F (m/N). That point lies away from the contact, so the result
is the tooth's bending + shear + axial + gear-body (foundation) compliance without the Hertz term — the quantity
jgear's ``tooth_compliance`` column is (design.md, "Single-tooth compliance"). Bore fixed, whole gear meshed.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..geometry import GearPair
from ._body import CrackSpec, build_body
from ._solve import ElasticModel


@dataclasses.dataclass(frozen=True)
class FEResult:
    """Compliance (m/N, along the line of action, whole face width) at each load position."""

    alpha1: np.ndarray  # contact angles, rad
    load_radius: np.ndarray  # m
    compliance: np.ndarray  # m/N
    n_nodes: int
    n_triangles: int
    n_dofs: int
    seconds: float


def fe_tooth_compliance(
    pair: GearPair,
    member: int | str = 0,
    alpha1=None,
    *,
    n_positions: int = 9,
    crack: CrackSpec | None = None,
    plane: str = "stress",
    refinement: float = 1.0,
) -> FEResult:
    """FE single-tooth compliance of ``member`` (0/"pinion" or 1/"gear") of ``pair``.

    Args:
        alpha1: contact angles α₁ (rad); default ``n_positions`` positions evenly in roll angle from the start of
            active profile to the tip.
        crack: a straight root crack on the loaded fillet (:class:`CrackSpec`, mm and degrees), or None.
        plane: "stress" (thin gear) or "strain" (wide gear).
        refinement: mesh size factor (1 default; 0.5 halves every element size).
    """
    t0 = time.perf_counter()
    if isinstance(member, str):
        member = ("pinion", "gear").index(member)
    from ._geometry import ToothShape

    shape = ToothShape.of(pair, member)
    a1 = shape.active_alpha1(n_positions) if alpha1 is None else np.atleast_1d(np.asarray(alpha1, dtype=float))
    body = build_body(pair, member, a1, crack, refinement)
    model = ElasticModel.build(
        body.points, body.triangles, body.bore_nodes, shape.young, shape.poisson, shape.face_width, plane
    )
    n = shape.load_direction(a1)
    u = model.solve(body.load_nodes, n)  # F = 1 N
    d = np.array([model.nodal_displacement(u[i], body.cross_nodes[i]) @ n[i] for i in range(len(a1))])
    radius = np.hypot(*shape.contact_point(a1).T) * 1e-3
    return FEResult(a1, radius, d * 1e-3, len(body.points), len(body.triangles), model.n_dofs, time.perf_counter() - t0)
