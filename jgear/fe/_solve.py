"""Linear elastic plane problem on quadratic triangles (scikit-fem), fixed boundary, point loads at nodes.

Units: mm, N, MPa. ``thickness`` multiplies the stiffness (a plate of that width); plane stress uses
λ* = 2λμ/(λ + 2μ) in place of λ, plane strain the three-dimensional λ.
"""

from __future__ import annotations

import dataclasses

import numpy as np


def lame(young: float, poisson: float, plane: str) -> tuple[float, float]:
    lam = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson))
    mu = young / (2.0 * (1.0 + poisson))
    if plane == "stress":
        return 2.0 * lam * mu / (lam + 2.0 * mu), mu
    if plane == "strain":
        return lam, mu
    raise ValueError(f"plane: must be 'stress' or 'strain', got {plane!r}")


@dataclasses.dataclass
class ElasticModel:
    """An assembled and factorised plane model; :meth:`solve` takes nodal point loads."""

    mesh: object
    basis: object
    free: np.ndarray
    fixed: np.ndarray
    stiffness: object
    lu: object
    n_dofs: int

    @classmethod
    def build(cls, points, triangles, fixed_nodes, young, poisson, thickness, plane="stress"):
        """``fixed_nodes``: vertex indices whose both displacements are zero; a P2 edge node is fixed when both
        vertices of its edge are."""
        from scipy.sparse.linalg import splu
        from skfem import Basis, ElementTriP2, ElementVector, MeshTri, asm
        from skfem.models.elasticity import linear_elasticity

        mesh = MeshTri(np.ascontiguousarray(points.T, dtype=float), np.ascontiguousarray(triangles.T, dtype=np.int64))
        basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=4)
        lam, mu = lame(young, poisson, plane)
        K = asm(linear_elasticity(lam, mu), basis) * thickness
        fixed = np.zeros(mesh.p.shape[1], bool)
        fixed[np.asarray(fixed_nodes)] = True
        facets = np.flatnonzero(fixed[mesh.facets[0]] & fixed[mesh.facets[1]])
        fixed_dofs = np.unique(np.concatenate([basis.nodal_dofs[:, fixed].ravel(),
                                               basis.facet_dofs[:, facets].ravel()]))
        free = np.setdiff1d(np.arange(basis.N), fixed_dofs)
        K = K.tocsr()
        lu = splu(K[free][:, free].tocsc())
        return cls(mesh, basis, free, fixed_dofs, K, lu, basis.N)

    def solve_rhs(self, rhs: np.ndarray, prescribed: np.ndarray | None = None) -> np.ndarray:
        """Displacements (n_dofs, k) for the load vectors ``rhs`` (n_dofs, k); ``prescribed`` (n_dofs,) gives the
        values on the fixed DOFs (zero when omitted)."""
        rhs = np.asarray(rhs, dtype=float).reshape(self.n_dofs, -1)
        u = np.zeros_like(rhs)
        b = rhs[self.free]
        if prescribed is not None:
            u[self.fixed] = np.asarray(prescribed)[self.fixed, None]
            b = b - self.stiffness[self.free][:, self.fixed] @ u[self.fixed]
        u[self.free] = self.lu.solve(b)
        return u

    def solve(self, nodes, forces) -> np.ndarray:
        """Displacements (N, n_dofs) for the load cases: case i is the force ``forces[i]`` (2,) at vertex
        ``nodes[i]``."""
        nodes = np.atleast_1d(nodes)
        forces = np.atleast_2d(forces)
        rhs = np.zeros((self.n_dofs, len(nodes)))
        for i, (n, f) in enumerate(zip(nodes, forces)):
            rhs[self.basis.nodal_dofs[:, n], i] = f
        return self.solve_rhs(rhs).T

    def nodal_displacement(self, u: np.ndarray, node: int) -> np.ndarray:
        """(u_x, u_y) of vertex ``node`` in the solution ``u``."""
        return u[..., self.basis.nodal_dofs[:, node]]
