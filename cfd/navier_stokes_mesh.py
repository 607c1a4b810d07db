"""Triangle meshes of tagged polygons for the Navier-Stokes backend (gmsh -> scikit-fem).

One concept: a closed polygon whose edges carry boundary tags ("inlet", "outlet", "wall",
"seat", "reed", "symmetry", ...) becomes an immutable :class:`skfem.MeshTri` with one named
boundary per tag. Local refinement is requested with :class:`Refinement` records (a size near a
set of points or edges, growing linearly to the background size), realised with gmsh
``Distance`` + ``Threshold`` fields.

gmsh is a process-wide singleton; it is imported, initialised and finalised inside
:func:`mesh_polygon` so that nothing leaks between calls.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from reedcore.errors import ReedsimError

logger = logging.getLogger(__name__)


class MeshingError(ReedsimError, ValueError):
    """A flow-section polygon that cannot be meshed (names the entity and what was expected)."""


@dataclass(frozen=True)
class Refinement:
    """Target size ``size`` within ``radius`` of some polygon vertices and/or edges.

    Beyond ``radius`` the size grows linearly with slope ``growth`` (size per distance) up to
    the background size.
    """

    size: float
    radius: float = 0.0
    vertices: tuple[int, ...] = ()
    edges: tuple[int, ...] = ()
    growth: float = 0.25


@dataclass(frozen=True)
class PolygonMesh:
    """A meshed polygon: the scikit-fem mesh and the polygon it came from."""

    mesh: object  # skfem.MeshTri with named boundaries, one per edge tag
    vertices: np.ndarray = field(repr=False)
    edge_tags: tuple[str, ...] = ()

    @property
    def n_triangles(self) -> int:
        return int(self.mesh.t.shape[1])


def check_polygon(vertices: np.ndarray, edge_tags: Sequence[str], *, name: str = "polygon") -> None:
    """Raise :class:`MeshingError` unless ``vertices`` is a simple CCW polygon with one tag per
    edge (edge i joins vertex i to vertex i+1, the last edge closes the polygon)."""
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        raise MeshingError(f"{name}: vertices must be an (n >= 3, 2) array, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise MeshingError(f"{name}: vertices contain non-finite values")
    if len(edge_tags) != v.shape[0]:
        raise MeshingError(
            f"{name}: {len(edge_tags)} edge tags for {v.shape[0]} edges (one tag per edge, "
            "edge i from vertex i to i+1, the last closing the polygon)")
    seg = np.roll(v, -1, axis=0) - v
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    scale = float(np.max(np.ptp(v, axis=0)))
    if np.any(lengths <= 1e-12 * scale):
        i = int(np.argmin(lengths))
        raise MeshingError(f"{name}: edge {i} has zero length (the polygon does not close "
                           "cleanly or repeats a vertex)")
    area = 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    if area <= 0.0:
        raise MeshingError(f"{name}: polygon must be counter-clockwise with positive area "
                           f"(signed area {area:.3e})")
    from shapely.geometry import Polygon

    if not Polygon(v).is_valid:
        raise MeshingError(f"{name}: polygon self-intersects (it does not bound one region)")


def mesh_polygon(vertices: np.ndarray, edge_tags: Sequence[str], *, size: float,
                 refinements: Sequence[Refinement] = (), name: str = "polygon") -> PolygonMesh:
    """Mesh a tagged polygon with linear triangles of background size ``size``.

    Returns a :class:`PolygonMesh` whose ``mesh`` has ``mesh.boundaries[tag]`` (facet indices)
    for every tag in ``edge_tags``.
    """
    v = np.asarray(vertices, dtype=float)
    check_polygon(v, edge_tags, name=name)
    if not size > 0.0:
        raise MeshingError(f"{name}: mesh size must be positive, got {size}")
    nodes, triangles, line_tags = _gmsh_triangulate(v, list(edge_tags), size, refinements)
    return PolygonMesh(mesh=_to_skfem(nodes, triangles, line_tags), vertices=v,
                       edge_tags=tuple(edge_tags))


def _gmsh_triangulate(v, tags, size, refinements):
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("section")
        geo = gmsh.model.geo
        pts = [geo.addPoint(float(x), float(y), 0.0, size) for x, y in v]
        n = len(pts)
        lines = [geo.addLine(pts[i], pts[(i + 1) % n]) for i in range(n)]
        loop = geo.addCurveLoop(lines)
        geo.addPlaneSurface([loop])
        geo.synchronize()
        for k, tag in enumerate(sorted(set(tags))):
            group = [lines[i] for i in range(n) if tags[i] == tag]
            gmsh.model.addPhysicalGroup(1, group, tag=k + 1, name=tag)
        gmsh.model.addPhysicalGroup(2, [1], tag=100, name="fluid")
        size_fields(gmsh, pts, lines, size, refinements)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.model.mesh.generate(2)
        node_tags, coords, _ = gmsh.model.mesh.getNodes()
        xy = coords.reshape(-1, 3)[:, :2]
        index = {int(t): i for i, t in enumerate(node_tags)}
        etypes, _, enodes = gmsh.model.mesh.getElements(2)
        if list(etypes) != [2]:
            raise MeshingError(f"gmsh returned element types {list(etypes)}, expected triangles")
        tri = np.vectorize(index.__getitem__)(enodes[0].astype(np.int64)).reshape(-1, 3)
        line_tags = {}
        for k, tag in enumerate(sorted(set(tags))):
            segs = []
            for ent in gmsh.model.getEntitiesForPhysicalGroup(1, k + 1):
                _, _, en = gmsh.model.mesh.getElements(1, int(ent))
                segs.append(en[0].astype(np.int64).reshape(-1, 2))
            seg = np.vstack(segs)
            line_tags[tag] = np.vectorize(index.__getitem__)(seg)
    finally:
        gmsh.finalize()
    used = np.unique(tri)
    renum = -np.ones(xy.shape[0], dtype=np.int64)
    renum[used] = np.arange(used.size)
    return (xy[used], renum[tri], {t: renum[s] for t, s in line_tags.items()})


def size_fields(gmsh, pts, lines, size, refinements, *, sampling: int = 200):
    """Background size field of a gmsh model: ``size`` away from the refinements, each
    refinement (``vertices``, ``edges``, ``size``, ``radius``, ``growth``) grading from its
    own size within ``radius`` back to ``size``; ``sampling`` points per refined curve."""
    field_ids = []
    for r in refinements:
        if not (r.size > 0 and r.radius >= 0 and r.growth > 0):
            raise MeshingError(f"refinement {r} needs size > 0, radius >= 0, growth > 0")
        dist = gmsh.model.mesh.field.add("Distance")
        if r.vertices:
            gmsh.model.mesh.field.setNumbers(dist, "PointsList", [pts[i] for i in r.vertices])
        if r.edges:
            gmsh.model.mesh.field.setNumbers(dist, "CurvesList", [lines[i] for i in r.edges])
            gmsh.model.mesh.field.setNumber(dist, "Sampling", sampling)
        thr = gmsh.model.mesh.field.add("Threshold")
        gmsh.model.mesh.field.setNumber(thr, "InField", dist)
        gmsh.model.mesh.field.setNumber(thr, "SizeMin", min(r.size, size))
        gmsh.model.mesh.field.setNumber(thr, "SizeMax", size)
        gmsh.model.mesh.field.setNumber(thr, "DistMin", r.radius)
        gmsh.model.mesh.field.setNumber(
            thr, "DistMax", r.radius + max(size - r.size, 0.0) / r.growth)
        field_ids.append(thr)
    const = gmsh.model.mesh.field.add("MathEval")
    gmsh.model.mesh.field.setString(const, "F", repr(float(size)))
    field_ids.append(const)
    fmin = gmsh.model.mesh.field.add("Min")
    gmsh.model.mesh.field.setNumbers(fmin, "FieldsList", field_ids)
    gmsh.model.mesh.field.setAsBackgroundMesh(fmin)


def _to_skfem(nodes, triangles, line_tags):
    from skfem import MeshTri

    p = np.ascontiguousarray(nodes.T)
    t = np.ascontiguousarray(triangles.T)
    # orient every triangle counter-clockwise (gmsh usually does, make sure)
    a = p[:, t[1]] - p[:, t[0]]
    b = p[:, t[2]] - p[:, t[0]]
    flip = a[0] * b[1] - a[1] * b[0] < 0
    t[1, flip], t[2, flip] = t[2, flip].copy(), t[1, flip].copy()
    mesh = MeshTri(p, t)
    facets = np.sort(mesh.facets, axis=0)
    key = {(int(i), int(j)): k for k, (i, j) in enumerate(facets.T)}
    boundaries = {}
    for tag, seg in line_tags.items():
        s = np.sort(seg, axis=1)
        try:
            boundaries[tag] = np.array([key[(int(i), int(j))] for i, j in s], dtype=np.int64)
        except KeyError as exc:
            raise MeshingError(f"boundary '{tag}': gmsh segment {exc} is not a mesh facet") from exc
    return mesh.with_boundaries(boundaries)
