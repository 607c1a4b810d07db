"""Triangle mesh of the reed planform with tagged regions: :func:`mesh_reed` -> :class:`ReedMesh`.

gmsh (OpenCASCADE kernel) meshes the planform fragmented with the port disk and the seat-land
disk, so that every triangle lies wholly in one region (plate, port disk, seat-land ring) and
the port centre is a mesh node. The clamp edge is tagged. A Threshold size field on the
distance to the clamp edge and to the port and land circles makes the mesh ``refined_size_m``
there (at the circles no coarser than the seat-land width, down to ``refined_size_m / 4``, so
a thin ring keeps good triangles), growing linearly to ``element_size_m`` over
``4 (element_size_m - size)``; arcs of the outline or holes (fillets) get at most half their
radius, down to ``refined_size_m / 8``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from geometry import segments as seg
from geometry.errors import GeometryError
from geometry.reed import GEOMETRY_RTOL, ReedGeometry

logger = logging.getLogger(__name__)

#: region codes in ``ReedMesh.regions``: plate 0; port k (0-based) disk 2k+1, land ring 2k+2
PLATE_REGION = 0

#: gmsh element type of linear / quadratic triangles and lines
_TRI = {1: 2, 2: 9}
_LINE = {1: 1, 2: 8}


@dataclass(frozen=True, eq=False)
class ReedMesh:
    """A triangle mesh of a reed planform (metres), with the clamp edge and port regions tagged.

    Vertex nodes come first in ``points_m`` (indices ``0 .. n_vertices - 1``); for order 2 the
    mid-edge nodes follow, and ``triangles_p2`` holds the 6-node triangles (gmsh order: three
    vertices, then the mid-nodes of edges 01, 12, 20). ``triangles`` are always the 3 vertices,
    counter-clockwise.
    """

    points_m: np.ndarray
    triangles: np.ndarray
    clamp_edges: np.ndarray
    port_triangles: np.ndarray
    land_triangles: np.ndarray
    port_center_node: int
    geometry: ReedGeometry = field(repr=False)
    order: int = 1
    triangles_p2: np.ndarray | None = field(default=None, repr=False)
    #: region code per triangle (see ``PLATE_REGION``); covers every port
    regions: np.ndarray | None = field(default=None, repr=False)
    #: the centre node of every port (``port_center_nodes[0] == port_center_node``)
    port_center_nodes: tuple[int, ...] = ()
    element_size_m: float | None = None
    refined_size_m: float | None = None

    def __post_init__(self):
        for name in ("points_m", "triangles", "clamp_edges", "port_triangles", "land_triangles",
                     "triangles_p2", "regions"):
            arr = getattr(self, name)
            if arr is not None:
                arr = np.array(arr)
                arr.setflags(write=False)
                object.__setattr__(self, name, arr)

    # -- counts and measures
    @cached_property
    def n_vertices(self) -> int:
        return int(self.triangles.max()) + 1

    @cached_property
    def n_edges(self) -> int:
        edges = np.sort(self.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        return len(np.unique(edges, axis=0))

    @cached_property
    def triangle_areas_m2(self) -> np.ndarray:
        p = self.points_m[self.triangles]
        d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        return 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])

    @cached_property
    def area_m2(self) -> float:
        """Meshed area (linear triangles)."""
        return float(self.triangle_areas_m2.sum())

    @cached_property
    def port_area_m2(self) -> float:
        """Area of the meshed port disk (the ``A_port`` of the mode table)."""
        return float(self.triangle_areas_m2[self.port_triangles].sum())

    @cached_property
    def land_area_m2(self) -> float:
        return float(self.triangle_areas_m2[self.land_triangles].sum())

    @cached_property
    def clamp_length_m(self) -> float:
        p = self.points_m[self.clamp_edges]
        return float(np.linalg.norm(p[:, 1] - p[:, 0], axis=1).sum())

    @cached_property
    def angles_deg(self) -> np.ndarray:
        """``(M, 3)`` interior angles of the linear triangles."""
        p = self.points_m[self.triangles]
        out = np.empty((len(p), 3))
        for k in range(3):
            a, b, c = p[:, k], p[:, (k + 1) % 3], p[:, (k + 2) % 3]
            u, v = b - a, c - a
            cos = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
            out[:, k] = np.degrees(np.arccos(np.clip(cos, -1, 1)))
        return out

    @cached_property
    def min_angle_deg(self) -> float:
        return float(self.angles_deg.min())

    @cached_property
    def max_angle_deg(self) -> float:
        return float(self.angles_deg.max())

    @cached_property
    def plate_dofs_morley(self) -> int:
        """Morley plate degrees of freedom: one per vertex and one per edge."""
        return self.n_vertices + self.n_edges

    def summary(self) -> dict:
        """Counts, measures and tags as plain numbers (for the CLI and reports)."""
        return {
            "nodes": int(len(self.points_m)), "vertices": self.n_vertices,
            "triangles": int(len(self.triangles)), "order": self.order,
            "edges": self.n_edges, "morley_dofs": self.plate_dofs_morley,
            "area_m2": self.area_m2, "geometry_area_m2": self.geometry.area_m2,
            "port_area_m2": self.port_area_m2, "land_area_m2": self.land_area_m2,
            "clamp_length_m": self.clamp_length_m, "min_angle_deg": self.min_angle_deg,
            "max_angle_deg": self.max_angle_deg, "port_center_node": self.port_center_node,
            "tags": {"clamp": int(len(self.clamp_edges)), "port": int(len(self.port_triangles)),
                     "land": int(len(self.land_triangles))},
        }

    # -- conversions
    def to_skfem(self):
        """Linear ``skfem.MeshTri`` with boundary ``"clamp"`` and subdomains ``"port"``, ``"land"``.

        Node ``i`` of the skfem mesh is vertex ``i`` here, so ``port_center_node`` carries over.
        """
        from skfem import MeshTri

        mesh = MeshTri(np.ascontiguousarray(self.points_m[: self.n_vertices].T),
                       np.ascontiguousarray(self.triangles.T))
        return mesh.with_boundaries({"clamp": _facet_indices(mesh, self.clamp_edges)}) \
                   .with_subdomains({"port": np.asarray(self.port_triangles, dtype=np.int64),
                                     "land": np.asarray(self.land_triangles, dtype=np.int64)})

    def to_meshio(self):
        """``meshio.Mesh`` (3D points, z = 0) with triangles and clamp lines, tagged.

        Cell data ``gmsh:physical`` / ``gmsh:geometrical``: 1 clamp edge, 10 plate, 11 port
        disk, 12 seat land (further ports: 13, 14, ...). ``field_data`` names them.
        """
        import meshio

        pts = np.column_stack((self.points_m, np.zeros(len(self.points_m))))
        tri_name, line_name = ("triangle6", "line3") if self.order == 2 else ("triangle", "line")
        tris = self.triangles_p2 if self.order == 2 else self.triangles
        lines = self.clamp_edges if self.order == 1 else self._clamp_edges_p2()
        regions = self.regions if self.regions is not None else np.zeros(len(tris), int)
        phys = [np.ones(len(lines), int), 10 + regions]
        names = {"clamp": [1, 1], "plate": [10, 2], "port": [11, 2], "land": [12, 2]}
        for k in range(1, len(self.port_center_nodes)):
            names[f"port{k + 1}"] = [11 + 2 * k, 2]
            names[f"land{k + 1}"] = [12 + 2 * k, 2]
        return meshio.Mesh(pts, [(line_name, lines), (tri_name, tris)],
                           cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
                           field_data={k: np.array(v) for k, v in names.items()})

    def _clamp_edges_p2(self) -> np.ndarray:
        tri = self.triangles_p2
        mids = {}
        for a, b, m in ((0, 1, 3), (1, 2, 4), (2, 0, 5)):
            for ta, tb, tm in zip(tri[:, a], tri[:, b], tri[:, m], strict=True):
                mids[(min(ta, tb), max(ta, tb))] = tm
        return np.array([[a, b, mids[(min(a, b), max(a, b))]] for a, b in self.clamp_edges])


def _facet_indices(mesh, edges: np.ndarray) -> np.ndarray:
    facets = np.sort(mesh.facets, axis=0)
    n = mesh.nvertices
    keys = facets[0].astype(np.int64) * n + facets[1]
    e = np.sort(np.asarray(edges), axis=1)
    want = e[:, 0].astype(np.int64) * n + e[:, 1]
    order = np.argsort(keys)
    pos = np.searchsorted(keys, want, sorter=order)
    idx = order[np.clip(pos, 0, len(keys) - 1)]
    if not np.array_equal(keys[idx], want):
        raise GeometryError("mesh: clamp edges are not facets of the mesh")
    return np.sort(idx)


# ---------------------------------------------------------------------------------------------
#: meshes estimated above this many triangles are refused (``max_triangles`` overrides)
MAX_TRIANGLES = 400_000
#: meshes estimated above this many triangles are announced (they take minutes)
LARGE_MESH_TRIANGLES = 100_000


def estimate_triangles(geometry: ReedGeometry, *, element_size_m: float,
                       refined_size_m: float) -> int:
    """Triangles gmsh will make, from the size field (module doc), within about 25 %.

    ``2.26 A / e^2 + 13.5 L (1/r - 1/e)``: the area at size ``e`` plus the refined bands (size
    growing linearly from ``r`` to ``e``) along the clamp edge and each port and land circle,
    of total length ``L``. Coefficients fitted to gmsh's counts on the default suction reed
    for sizes from 2 mm to 0.05 mm (six meshes): 0.83 to 1.25 times the count gmsh makes.
    """
    e, r = element_size_m, refined_size_m
    lines = geometry.clamp_length_m + sum(
        math.pi * (q.diameter_m + (q.diameter_m + 2 * q.seat_land_width_m))
        for q in geometry.ports)
    return int(2.26 * geometry.area_m2 / e**2 + 13.5 * lines * (1.0 / r - 1.0 / e))


def check_mesh_settings(geometry: ReedGeometry, *, element_size_m: float,
                        refined_size_m: float, order: int = 1,
                        max_triangles: int = MAX_TRIANGLES) -> int:
    """Every check :func:`mesh_reed` makes before it meshes (sizes, order, the estimated
    triangle count against ``max_triangles``); returns the estimate."""
    _check_sizes(geometry, element_size_m, refined_size_m, order)
    n = estimate_triangles(geometry, element_size_m=element_size_m,
                           refined_size_m=refined_size_m)
    if n > max_triangles:
        raise GeometryError(
            f"mesh element_size_m = {element_size_m!r} m, refined_size_m = {refined_size_m!r} m "
            f"would give about {n} triangles on this reed, more than max_triangles = "
            f"{max_triangles} (raise [<valve>.mesh] max_triangles to mesh it anyway)")
    return n


def mesh_reed(geometry: ReedGeometry, *, element_size_m: float, refined_size_m: float,
              order: int = 1, max_triangles: int = MAX_TRIANGLES) -> ReedMesh:
    """Mesh a reed planform with gmsh (see the module doc). Not thread-safe (gmsh is not).

    Refuses a mesh estimated above ``max_triangles`` (:func:`estimate_triangles`) before it
    starts; announces one above :data:`LARGE_MESH_TRIANGLES` (a warning: it takes minutes)."""
    n = check_mesh_settings(geometry, element_size_m=element_size_m,
                            refined_size_m=refined_size_m, order=order,
                            max_triangles=max_triangles)
    if n > LARGE_MESH_TRIANGLES:
        logger.warning("meshing a large reed mesh: about %d triangles (element_size_m %g, "
                       "refined_size_m %g); meshing and the plate FEM take minutes", n,
                       element_size_m, refined_size_m)
    import gmsh

    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("reed")
        ents = _build_occ(gmsh, geometry)
        _size_field(gmsh, geometry, ents, element_size_m, refined_size_m)
        gmsh.model.mesh.generate(2)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        return _extract(gmsh, geometry, ents, order, element_size_m, refined_size_m)
    except GeometryError:
        raise
    except Exception as exc:  # gmsh raises plain Exception with its log message
        raise GeometryError(f"mesh: gmsh failed ({exc})") from exc
    finally:
        gmsh.finalize()


def _check_sizes(geometry, element, refined, order):
    for name, v in (("element_size_m", element), ("refined_size_m", refined)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise GeometryError(f"mesh {name}: expected a number > 0, got {v!r}")
    if refined > element:
        raise GeometryError(f"mesh refined_size_m: expected at most element_size_m "
                            f"({element!r}), got {refined!r}")
    if order not in (1, 2):
        raise GeometryError(f"mesh order: expected 1 or 2, got {order!r}")
    if element > geometry.scale_m:
        raise GeometryError(f"mesh element_size_m: {element!r} m is larger than the reed "
                            f"({geometry.scale_m:.4g} m)")
    if geometry.area_m2 / refined ** 2 > 5e6:
        raise GeometryError(f"mesh refined_size_m: {refined!r} m would give tens of millions "
                            "of triangles")


def _occ_loop(occ, loop) -> int:
    pieces = []
    for s in loop:
        pieces += list(s.split(math.radians(120))) if isinstance(s, seg.Arc) else [s]
    first = occ.addPoint(*pieces[0].start, 0)
    start, curves = first, []
    for i, s in enumerate(pieces):
        end = first if i == len(pieces) - 1 else occ.addPoint(*s.end, 0)
        if isinstance(s, seg.Arc):
            center = occ.addPoint(*s.center, 0)
            curves.append(occ.addCircleArc(start, center, end))
        else:
            curves.append(occ.addLine(start, end))
        start = end
    return occ.addCurveLoop(curves)


@dataclass
class _Entities:
    plate: list
    port: list  # per port: list of surfaces
    land: list
    center_points: list
    clamp_curves: list
    circle_curves: list
    small_arcs: list = field(default_factory=list)  # (curve, radius) of outline/hole arcs


def _build_occ(gmsh, geometry: ReedGeometry) -> _Entities:
    occ = gmsh.model.occ
    # every wire CCW: OpenCASCADE adds (rather than cuts) a clockwise inner wire of arcs
    loops = [_occ_loop(occ, lp if seg.loop_area(lp) > 0 else seg.reverse_loop(lp))
             for lp in (geometry.outer_loop, *geometry.inner_loops)]
    planform = occ.addPlaneSurface(loops)
    tools, kinds = [], []
    for k, p in enumerate(geometry.ports):
        tools.append((2, occ.addDisk(*p.center_m, 0, p.radius_m, p.radius_m)))
        kinds.append(("port", k))
        if p.seat_land_width_m > 0:
            r = p.radius_m + p.seat_land_width_m
            tools.append((2, occ.addDisk(*p.center_m, 0, r, r)))
            kinds.append(("land", k))
    centers = [occ.addPoint(*p.center_m, 0) for p in geometry.ports]
    _, maps = occ.fragment([(2, planform)], tools)
    occ.synchronize()
    inside = {t for _, t in maps[0]}
    n = len(geometry.ports)
    ents = _Entities([], [[] for _ in range(n)], [[] for _ in range(n)], centers, [], [])
    owner = {}
    for (kind, k), m in zip(kinds, maps[1:], strict=True):
        for _, t in m:
            if kind == "port" or t not in owner:
                owner[t] = (kind, k)
    outside = [(2, t) for m in maps[1:] for _, t in m if t not in inside]
    if outside:
        gmsh.model.removeEntities(sorted(set(outside)), recursive=True)
    for t in sorted(inside):
        kind, k = owner.get(t, ("plate", 0))
        (ents.plate if kind == "plate" else getattr(ents, kind)[k]).append(t)
    for k, c in enumerate(centers):
        gmsh.model.mesh.embed(0, [c], 2, ents.port[k][0])
    _classify_curves(gmsh, geometry, ents)
    return ents


def _classify_curves(gmsh, geometry, ents):
    tol = GEOMETRY_RTOL * geometry.scale_m
    boundary = {abs(t) for _, t in gmsh.model.getBoundary(
        [(2, s) for s in ents.plate + sum(ents.port, []) + sum(ents.land, [])],
        combined=True, oriented=False)}
    port_surfs = set(sum(ents.port, []) + sum(ents.land, []))
    for _, c in gmsh.model.getEntities(1):
        ends = [gmsh.model.getValue(0, p, [])[0] for _, p in gmsh.model.getBoundary([(1, c)])]
        if c in boundary and gmsh.model.getType(1, c) == "Line" and len(ends) == 2 \
                and max(abs(x) for x in ends) <= tol:
            ents.clamp_curves.append(c)
        up, _ = gmsh.model.getAdjacencies(1, c)
        if port_surfs.intersection(up):
            ents.circle_curves.append(c)
        elif gmsh.model.getType(1, c) == "Circle":
            (t0,), (t1,) = gmsh.model.getParametrizationBounds(1, c)
            kappa = gmsh.model.getCurvature(1, c, [(t0 + t1) / 2])[0]
            if kappa > 0:
                ents.small_arcs.append((c, 1 / kappa))
    if not ents.clamp_curves:
        raise GeometryError("mesh: no outline curve on the clamp line x = 0")


def _threshold(f, curves, small, large):
    dist = f.add("Distance")
    f.setNumbers(dist, "CurvesList", sorted(set(curves)))
    f.setNumber(dist, "Sampling", 200)
    thr = f.add("Threshold")
    f.setNumber(thr, "InField", dist)
    f.setNumber(thr, "SizeMin", small)
    f.setNumber(thr, "SizeMax", large)
    f.setNumber(thr, "DistMin", 0.5 * small)
    f.setNumber(thr, "DistMax", 0.5 * small + 4 * (large - small))
    return thr


def _size_field(gmsh, geometry, ents, element, refined):
    """Refined at the clamp and the port; no coarser than a seat land's width at the port."""
    f = gmsh.model.mesh.field
    lands = [p.seat_land_width_m for p in geometry.ports if p.seat_land_width_m > 0]
    fields = [_threshold(f, ents.clamp_curves, refined, element)]
    if ents.circle_curves:
        # a land narrower than refined / 4 is not resolved (thin triangles), to bound the count
        fine = min([refined, *(max(w, refined / 4) for w in lands)])
        fields.append(_threshold(f, ents.circle_curves, fine, element))
    for c, radius in ents.small_arcs:  # fillets and holes smaller than the refined size
        small = max(radius / 2, refined / 8)
        if small < refined * (1 - 1e-6):  # (1 - 1e-6): CAD radii carry round-off
            fields.append(_threshold(f, [c], small, element))
    both = f.add("Min")
    f.setNumbers(both, "FieldsList", fields)
    f.setAsBackgroundMesh(both)
    for name, value in (("Mesh.MeshSizeFromPoints", 0), ("Mesh.MeshSizeFromCurvature", 0),
                        ("Mesh.MeshSizeExtendFromBoundary", 0), ("Mesh.Algorithm", 5),
                        ("Mesh.MeshSizeMax", element)):
        gmsh.option.setNumber(name, value)


def _extract(gmsh, geometry, ents, order, element, refined) -> ReedMesh:
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xy = coords.reshape(-1, 3)[:, :2]
    surfaces = [(s, PLATE_REGION) for s in ents.plate]
    for k in range(len(geometry.ports)):
        surfaces += [(s, 2 * k + 1) for s in ents.port[k]] + [(s, 2 * k + 2) for s in ents.land[k]]
    conn, regions = [], []
    for s, code in surfaces:
        types, _, nodes = gmsh.model.mesh.getElements(2, s)
        for typ, nn in zip(types, nodes, strict=True):
            if typ != _TRI[order]:
                raise GeometryError(f"mesh: unexpected gmsh element type {typ}")
            c = nn.reshape(-1, 3 * order).astype(np.int64)
            conn.append(c)
            regions.append(np.full(len(c), code))
    conn, regions = np.vstack(conn), np.concatenate(regions)
    # renumber: vertices first (in order of first use), then mid-edge nodes
    lookup = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    lookup[tags.astype(np.int64)] = np.arange(len(tags))
    local = lookup[conn]
    vert = np.unique(local[:, :3])
    rest = np.setdiff1d(np.unique(local), vert)
    new = np.full(len(tags), -1, dtype=np.int64)
    new[vert] = np.arange(len(vert))
    new[rest] = len(vert) + np.arange(len(rest))
    points = np.empty((len(vert) + len(rest), 2))
    points[new[vert]] = xy[vert]
    points[new[rest]] = xy[rest]
    tri_all = new[local]
    tri_all = _orient(points, tri_all, order)
    clamp = []
    for c in ents.clamp_curves:
        types, _, nodes = gmsh.model.mesh.getElements(1, c)
        for nn in nodes:
            clamp.append(new[lookup[nn.reshape(-1, order + 1).astype(np.int64)]][:, :2])
    centers = []
    for p in ents.center_points:
        ctag, _, _ = gmsh.model.mesh.getNodes(0, p)
        centers.append(int(new[lookup[int(ctag[0])]]))
    mesh = ReedMesh(
        points_m=points, triangles=tri_all[:, :3], clamp_edges=np.vstack(clamp),
        port_triangles=np.flatnonzero(regions == 1), land_triangles=np.flatnonzero(regions == 2),
        port_center_node=centers[0], geometry=geometry, order=order,
        triangles_p2=tri_all if order == 2 else None, regions=regions,
        port_center_nodes=tuple(centers), element_size_m=element, refined_size_m=refined)
    logger.info("meshed reed: %d nodes, %d triangles, min angle %.1f deg", len(points),
                len(mesh.triangles), mesh.min_angle_deg)
    return mesh


def _orient(points, tri, order):
    """Make every triangle counter-clockwise (swap vertices 1 and 2, and mid-nodes 3 and 5)."""
    p = points[tri[:, :3]]
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    cw = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] < 0
    tri = tri.copy()
    tri[cw, 1], tri[cw, 2] = tri[cw, 2].copy(), tri[cw, 1].copy()
    if order == 2:
        tri[cw, 3], tri[cw, 5] = tri[cw, 5].copy(), tri[cw, 3].copy()
    return tri
