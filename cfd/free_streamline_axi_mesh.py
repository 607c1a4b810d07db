"""Trial domains of the axisymmetric free-streamline solver: polygon, mesh and mesh morphing.

One concept: the trial domain of :mod:`cfd.free_streamline_axi` (walls, trial free
streamlines, jet cut, inlet) as a tagged polygon, meshed once by gmsh
(:func:`cfd.navier_stokes_mesh.mesh_polygon`) and then *morphed* onto each new position of
the free streamlines: same connectivity, boundary nodes moved with the polygon edges they lie
on, interior nodes following by a Laplace solve of the displacement on the first mesh
(factorised once). A trial domain is remeshed only when a triangle would lose nine tenths of
its area (or invert). Free and fixed P2 dofs and the Dirichlet lifting of the unit flow
depend only on the connectivity, so they are computed once per mesh too.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cfd.errors import FlowConvergenceError


def trial_polygon(problem, lines: dict):
    """The trial domain's polygon: vertices (CCW), edge tags, separation-corner vertex ids and
    whether the natural walk (side A, free lines, side B) had to be reversed."""
    wall_a = np.asarray(problem.wall_a, dtype=float)
    fa = lines["a"]
    verts = [tuple(p) for p in wall_a] + [tuple(p) for p in fa[1:]]
    tags = [f"a:{t}" for t in (problem.tags_a or ("wall",) * (len(wall_a) - 1))]
    tags += ["free_a"] * (len(fa) - 1)
    corner_ids = [len(wall_a) - 1]
    if problem.wall_b is None:
        verts += [(0.0, float(fa[-1, 1])), (0.0, float(wall_a[0, 1]))]
        tags += ["outlet", "b:axis"]
    else:
        fb_ = lines["b"][::-1]
        verts += [tuple(p) for p in fb_]
        tags += ["outlet"] + ["free_b"] * (len(fb_) - 1)
        corner_ids.append(len(verts) - 1)
        wall_b = np.asarray(problem.wall_b, dtype=float)[::-1]
        verts += [tuple(p) for p in wall_b[1:]]
        tb = problem.tags_b or ("wall",) * (len(wall_b) - 1)
        tags += [f"b:{t}" for t in reversed(tb)]
    tags.append("inlet")  # the closing edge, from the axis to side A's first vertex
    verts_arr = np.array(verts)
    reverse = signed_area(verts_arr) < 0.0  # side A walks clockwise (e.g. Borda)
    if reverse:  # vertex i -> n-1-i; edge i (i -> i+1) becomes edge n-2-i
        n = len(verts_arr)
        verts_arr = verts_arr[::-1].copy()
        tags = [tags[(n - 2 - i) % n] for i in range(n)]
        corner_ids = [n - 1 - c for c in corner_ids]
    return verts_arr, tags, corner_ids, reverse


def signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _areas(p, t):
    a = p[:, t[1]] - p[:, t[0]]
    b = p[:, t[2]] - p[:, t[0]]
    return 0.5 * (a[0] * b[1] - a[1] * b[0])


@dataclass
class TrialMesh:
    """One meshed trial domain and what moves it (see the module docstring).

    ``line_nodes``: side -> mesh vertex of each free-streamline node after the corner;
    ``free``/``fixed``: P2 dofs without / with Dirichlet data; ``lifting``: the Dirichlet
    data of ``psi_1`` (``Psi = 1``)."""

    mesh0: object
    verts0: np.ndarray
    reverse: bool
    edge: np.ndarray  # boundary node -> polygon edge it lies on
    param: np.ndarray  # its parameter along that edge
    boundary: np.ndarray
    interior: np.ndarray
    laplace_lu: object
    coupling: object
    area0: np.ndarray
    line_nodes: dict
    free: np.ndarray
    fixed: np.ndarray
    lifting: np.ndarray

    def mesh_at(self, problem, lines: dict):
        """The mesh morphed onto the trial polygon of ``lines`` (same node counts), ``None``
        when a triangle would keep less than a tenth of its area or invert (remesh then)."""
        verts = trial_polygon(problem, lines)[0]
        n = len(verts)
        move = verts - self.verts0
        t = self.param[:, None]
        db = (1.0 - t) * move[self.edge] + t * move[(self.edge + 1) % n]
        disp = np.zeros((self.mesh0.p.shape[1], 2))
        disp[self.boundary] = db
        if self.interior.size:
            disp[self.interior] = -self.laplace_lu.solve(self.coupling @ db)
        p = self.mesh0.p + disp.T
        if not np.all(_areas(p, self.mesh0.t) / self.area0 > 0.1):  # (either orientation)
            return None
        return dataclasses.replace(self.mesh0, doflocs=p)


def make_trial_mesh(problem, lines: dict, *, sizes, planar: bool, label: str,
                    iteration: int) -> TrialMesh:
    """Mesh the trial domain of ``lines`` (gmsh, graded to ``sizes = (corner, free line,
    background)``) and set up its morphing and dofs."""
    from scipy.sparse.linalg import splu
    from skfem import Basis, ElementTriP1, asm
    from skfem.models.poisson import laplace

    from cfd.navier_stokes_mesh import MeshingError, Refinement, mesh_polygon

    h_corner, h_line, h_back = sizes
    verts, tags, corner_ids, reverse = trial_polygon(problem, lines)
    # the free-line sizes are requested at the free-line vertices (a point cloud: far
    # cheaper for gmsh than distances to every free edge, and the vertices are h_line apart)
    free_vertices = tuple(sorted({j for i, t in enumerate(tags) if t.startswith("free")
                                  for j in (i, (i + 1) % len(verts))}))
    try:
        pm = mesh_polygon(verts, tags, size=h_back, name=problem.name, refinements=[
            Refinement(size=h_corner, vertices=tuple(corner_ids), growth=0.2),
            Refinement(size=h_line, vertices=free_vertices, growth=0.2)])
    except MeshingError as exc:
        raise FlowConvergenceError(f"axisymmetric free streamline{label}: the trial domain "
                                   f"cannot be meshed at iteration {iteration}: {exc}") from exc
    mesh = pm.mesh
    boundary = np.unique(mesh.facets[:, mesh.boundary_facets()])
    pts = mesh.p[:, boundary].T
    a, ab = verts, np.roll(verts, -1, axis=0) - verts
    ap = pts[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("pek,ek->pe", ap, ab) / np.einsum("ek,ek->e", ab, ab), 0.0, 1.0)
    edge = np.argmin(np.linalg.norm(ap - t[:, :, None] * ab[None], axis=2), axis=1)
    interior = np.setdiff1d(np.arange(mesh.p.shape[1]), boundary)
    K = asm(laplace, Basis(mesh, ElementTriP1())).tocsr()
    lu = splu(K[interior][:, interior].tocsc()) if interior.size else None
    nodes = {side: np.array([int(np.argmin(np.sum((mesh.p.T - p) ** 2, axis=1)))
                             for p in pts_[1:]]) for side, pts_ in lines.items()}
    free, fixed, lifting = _dofs(problem, mesh, planar)
    return TrialMesh(mesh0=mesh, verts0=verts, reverse=reverse, edge=edge,
                     param=t[np.arange(len(edge)), edge], boundary=boundary,
                     interior=interior, laplace_lu=lu, coupling=K[interior][:, boundary],
                     area0=_areas(mesh.p, mesh.t), line_nodes=nodes, free=free, fixed=fixed,
                     lifting=lifting)


def _dofs(problem, mesh, planar):
    from skfem import Basis, ElementTriP2

    basis = Basis(mesh, ElementTriP2(), intorder=1)
    names_a = [t for t in mesh.boundaries if t.startswith("a:")]
    names_b = [t for t in mesh.boundaries if t.startswith("b:")]
    dofs_a = basis.get_dofs(set(names_a)).flatten()
    dofs_b = basis.get_dofs(set(names_b)).flatten()
    dofs_in = basis.get_dofs("inlet").flatten()
    fixed = np.unique(np.concatenate([dofs_a, dofs_b, dofs_in]))
    free = np.setdiff1d(np.arange(basis.N), fixed)
    r_in = float(problem.wall_a[0][0])
    g1 = np.zeros(basis.N)
    g1[dofs_in] = (basis.doflocs[0, dofs_in] / r_in) ** (1 if planar else 2)
    g1[dofs_a] = 1.0
    g1[dofs_b] = 0.0
    return free, fixed, g1
