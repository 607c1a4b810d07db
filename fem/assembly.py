"""Assembly of the Kirchhoff plate stiffness and consistent mass with scikit-fem.

The mesh is scaled by a length ``L`` (its largest extent) before assembly, so that derivative
dofs of the Argyris element are O(1) and the matrices are well conditioned. On the scaled
mesh (unit bending stiffness and unit mass per area):

``K'_ij = int (1 - nu) u_i,ab u_j,ab + nu Lap(u_i) Lap(u_j) dA'``, ``M'_ij = int u_i u_j dA'``,

and physically ``K = D K' / L^2``, ``M = rho h L^2 M'`` with ``D = E h^3 / (12 (1 - nu^2))``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix

from fem.errors import FEMError
from fem.locate import locate


def scaled_mesh(points_m: np.ndarray, triangles: np.ndarray, length_scale_m: float):
    """A linear scikit-fem triangle mesh with coordinates divided by ``length_scale_m``."""
    from skfem import MeshTri

    p = np.ascontiguousarray(np.asarray(points_m, dtype=float)[:, :2].T / length_scale_m)
    t = np.ascontiguousarray(np.asarray(triangles)[:, :3].T)
    return MeshTri(p, t)


@dataclass(frozen=True, eq=False)
class PlateSystem:
    """Assembled scaled matrices and the data needed to post-process a plate solution."""

    mesh: object  # skfem MeshTri, scaled
    element: object  # fem.basis.FastMorley / FastArgyris instance
    dofs: object  # skfem Dofs: nodal_dofs, facet_dofs, element_dofs, N
    stiffness: csr_matrix  # K'
    mass: csr_matrix  # M'
    port_load: np.ndarray  # int_port v dA'
    areas: np.ndarray  # triangle areas (scaled)
    port_area: float  # scaled

    @property
    def N(self) -> int:
        return int(self.dofs.N)

    def unit_field(self) -> np.ndarray:
        """Dof vector of the field w = 1 (value dofs 1, derivative dofs 0)."""
        ones = np.zeros(self.N)
        ones[self.dofs.nodal_dofs[0]] = 1.0
        return ones


def _scatter(element_dofs: np.ndarray, local: np.ndarray, n: int) -> csr_matrix:
    """Global sparse matrix from element matrices ``local`` (e, nb, nb)."""
    rows = np.broadcast_to(element_dofs.T[:, :, None], local.shape)
    cols = np.broadcast_to(element_dofs.T[:, None, :], local.shape)
    return coo_matrix((local.ravel(), (rows.ravel(), cols.ravel())), shape=(n, n)).tocsr()


def assemble_plate(ms, element, poisson_ratio: float, port_elements: np.ndarray,
                   intorder: int) -> PlateSystem:
    """Stiffness, consistent mass and port load on the scaled mesh ``ms``.

    Quadrature: degree ``intorder`` (exact for the mass matrix; the stiffness integrand has
    lower degree and uses the rule of degree ``intorder - 4``).
    """
    from skfem.assembly import Dofs
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTri

    dofs = Dofs(ms, element)
    areas = triangle_areas(ms.p, ms.t)
    nu = poisson_ratio
    Xk, Wk = get_quadrature(RefTri, max(intorder - 4, 0))
    _, _, hess = element.evaluate(ms, Xk)
    B = np.stack([hess[0, 0], hess[1, 1], hess[0, 1]])  # (3, nb, e, q)
    Dmat = np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, 2.0 * (1.0 - nu)]])
    DB = np.einsum("ab,bieq->aieq", Dmat, B)
    wk = (2.0 * areas)[:, None] * Wk[None, :]  # dx = detJ w
    Bt = np.transpose(B * wk, (2, 1, 0, 3)).reshape(B.shape[2], B.shape[1], -1)  # (e, nb, 3q)
    DBt = np.transpose(DB, (2, 0, 3, 1)).reshape(B.shape[2], -1, B.shape[1])  # (e, 3q, nb)
    K = _scatter(dofs.element_dofs, np.matmul(Bt, DBt), dofs.N)
    Xm, Wm = get_quadrature(RefTri, intorder)
    value, _, _ = element.evaluate(ms, Xm)  # (nb, e, q)
    wm = (2.0 * areas)[:, None] * Wm[None, :]
    Vt = np.transpose(value, (1, 0, 2))  # (e, nb, q)
    M = _scatter(dofs.element_dofs, np.matmul(Vt * wm[:, None, :], np.transpose(Vt, (0, 2, 1))),
                 dofs.N)
    local = (value[:, port_elements] * wm[port_elements]).sum(axis=2)  # (nb, ep)
    g = np.bincount(dofs.element_dofs[:, port_elements].ravel(), local.ravel(), dofs.N)
    return PlateSystem(ms, element, dofs, K, M, g, areas, float(areas[port_elements].sum()))


def facets_from_edges(mesh, edges: np.ndarray, what: str = "clamp edge") -> np.ndarray:
    """Facet indices of ``mesh`` matching node pairs ``edges`` (K, 2); raises on a miss."""
    edges = np.sort(np.asarray(edges, dtype=np.int64)[:, :2], axis=1)
    facets = np.sort(mesh.facets.T.astype(np.int64), axis=1)
    nv = mesh.p.shape[1]
    keys = facets[:, 0] * nv + facets[:, 1]
    order = np.argsort(keys)
    want = edges[:, 0] * nv + edges[:, 1]
    pos = np.searchsorted(keys[order], want)
    pos = np.minimum(pos, len(keys) - 1)
    ok = keys[order][pos] == want
    if not ok.all():
        bad = edges[np.flatnonzero(~ok)[0]]
        raise FEMError(f"{what} ({bad[0]}, {bad[1]}) is not an edge of the mesh")
    return order[pos]


def locate_or_raise(mesh, xs: np.ndarray, what: str, x_m: np.ndarray | None = None):
    """Containing triangles of scaled points ``xs`` (2, n); FEMError naming ``what`` if outside."""
    cells = locate(mesh.p, mesh.t, xs)
    if (cells < 0).any():
        j = int(np.flatnonzero(cells < 0)[0])
        shown = (xs if x_m is None else x_m)[:, j]
        raise FEMError(f"{what} ({shown[0]:.6g}, {shown[1]:.6g}) m is outside the reed mesh")
    return cells


def triangle_areas(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    a, b, c = p[:, t[0]], p[:, t[1]], p[:, t[2]]
    return 0.5 * np.abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
