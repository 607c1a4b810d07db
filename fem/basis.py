"""Vectorised, well-conditioned global bases for the Morley and Argyris elements.

scikit-fem's ``ElementGlobal`` builds each basis function from monomials in *global*
coordinates, one Python-level term at a time. That is slow (thousands of array operations
per basis) and, for the quintic Argyris element, ill-conditioned on small triangles. These
subclasses keep scikit-fem's dof definitions and numbering but use monomials in element-local
scaled coordinates ``xi = (x - c_e) / h_e`` (centroid ``c_e``, size ``h_e``), evaluated for
all basis functions at once. Normal-derivative dofs use the normal of the edge direction from
its higher to its lower global vertex number, which is the same on both sides of an edge.
"""

from __future__ import annotations

import numpy as np
from skfem import ElementTriArgyris, ElementTriMorley
from skfem.element.discrete_field import DiscreteField

_EDGES = ((0, 1), (1, 2), (0, 2))  # scikit-fem's facet order of a triangle


def _exponents(degree: int) -> np.ndarray:
    return np.array([(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)])


def _monomials(xi, eta, exps):
    """Value, first and second derivatives of monomials xi^i eta^j: dict of (..., N) arrays."""
    i, j = exps[:, 0], exps[:, 1]
    p = int(exps.max())
    xp = np.ones((p + 1,) + xi.shape)
    ep = np.ones((p + 1,) + eta.shape)
    for k in range(1, p + 1):
        xp[k] = xp[k - 1] * xi
        ep[k] = ep[k - 1] * eta
    xp = np.moveaxis(xp, 0, -1)
    ep = np.moveaxis(ep, 0, -1)

    def px(d):
        return xp[..., np.maximum(i - d, 0)] * _falling(i, d)

    def py(d):
        return ep[..., np.maximum(j - d, 0)] * _falling(j, d)

    x0, x1, x2 = px(0), px(1), px(2)
    y0, y1, y2 = py(0), py(1), py(2)
    return {(): x0 * y0, (0,): x1 * y0, (1,): x0 * y1,
            (0, 0): x2 * y0, (0, 1): x1 * y1, (1, 1): x0 * y2}


def _falling(n, d):
    """n (n-1) ... (n-d+1), zero where d > n."""
    out = np.ones_like(n, dtype=float)
    for k in range(d):
        out = out * (n - k)
    return np.where(n >= d, out, 0.0)


class _FastGlobal:
    """Mixin: vectorised ``gbasis`` on local scaled monomials."""

    degree: int

    def _local_frame(self, mesh):
        v = mesh.p[:, mesh.t]  # (2, 3, nt)
        c = v.mean(axis=1)
        e = np.stack([v[:, b] - v[:, a] for a, b in _EDGES])  # (3, 2, nt)
        h = np.sqrt((e**2).sum(axis=1)).max(axis=0)
        return c, h

    def _normals(self, mesh):
        n = []
        for a, b in _EDGES:
            ia, ib = mesh.t[a], mesh.t[b]
            lo, hi = np.minimum(ia, ib), np.maximum(ia, ib)
            d = mesh.p[:, lo] - mesh.p[:, hi]
            n.append(np.array([d[1], -d[0]]) / np.hypot(*d))
        return np.array(n)  # (3 edges, 2, nt)

    def _coefficients(self, mesh):
        if getattr(self, "_cmesh", None) is not mesh:
            c, h = self._local_frame(mesh)
            exps = _exponents(self.degree)
            V = self._dof_matrix(mesh, c, h, exps)  # (nt, ndof, N)
            self._C = np.linalg.inv(V)  # (nt, N, ndof): monomial coefficients of each basis
            self._frame, self._exps, self._cmesh = (c, h), exps, mesh
            self._cache_key = None
        return self._C

    def _dof_matrix(self, mesh, c, h, exps):
        verts = mesh.p[:, mesh.t]  # (2, 3, nt)
        xi = (verts - c[:, None, :]) / h
        m = _monomials(xi[0].T, xi[1].T, exps)  # (nt, 3, N)
        mid = 0.5 * np.stack([verts[:, a] + verts[:, b] for a, b in _EDGES], axis=1)
        xm = (mid - c[:, None, :]) / h
        mm = _monomials(xm[0].T, xm[1].T, exps)  # (nt, 3, N)
        nrm = self._normals(mesh)  # (3, 2, nt)
        hh = h[:, None, None]
        dn = (nrm[:, 0].T[..., None] * mm[(0,)] + nrm[:, 1].T[..., None] * mm[(1,)]) / hh
        return self._assemble_dofs(m, dn, hh)

    def evaluate(self, mesh, X, tind=None):
        """All basis functions at reference points: value (nb, e, q), grad (2, nb, e, q) and
        hess (2, 2, nb, e, q). ``X`` is (2, q) (same points in every element) or (2, e, q)."""
        C = self._coefficients(mesh)
        tind = np.arange(mesh.t.shape[1]) if tind is None else np.asarray(tind)
        v = mesh.p[:, mesh.t[:, tind]]  # (2, 3, e)
        if X.ndim == 2:
            X = np.broadcast_to(X[:, None, :], (2, tind.size, X.shape[1]))
        x = (v[:, 0, :, None] + (v[:, 1] - v[:, 0])[:, :, None] * X[0]
             + (v[:, 2] - v[:, 0])[:, :, None] * X[1])  # (2, e, q)
        c, h = self._frame
        hh = h[tind][:, None]
        xi = (x - c[:, tind][:, :, None]) / hh
        m = _monomials(xi[0], xi[1], self._exps)  # (e, q, N)
        Ce = C[tind]
        ev = {k: np.moveaxis(np.matmul(val, Ce), 2, 0) for k, val in m.items()}
        grad = np.array([ev[(0,)], ev[(1,)]]) / hh
        hess = np.array([[ev[(0, 0)], ev[(0, 1)]], [ev[(0, 1)], ev[(1, 1)]]]) / hh**2
        return ev[()], grad, hess

    def gbasis(self, mapping, X, i, tind=None):
        """scikit-fem interface (one basis function); all are computed once per point set."""
        mesh = mapping.mesh
        self._coefficients(mesh)
        key = (X.shape, X.tobytes(), None if tind is None else np.asarray(tind).tobytes())
        if self._cache_key != key:
            self._values = self.evaluate(mesh, X, tind)
            self._cache_key = key
        val, grad, hess = self._values
        return (DiscreteField(value=val[i], grad=grad[:, i], hess=hess[:, :, i]),)


class FastArgyris(_FastGlobal, ElementTriArgyris):
    """Argyris (quintic, C1) with the dof layout of ``skfem.ElementTriArgyris``."""

    degree = 5

    def _assemble_dofs(self, m, dn, hh):
        nt, _, N = m[()].shape
        V = np.empty((nt, 21, N))
        for k in range(3):
            V[:, 6 * k + 0] = m[()][:, k]
            V[:, 6 * k + 1] = m[(0,)][:, k] / hh[:, 0]
            V[:, 6 * k + 2] = m[(1,)][:, k] / hh[:, 0]
            V[:, 6 * k + 3] = m[(0, 0)][:, k] / hh[:, 0] ** 2
            V[:, 6 * k + 4] = m[(0, 1)][:, k] / hh[:, 0] ** 2
            V[:, 6 * k + 5] = m[(1, 1)][:, k] / hh[:, 0] ** 2
        V[:, 18:21] = dn
        return V


class FastMorley(_FastGlobal, ElementTriMorley):
    """Morley (quadratic, nonconforming) with the dof layout of ``skfem.ElementTriMorley``."""

    degree = 2

    def _assemble_dofs(self, m, dn, hh):
        return np.concatenate([m[()], dn], axis=1)
