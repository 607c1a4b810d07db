"""OpenFOAM meshes of a tagged flow-section polygon: gmsh quads -> one-cell-thick polyMesh.

One concept: a closed CCW polygon in (x, z) (planar) or (r, z) (axisymmetric) whose edges carry
the tags of :mod:`geometry.sections` is meshed in 2D by gmsh (recombined quads, a few
triangles), and the 2D cells are extruded into an OpenFOAM ``constant/polyMesh`` written here
directly (points, faces, owner, neighbour, boundary):

* planar: one cell thick in y (``DEPTH``), front and back patches of type ``empty``;
* axisymmetric: a wedge of ``WEDGE_ANGLE_DEG`` about the z axis, the two sides of type
  ``wedge``; points on the axis (r = 0) are shared by both sides, so cells touching the axis are
  prisms and the zero-area axis faces are left out (the usual OpenFOAM axisymmetric mesh).

Patches take the edge tags (``inlet``, ``outlet``, ``wall``, ``seat``, ``reed``, ``symmetry``);
in the axisymmetric case symmetry edges on the axis vanish with the axis. Lengths are whatever
the caller passes (the backend passes units of the port diameter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cfd.errors import FlowError
from cfd.navier_stokes_mesh import size_fields

#: planar extrusion depth (units of the caller's lengths)
DEPTH = 0.1
#: axisymmetric wedge opening angle [deg]
WEDGE_ANGLE_DEG = 5.0
WALL_TAGS = ("wall", "seat", "reed")


@dataclass(frozen=True)
class SizeZone:
    """Element size ``size`` within ``radius`` of some polygon vertices and/or edges, growing
    linearly with slope ``growth`` to the background size."""

    size: float
    radius: float = 0.0
    vertices: tuple[int, ...] = ()
    edges: tuple[int, ...] = ()
    growth: float = 0.2


@dataclass(frozen=True, eq=False)
class FoamMesh:
    """A polyMesh in memory: 3D points, faces (internal first, then patch by patch)."""

    kind: str
    points: np.ndarray = field(repr=False)
    faces: list = field(repr=False)
    owner: np.ndarray = field(repr=False)
    neighbour: np.ndarray = field(repr=False)
    patches: dict = field(repr=False)  # name -> (type, start, count)
    cell_centres_2d: np.ndarray = field(repr=False)
    cell_areas_2d: np.ndarray = field(repr=False)
    n_cells: int = 0

    @property
    def sector_factor(self) -> float:
        """Multiply a flux or force of the mesh by this to get the full section: 3D for the
        wedge (``2 pi / angle``), per unit depth for the planar slab (``1 / DEPTH``)."""
        if self.kind == "axisymmetric":
            return 2.0 * math.pi / math.radians(WEDGE_ANGLE_DEG)
        return 1.0 / DEPTH

    def patch_faces(self, name: str) -> range:
        _, start, count = self.patches[name]
        return range(start, start + count)

    def face_area_vectors(self, name: str) -> np.ndarray:
        """Outward area vectors ``(n, 3)`` of the faces of patch ``name``."""
        return np.array([_area_vector(self.points[self.faces[i]]) for i in self.patch_faces(name)])

    def face_centres(self, name: str) -> np.ndarray:
        return np.array([_centroid(self.points[self.faces[i]]) for i in self.patch_faces(name)])

    def patch_owner(self, name: str) -> np.ndarray:
        return self.owner[list(self.patch_faces(name))]


def mesh_section(vertices, edge_tags, *, kind: str, background: float,
                 zones: tuple[SizeZone, ...] = (), name: str = "section") -> FoamMesh:
    """Mesh the polygon in 2D with gmsh and extrude it into an OpenFOAM mesh."""
    v = np.asarray(vertices, dtype=float)
    tags = list(edge_tags)
    check_axis(v, tags, kind=kind, name=name)
    nodes, cells, edge_lines = _gmsh_quads(v, tags, background, zones)
    return extrude(nodes, cells, edge_lines, kind=kind)


def check_axis(v: np.ndarray, tags, *, kind: str, name: str) -> None:
    """Axisymmetric sections: snap vertices within round-off of r = 0 onto the axis (in
    place) and refuse a symmetry edge off the axis."""
    if kind != "axisymmetric":
        return
    scale = float(np.ptp(v, axis=0).max())
    on_axis = np.abs(v[:, 0]) <= 1e-12 * scale
    v[on_axis, 0] = 0.0
    for i, tag in enumerate(tags):
        if tag == "symmetry" and not (on_axis[i] and on_axis[(i + 1) % len(v)]):
            raise FlowError(f"{name}: symmetry edge {i} is not on the axis r = 0; the "
                            "openfoam backend treats axisymmetric symmetry edges as the axis")


def _gmsh_quads(v, tags, background, zones):
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("section")
        geo = gmsh.model.geo
        pts = [geo.addPoint(float(x), float(z), 0.0, background) for x, z in v]
        n = len(pts)
        lines = [geo.addLine(pts[i], pts[(i + 1) % n]) for i in range(n)]
        geo.addPlaneSurface([geo.addCurveLoop(lines)])
        geo.synchronize()
        size_fields(gmsh, pts, lines, background, zones, sampling=300)
        gmsh.option.setNumber("Mesh.Algorithm", 8)  # frontal-Delaunay for quads
        gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)  # blossom
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Smoothing", 5)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.optimize("Laplace2D")
        node_tags, coords, _ = gmsh.model.mesh.getNodes()
        xy = coords.reshape(-1, 3)[:, :2].copy()
        index = {int(t): i for i, t in enumerate(node_tags)}
        cells = []
        etypes, _, enodes = gmsh.model.mesh.getElements(2)
        for etype, en in zip(etypes, enodes, strict=True):
            width = {2: 3, 3: 4}.get(int(etype))
            if width is None:
                raise FlowError(f"gmsh returned 2D element type {etype}; expected tri/quad")
            cells += [[index[int(t)] for t in row] for row in en.reshape(-1, width)]
        edge_lines = []  # (node i, node j, tag) along the boundary
        for k, line in enumerate(lines):
            _, _, en = gmsh.model.mesh.getElements(1, line)
            for a, b in en[0].reshape(-1, 2):
                edge_lines.append((index[int(a)], index[int(b)], tags[k]))
    finally:
        gmsh.finalize()
    return xy, cells, edge_lines


def extrude(nodes: np.ndarray, cells: list, edge_lines: list, *, kind: str) -> FoamMesh:
    """Extrude 2D cells (node lists, any orientation) into a one-cell polyMesh."""
    nodes = np.asarray(nodes, dtype=float)
    cells = [_ccw(nodes, c) for c in cells]
    used = sorted({i for c in cells for i in c})
    if len(used) != len(nodes):  # drop nodes gmsh left unused
        renum = {old: new for new, old in enumerate(used)}
        nodes = nodes[used]
        cells = [[renum[i] for i in c] for c in cells]
        edge_lines = [(renum[a], renum[b], t) for a, b, t in edge_lines]
    minus, plus, points = _extruded_points(nodes, kind)
    edge_cells: dict = {}
    for ci, c in enumerate(cells):
        for k in range(len(c)):
            a, b = c[k], c[(k + 1) % len(c)]
            edge_cells.setdefault((min(a, b), max(a, b)), []).append((ci, a, b))
    internal, boundary_owner = [], {}
    for key, uses in edge_cells.items():
        if len(uses) == 2:
            (c0, a, b), (c1, _, _) = sorted(uses)
            internal.append((c0, c1, a, b))
        elif len(uses) == 1:
            boundary_owner[key] = uses[0]
        else:
            raise FlowError(f"2D mesh edge {key} is shared by {len(uses)} cells")
    internal.sort()
    faces, owner, neighbour = [], [], []
    for c0, c1, a, b in internal:
        faces.append(_side_face(a, b, minus, plus))
        owner.append(c0)
        neighbour.append(c1)
    patch_faces: dict = {}
    for a, b, tag in edge_lines:
        ci, oa, ob = boundary_owner.pop((min(a, b), max(a, b)))
        face = _side_face(oa, ob, minus, plus)
        if len(face) < 3:  # an axis edge of the wedge: zero area, no face
            continue
        patch_faces.setdefault(tag, []).append((ci, face))
    if boundary_owner:
        raise FlowError(f"{len(boundary_owner)} boundary edges of the 2D mesh carry no tag")
    side_names = (("front", "back") if kind == "planar" else ("wedgeMinus", "wedgePlus"))
    for ci, c in enumerate(cells):
        patch_faces.setdefault(side_names[0], []).append((ci, _unique([minus[i] for i in c])))
        patch_faces.setdefault(side_names[1], []).append(
            (ci, _unique([plus[i] for i in reversed(c)])))
    patches = {}
    for name in sorted(patch_faces, key=_patch_order):
        entries = sorted(patch_faces[name], key=lambda e: e[0])
        start = len(faces)
        for ci, face in entries:
            faces.append(face)
            owner.append(ci)
        patches[name] = (_patch_type(name, kind), start, len(entries))
    centres = np.array([nodes[c].mean(axis=0) for c in cells])
    areas = np.array([_polygon_area(nodes[c]) for c in cells])
    return FoamMesh(kind=kind, points=points, faces=faces, owner=np.array(owner),
                    neighbour=np.array(neighbour), patches=patches,
                    cell_centres_2d=centres, cell_areas_2d=areas, n_cells=len(cells))


def _extruded_points(nodes, kind):
    n = len(nodes)
    if kind == "planar":
        half = DEPTH / 2.0
        pts = np.vstack([np.column_stack([nodes[:, 0], np.full(n, -half), nodes[:, 1]]),
                         np.column_stack([nodes[:, 0], np.full(n, half), nodes[:, 1]])])
        return np.arange(n), np.arange(n, 2 * n), pts
    alpha = math.radians(WEDGE_ANGLE_DEG) / 2.0
    r, z = nodes[:, 0], nodes[:, 1]
    on_axis = r <= 0.0
    minus = np.arange(n)
    plus = np.empty(n, dtype=int)
    off = np.flatnonzero(~on_axis)
    plus[on_axis] = minus[on_axis]
    plus[off] = n + np.arange(off.size)
    pts = np.vstack([np.column_stack([r * math.cos(alpha), -r * math.sin(alpha), z]),
                     np.column_stack([r[off] * math.cos(alpha), r[off] * math.sin(alpha),
                                      z[off]])])
    return minus, plus, pts


def _side_face(a, b, minus, plus):
    """Face over the 2D edge a -> b (the cell on its left), normal pointing out of that cell."""
    return _unique([minus[a], plus[a], plus[b], minus[b]])


def _unique(face):
    out = []
    for p in face:
        if p not in out:
            out.append(int(p))
    return out


def _ccw(nodes, cell):
    cell = list(cell)
    return cell if _polygon_area(nodes[cell]) > 0.0 else cell[::-1]


def _polygon_area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _area_vector(p):
    c = p.mean(axis=0)
    s = np.zeros(3)
    for k in range(len(p)):
        s += np.cross(p[k] - c, p[(k + 1) % len(p)] - c)
    return 0.5 * s


def _centroid(p):
    return p.mean(axis=0)


def _patch_order(name):
    order = ("inlet", "outlet", "wall", "seat", "reed", "symmetry")
    return (order.index(name) if name in order else len(order), name)


def _patch_type(name, kind):
    if name in WALL_TAGS:
        return "wall"
    if name in ("front", "back"):
        return "empty"
    if name in ("wedgeMinus", "wedgePlus"):
        return "wedge"
    if name == "symmetry":
        return "symmetry"
    return "patch"


# ---------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------


def foam_header(cls: str, obj: str, location: str = "") -> str:
    loc = f'    location    "{location}";\n' if location else ""
    return ("FoamFile\n{\n    version     2.0;\n    format      ascii;\n"
            f"    class       {cls};\n{loc}    object      {obj};\n}}\n\n")


def write_polymesh(mesh: FoamMesh, case_dir: Path) -> None:
    """Write ``constant/polyMesh`` of ``case_dir``."""
    d = Path(case_dir) / "constant" / "polyMesh"
    d.mkdir(parents=True, exist_ok=True)
    pts = "\n".join(f"({x:.12g} {y:.12g} {z:.12g})" for x, y, z in mesh.points)
    (d / "points").write_text(foam_header("vectorField", "points", "constant/polyMesh")
                              + f"{len(mesh.points)}\n(\n{pts}\n)\n")
    faces = "\n".join(f"{len(f)}({' '.join(map(str, f))})" for f in mesh.faces)
    (d / "faces").write_text(foam_header("faceList", "faces", "constant/polyMesh")
                             + f"{len(mesh.faces)}\n(\n{faces}\n)\n")
    note = (f"nPoints:{len(mesh.points)} nCells:{mesh.n_cells} nFaces:{len(mesh.faces)} "
            f"nInternalFaces:{len(mesh.neighbour)}")
    for name, labels in (("owner", mesh.owner), ("neighbour", mesh.neighbour)):
        head = foam_header("labelList", name, "constant/polyMesh").replace(
            "    class", f'    note        "{note}";\n    class')
        body = "\n".join(map(str, labels))
        (d / name).write_text(head + f"{len(labels)}\n(\n{body}\n)\n")
    entries = []
    for name, (ptype, start, count) in mesh.patches.items():
        group = "    inGroups    List<word> 1(wall);\n" if ptype == "wall" else ""
        entries.append(f"{name}\n{{\n    type        {ptype};\n{group}"
                       f"    nFaces      {count};\n    startFace   {start};\n}}")
    (d / "boundary").write_text(foam_header("polyBoundaryMesh", "boundary", "constant/polyMesh")
                                + f"{len(entries)}\n(\n" + "\n".join(entries) + "\n)\n")
