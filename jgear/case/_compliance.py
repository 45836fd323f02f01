"""A case's single-tooth compliance table (``jgear compliance``): one member, one tooth, the case's faults."""

from __future__ import annotations

import numpy as np

from ..errors import CaseError
from ._assemble import build_mesh

MIN_POSITIONS = 50  # design.md: at least 50 load positions from the start of active profile to the tip


def compliance_table(case, member: str, tooth: int | None = None, n_positions: int = 64) -> dict[str, np.ndarray]:
    """The columns of :func:`jgear.stiffness.single_tooth_compliance` for ``member`` ("pinion"/"gear") tooth ``tooth``
    (default: the tooth of the member's first tooth fault in the case, else 0), as NumPy arrays."""
    from ..faults import AbstractToothFault, member_index
    from ..stiffness import single_tooth_compliance

    m = member_index(member, "--member")
    if isinstance(n_positions, bool) or not isinstance(n_positions, int) or n_positions < MIN_POSITIONS:
        raise CaseError(f"--positions: must be an integer >= {MIN_POSITIONS}, got {n_positions!r}")
    mesh, _ = build_mesh(case)
    z = case.pair.teeth[m]
    if tooth is None:
        on = [f.tooth for f in mesh.faults if isinstance(f, AbstractToothFault) and f.member_index == m
              and f.tooth is not None]
        tooth = on[0] if on else 0
    if isinstance(tooth, bool) or not isinstance(tooth, (int, np.integer)) or not 0 <= int(tooth) < z:
        raise CaseError(f"--tooth: must be an integer in [0, {z - 1}] for the {member}, got {tooth!r}")
    cols = single_tooth_compliance(mesh, m, int(tooth), n_positions)
    return {k: np.asarray(v) for k, v in cols.items()}
