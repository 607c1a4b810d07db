"""Remake the CAD samples of this folder: ``python tests/data/cad/make_samples.py``.

One reed, drawn in millimetres in its own file frame: a tongue (straight sides, semicircular
tip) of free length 20 mm, width 9 mm, thickness 0.15 mm, with a rivet hole of radius 1 mm at
3 mm from the clamp line on the axis. The clamped edge is at x = 10 mm, the axis at y = 5 mm,
the planform in the plane z = 0 (the solid is 0 <= z <= 0.15 mm).

Good samples: ``reed.step`` (gmsh OCC), ``reed.dxf`` (ezdxf: LWPOLYLINE with a bulge, CIRCLE
hole, CLAMP line, PORT circle, $INSUNITS = mm), ``reed_rotated.dxf`` (LINE/ARC entities on
layer 0, turned 30 degrees about the origin, CLAMP line), ``reed.stl`` (gmsh triangulation
assembled into a solid by trimesh; the tip is a polygon of ``STL_TIP_SEGMENTS`` chords and the
hole one of ``STL_HOLE_SEGMENTS`` chords, both inscribed).

Bad samples (each must raise a clear GeometryError): ``two_bodies.step``, ``wedge.step``
(tapered: faces not parallel), ``dome.step`` (curved faces), ``open_outline.dxf``,
``self_intersecting.dxf``, ``no_units.dxf``, ``two_bodies.stl``, ``wedge.stl``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
L, W, T = 20.0, 9.0, 0.15  # mm
X0, Y0 = 10.0, 5.0  # clamp line x, axis y in the file frame [mm]
HOLE_X, HOLE_R = 3.0, 1.0  # rivet hole centre (from the clamp) and radius [mm]
STL_TIP_SEGMENTS, STL_HOLE_SEGMENTS = 256, 128


def _outline_mm(tip_segments: int) -> np.ndarray:
    h, xt = W / 2, L - W / 2
    a = np.linspace(-math.pi / 2, math.pi / 2, tip_segments + 1)
    tip = np.column_stack((X0 + xt + h * np.cos(a), Y0 + h * np.sin(a)))
    return np.vstack(([X0, Y0 - h], tip, [X0, Y0 + h]))


def _hole_mm(segments: int) -> np.ndarray:
    a = np.linspace(0, 2 * math.pi, segments, endpoint=False)
    return np.column_stack((X0 + HOLE_X + HOLE_R * np.cos(a), Y0 + HOLE_R * np.sin(a)))


def _gmsh():
    import gmsh

    gmsh.initialize(readConfigFiles=False, interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)
    return gmsh


def make_step() -> None:
    gmsh = _gmsh()
    try:
        occ = gmsh.model.occ
        h, xt = W / 2, L - W / 2
        p = [occ.addPoint(X0, Y0 - h, 0), occ.addPoint(X0 + xt, Y0 - h, 0),
             occ.addPoint(X0 + xt, Y0 + h, 0), occ.addPoint(X0, Y0 + h, 0)]
        c = occ.addPoint(X0 + xt, Y0, 0)
        tip = occ.addPoint(X0 + xt + h, Y0, 0)
        curves = [occ.addLine(p[0], p[1]), occ.addCircleArc(p[1], c, tip),
                  occ.addCircleArc(tip, c, p[2]), occ.addLine(p[2], p[3]),
                  occ.addLine(p[3], p[0])]
        outer = occ.addCurveLoop(curves)
        hole = occ.addCurveLoop([occ.addCircle(X0 + HOLE_X, Y0, 0, HOLE_R)])
        surf = occ.addPlaneSurface([outer, hole])
        occ.extrude([(2, surf)], 0, 0, T)
        occ.synchronize()
        gmsh.write(str(HERE / "reed.step"))
        gmsh.model.remove()
        gmsh.model.add("two")
        occ.addBox(0, 0, 0, 10, 5, T)
        occ.addBox(20, 0, 0, 10, 5, T)
        occ.synchronize()
        gmsh.write(str(HERE / "two_bodies.step"))
        gmsh.model.remove()
        gmsh.model.add("wedge")
        plate = occ.addBox(0, 0, 0, 20, 9, 1.0)
        cutter = occ.addBox(-5, -5, 1.0, 40, 20, 5)
        occ.rotate([(3, cutter)], 0, 0, 1.0, 0, 1, 0, math.radians(1.5))  # top tapers along x
        occ.cut([(3, plate)], [(3, cutter)])
        occ.synchronize()
        gmsh.write(str(HERE / "wedge.step"))
        gmsh.model.remove()
        gmsh.model.add("dome")
        occ.addSphere(0, 0, 0, 10, angle1=math.radians(60))  # a thick curved cap
        occ.synchronize()
        gmsh.write(str(HERE / "dome.step"))
    finally:
        gmsh.finalize()


def make_dxf() -> None:
    import ezdxf

    h, xt = W / 2, L - W / 2
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    # bulge 1 = a half circle, CCW, from (xt, -h) to (xt, +h)
    msp.add_lwpolyline([(X0, Y0 - h, 0), (X0 + xt, Y0 - h, 1), (X0 + xt, Y0 + h, 0),
                        (X0, Y0 + h, 0)], format="xyb", close=True,
                       dxfattribs={"layer": "OUTLINE"})
    msp.add_circle((X0 + HOLE_X, Y0), HOLE_R, dxfattribs={"layer": "HOLES"})
    msp.add_line((X0, Y0 - h), (X0, Y0 + h), dxfattribs={"layer": "CLAMP"})
    msp.add_circle((X0 + 15.5, Y0), 3.25, dxfattribs={"layer": "PORT"})
    msp.add_text("reed sample", dxfattribs={"layer": "NOTES"})
    doc.saveas(HERE / "reed.dxf")

    rot = math.radians(30)
    c, s = math.cos(rot), math.sin(rot)

    def r(x, y):
        return (c * x - s * y, s * x + c * y)

    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_line(r(X0 + xt, Y0 + h), r(X0, Y0 + h))  # pieces out of order on purpose
    msp.add_line(r(X0, Y0 - h), r(X0 + xt, Y0 - h))
    msp.add_line(r(X0, Y0 + h), r(X0, Y0 - h))
    msp.add_arc(r(X0 + xt, Y0), h, -90 + 30, 90 + 30)
    msp.add_circle(r(X0 + HOLE_X, Y0), HOLE_R)
    msp.add_line(r(X0, Y0 - 2 * h), r(X0, Y0 + 2 * h), dxfattribs={"layer": "CLAMP"})
    doc.saveas(HERE / "reed_rotated.dxf")

    for name, pts, units in (
        ("open_outline.dxf", [(0, 0), (20, 0), (20, 9), (0, 9)], 4),
        ("self_intersecting.dxf", [(0, 0), (20, 9), (20, 0), (0, 9)], 4),
        ("no_units.dxf", [(0, 0), (20, 0), (20, 9), (0, 9)], 0),
    ):
        doc = ezdxf.new()
        doc.header["$INSUNITS"] = units
        doc.modelspace().add_lwpolyline(pts, close=name != "open_outline.dxf",
                                        dxfattribs={"layer": "OUTLINE"})
        doc.saveas(HERE / name)


def _triangulate(outer: np.ndarray, holes: list[np.ndarray]):
    """Triangles of a polygon with holes (gmsh, boundary nodes = the polygon vertices)."""
    gmsh = _gmsh()
    try:
        geo = gmsh.model.geo
        loops = []
        for ring in [outer, *holes]:
            pts = [geo.addPoint(x, y, 0, 100.0) for x, y in ring]
            lines = [geo.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
            loops.append(geo.addCurveLoop(lines))
        geo.addPlaneSurface(loops)
        geo.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 100.0)
        gmsh.model.mesh.generate(2)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        _, _, nodes = gmsh.model.mesh.getElements(2)
        index = {int(t): i for i, t in enumerate(tags)}
        tri = np.array([index[int(n)] for n in nodes[0]]).reshape(-1, 3)
        return xyz.reshape(-1, 3)[:, :2], tri
    finally:
        gmsh.finalize()


def _extrude(xy: np.ndarray, tri: np.ndarray, thickness: float, tilt: float = 0.0):
    """A closed solid: the triangulated planform and its copy lifted by the thickness."""
    import trimesh

    n = len(xy)
    top_z = thickness + tilt * xy[:, 0]
    verts = np.vstack((np.column_stack((xy, np.zeros(n))), np.column_stack((xy, top_z))))
    edges = np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    uniq, count = np.unique(edges, axis=0, return_counts=True)
    boundary = {tuple(e) for e in uniq[count == 1]}
    sides = []
    for t in tri:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            if (min(a, b), max(a, b)) in boundary:
                sides += [[a, b, b + n], [a, b + n, a + n]]
    faces = np.vstack((tri[:, ::-1], tri + n, np.array(sides)))
    mesh = trimesh.Trimesh(verts, faces, process=True)
    trimesh.repair.fix_normals(mesh)
    return mesh


def make_stl() -> None:
    import trimesh

    xy, tri = _triangulate(_outline_mm(STL_TIP_SEGMENTS), [_hole_mm(STL_HOLE_SEGMENTS)])
    _extrude(xy, tri, T).export(HERE / "reed.stl")
    box_xy, box_tri = _triangulate(np.array([[0, 0], [10, 0], [10, 5], [0, 5]], float), [])
    a, b = _extrude(box_xy, box_tri, T), _extrude(box_xy + [20, 0], box_tri, T)
    trimesh.util.concatenate([a, b]).export(HERE / "two_bodies.stl")
    _extrude(box_xy, box_tri, T, tilt=0.05).export(HERE / "wedge.stl")


if __name__ == "__main__":
    make_step()
    make_dxf()
    make_stl()
