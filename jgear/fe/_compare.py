"""jgear's potential-energy tooth against the FE, position by position (the tables of docs/faults.md)."""

from __future__ import annotations

import math

import numpy as np

from ..geometry import GearPair
from ._body import CrackSpec
from ._compliance import fe_tooth_compliance


def compare(pair: GearPair, member: int, depths=(0.0, 0.5, 1.0, 1.5, 2.0), angle_deg: float = 45.0,
            n_positions: int = 7, plane: str = "stress") -> dict:
    """FE and jgear tooth compliance (m/N) of ``member`` at ``n_positions`` from SAP to tip, healthy (depth 0) and
    with a crack of each depth (mm) at ``angle_deg``: the FE's mouth at the fillet's 30° tangent point, jgear's
    :class:`~jgear.faults.RootCrack` with the case default. Returns {"radius": m, "fe": {q: array}, "jgear": {...},
    "seconds": {q: s}}."""
    from ..faults import RootCrack
    from ..stiffness import MeshStiffness, single_tooth_compliance

    out = {"fe": {}, "jgear": {}, "seconds": {}, "dofs": {}}
    for q in depths:
        faults = () if q == 0 else (RootCrack(("pinion", "gear")[member], 0, q * 1e-3, math.radians(angle_deg)),)
        cols = single_tooth_compliance(MeshStiffness(pair, faults=faults), member, 0, n_positions)
        a1 = np.radians(np.asarray(cols["load_angle_deg"]))
        fe = fe_tooth_compliance(pair, member, a1, crack=None if q == 0 else CrackSpec(q, angle_deg), plane=plane)
        out["radius"] = np.asarray(cols["load_radius"])
        out["jgear"][q] = np.asarray(cols["tooth_compliance"])
        out["fe"][q] = fe.compliance
        out["seconds"][q] = fe.seconds
        out["dofs"][q] = fe.n_dofs
    return out


def markdown(result: dict, title: str) -> str:
    """A table: per position, FE and jgear compliance (1e-9 m/N) healthy, then per depth the FE and jgear increase
    over healthy and jgear's error against the FE."""
    depths = sorted(result["fe"])
    head = ["r (mm)", "FE healthy", "jgear healthy", "err"]
    for q in depths[1:]:
        head += [f"FE {q:g} mm", f"jgear {q:g} mm", "err"]
    lines = [f"**{title}** (compliance in 1e-9 m/N; increase over healthy; err = jgear/FE − 1)", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    fe0, jg0 = result["fe"][0.0], result["jgear"][0.0]
    for i, r in enumerate(result["radius"]):
        row = [f"{r * 1e3:.3f}", f"{fe0[i] * 1e9:.4f}", f"{jg0[i] * 1e9:.4f}", f"{jg0[i] / fe0[i] - 1:+.1%}"]
        for q in depths[1:]:
            fe, jg = result["fe"][q][i], result["jgear"][q][i]
            row += [f"{fe / fe0[i] - 1:+.1%}", f"{jg / jg0[i] - 1:+.1%}", f"{jg / fe - 1:+.1%}"]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)
