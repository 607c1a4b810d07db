"""Continuation in lift for the Navier-Stokes backend: a converged solution at one lift as the
initial guess at another (issue 11 item 6, speed and the smallest lifts).

Two reed-valve sections that differ only in the lift ``h`` have the same polygon except that
every vertex above the seat plane (reed face, reed top, the top of the outlet box) is shifted
by the change of lift. The map ``F`` from the new section onto the old one

    z' = z                    (z <= 0: port, recess)
    z' = z h_old / h_new      (0 < z <= h_new: the gap and the jet beside it)
    z' = z + h_old - h_new    (z > h_new: beside and above the reed)

is a piecewise-linear bijection. The old velocity is carried over by the contravariant Piola
transform of that map, ``u_x = (dz'/dz) u_x' , u_z = u_z'`` (the flux through the gap is kept
and a divergence-free field stays divergence free), the pressure by value; both are sampled at
the new mesh's degrees of freedom, then the new Dirichlet data are imposed. The guess is only a
starting point of Newton's method at the target Reynolds number: the converged state satisfies
the same discrete equations and tolerance as a cold solve (``docs/cfd.md``, "Warm start").
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np


def section_at_lift(section, lift_m: float):
    """The same flow section at another lift: every vertex above the seat plane (z > 0, all of
    them at or above the reed face) moves by the change of lift."""
    v = np.array(section.vertices_m, dtype=float)
    up = v[:, 1] > 0.0
    v[up, 1] += float(lift_m) - float(section.lift_m)
    return replace(section, vertices_m=v, lift_m=float(lift_m))


def _map_to_old(x, h_new, h_old):
    """Points (2, n) of the new section mapped into the old one and dz'/dz there."""
    z = x[1]
    gap = (z > 0.0) & (z <= h_new)
    above = z > h_new
    z_old = np.where(gap, z * (h_old / h_new), np.where(above, z + (h_old - h_new), z))
    stretch = np.where(gap, h_old / h_new, 1.0)
    return np.vstack([x[0], z_old]), stretch


def _locate(basis, x):
    """Element and reference coordinates of points ``x`` (2, n) in ``basis``'s mesh: of the
    nearest elements (by centroid), the one the point is most inside; a point outside every
    element (round-off on the boundary) is projected onto the nearest one's closure."""
    from scipy.spatial import cKDTree

    mesh, mapping = basis.mesh, basis.mapping
    k = min(10, mesh.t.shape[1])
    tree = cKDTree(np.mean(mesh.p[:, mesh.t], axis=1).T)
    candidates = tree.query(x.T, k)[1].reshape(x.shape[1], k)
    best = np.full(x.shape[1], -np.inf)
    cells = candidates[:, 0].copy()
    ref = np.zeros((2, x.shape[1]))
    for j in range(k):
        X = mapping.invF(x[:, :, None], tind=candidates[:, j])[:, :, 0]
        score = np.minimum(np.minimum(X[0], X[1]), 1.0 - X[0] - X[1])
        better = score > best
        best[better], cells[better], ref[:, better] = score[better], candidates[better, j], \
            X[:, better]
    lam = np.clip(np.vstack([1.0 - ref[0] - ref[1], ref[0], ref[1]]), 0.0, None)
    lam /= lam.sum(axis=0)
    return cells, lam[1:]


def _probe(basis, x):
    """Sparse matrix (n, N) evaluating a scalar field of ``basis`` at points ``x`` (2, n)."""
    from scipy.sparse import coo_matrix

    cells, ref = _locate(basis, x)
    pts = ref[:, :, None]
    phis = np.array([basis.elem.gbasis(basis.mapping, pts, k, tind=cells)[0]
                     for k in range(basis.Nbfun)]).reshape(basis.Nbfun, -1)
    rows = np.tile(np.arange(x.shape[1]), basis.Nbfun)
    cols = basis.element_dofs[:, cells].ravel()
    return coo_matrix((phis.ravel(), (rows, cols)), shape=(x.shape[1], basis.N)).tocsr()


def transfer(old, h_old: float, h_new: float, basis_u, basis_p) -> np.ndarray:
    """Initial state (velocity then pressure DOFs of ``basis_u`` / ``basis_p``) at the lift
    ``h_new`` from the converged :class:`~cfd.navier_stokes_solver.FlowSolution` ``old`` at
    ``h_old`` (lifts non-dimensional, in port diameters)."""
    from skfem import ElementTriP2

    scalar_old = old.basis_u.with_element(ElementTriP2())
    scalar_new = basis_u.with_element(ElementTriP2())
    xu, stretch = _map_to_old(scalar_new.doflocs, h_new, h_old)
    probe = _probe(scalar_old, xu)
    u = np.empty(basis_u.N)
    u[0::2] = stretch * (probe @ old.velocity[0::2])
    u[1::2] = probe @ old.velocity[1::2]
    xp, _ = _map_to_old(basis_p.doflocs, h_new, h_old)
    p = _probe(old.basis_p, xp) @ old.pressure
    return np.concatenate([u, p])
