"""Point location on a triangle mesh and point-evaluation operators of a plate basis."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix

#: barycentric tolerance: a point this far outside a triangle (in barycentric units) still counts
#: as inside, so points on edges and vertices are found despite round-off
BARYCENTRIC_TOL = 1e-9

_CANDIDATES = 8


def barycentric(p: np.ndarray, t: np.ndarray, cells: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (3, n) of points ``x`` (2, n) in triangles ``cells`` (n,)."""
    a, b, c = (p[:, t[k, cells]] for k in range(3))
    e1, e2, r = b - a, c - a, x - a
    det = e1[0] * e2[1] - e1[1] * e2[0]
    l1 = (r[0] * e2[1] - r[1] * e2[0]) / det
    l2 = (e1[0] * r[1] - e1[1] * r[0]) / det
    return np.array([1.0 - l1 - l2, l1, l2])


def locate(p: np.ndarray, t: np.ndarray, x: np.ndarray, *, tree=None) -> np.ndarray:
    """Index of a triangle containing each point of ``x`` (2, n); -1 where none does.

    ``p`` (2, nv) and ``t`` (3, nt) as in scikit-fem. A k-d tree of the centroids gives a few
    candidates; points not found among them are checked against every triangle.
    """
    from scipy.spatial import cKDTree

    x = np.atleast_2d(np.asarray(x, dtype=float))
    nt = t.shape[1]
    if tree is None:
        tree = cKDTree(p[:, t].mean(axis=1).T)
    k = min(_CANDIDATES, nt)
    cand = tree.query(x.T, k)[1].reshape(x.shape[1], k)
    found = np.full(x.shape[1], -1)
    best = np.full(x.shape[1], -np.inf)
    for j in range(k):
        lam = barycentric(p, t, cand[:, j], x).min(axis=0)
        better = lam > best
        best[better] = lam[better]
        found[better] = cand[better, j]
    missing = np.flatnonzero(best < -BARYCENTRIC_TOL)
    for i in missing:
        lam = barycentric(p, t, np.arange(nt), np.repeat(x[:, [i]], nt, axis=1)).min(axis=0)
        j = int(np.argmax(lam))
        best[i], found[i] = lam[j], j
    found[best < -BARYCENTRIC_TOL] = -1
    return found


def point_operators(element, mesh, dofs, x: np.ndarray, cells: np.ndarray):
    """Sparse matrices giving value, w_xx, w_yy, w_xy of a field at points ``x`` (2, n).

    ``cells`` are the containing triangles (from :func:`locate`, none -1); ``element`` is a
    :mod:`fem.basis` element, ``dofs`` its scikit-fem ``Dofs`` on ``mesh``.
    """
    lam = barycentric(mesh.p, mesh.t, cells, x)
    X = lam[1:, :, None]  # reference coordinates, (2, n, 1)
    value, _, hess = element.evaluate(mesh, X, cells)
    n, nb = x.shape[1], value.shape[0]
    rows = np.tile(np.arange(n), nb)
    cols = dofs.element_dofs[:, cells].ravel()
    shape = (n, dofs.N)
    return tuple(
        coo_matrix((f[:, :, 0].ravel(), (rows, cols)), shape=shape).tocsr()
        for f in (value, hess[0, 0], hess[1, 1], hess[0, 1])
    )
