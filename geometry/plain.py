""":class:`ReedGeometry` and :class:`ReedMesh` as plain data (:mod:`reedcore.plain`) and back.

``*_to_plain`` returns a tree of numbers, strings, lists and numpy arrays; ``*_from_plain``
checks every field (type, shape, index range) before it builds the object, whose own
constructor then validates the geometry again. Used by the stage cache, which must not run
code when it reads an entry.
"""

from __future__ import annotations

import numpy as np

from geometry import segments as seg
from geometry.mesh import ReedMesh
from geometry.reed import Port, ReedGeometry
from reedcore import plain as p

__all__ = ["geometry_from_plain", "geometry_to_plain", "mesh_from_plain", "mesh_to_plain"]


def _piece_to_plain(piece) -> dict:
    if isinstance(piece, seg.Line):
        return {"line": [float(v) for v in (*piece.start, *piece.end)]}
    return {"arc": [float(v) for v in (*piece.center, piece.radius, piece.start_angle,
                                       piece.sweep)]}


def _piece_from_plain(tree, where):
    if isinstance(tree, dict) and set(tree) == {"line"}:
        x0, y0, x1, y1 = p.numbers(tree["line"], f"{where}.line", length=4)
        return seg.Line((x0, y0), (x1, y1))
    if isinstance(tree, dict) and set(tree) == {"arc"}:
        cx, cy, r, a0, sweep = p.numbers(tree["arc"], f"{where}.arc", length=5)
        return seg.Arc((cx, cy), r, a0, sweep)
    raise p.PlainDataError(f"{where}: expected a line or an arc")


def _loop_to_plain(loop):
    return None if loop is None else [_piece_to_plain(s) for s in loop]


def _loop_from_plain(tree, where):
    if tree is None:
        return None
    return tuple(_piece_from_plain(s, f"{where}[{i}]")
                 for i, s in enumerate(p.sequence(tree, where)))


def geometry_to_plain(g: ReedGeometry) -> dict:
    return {
        "outline_m": np.asarray(g.outline_m, dtype=float),
        "holes_m": [np.asarray(h, dtype=float) for h in g.holes_m],
        "thickness_m": float(g.thickness_m),
        "clamp_line_m": [float(v) for pt in g.clamp_line_m for v in pt],
        "ports": [[float(q.center_m[0]), float(q.center_m[1]), float(q.diameter_m),
                   float(q.seat_land_width_m)] for q in g.ports],
        "stop_lift_m": None if g.stop_lift_m is None else float(g.stop_lift_m),
        "source_file": g.source_file,
        "source_unit": g.source_unit,
        "outline_loop": _loop_to_plain(g.outline_loop),
        "hole_loops": None if g.hole_loops is None else [_loop_to_plain(h) for h in g.hole_loops],
    }


def geometry_from_plain(tree, where: str = "geometry") -> ReedGeometry:
    def f(name):
        return p.field(tree, name, where)

    holes = tuple(p.array(h, f"{where}.holes_m[{i}]", shape=(None, 2))
                  for i, h in enumerate(p.sequence(f("holes_m"), f"{where}.holes_m")))
    a, b, c, d = p.numbers(f("clamp_line_m"), f"{where}.clamp_line_m", length=4)
    ports = []
    for i, row in enumerate(p.sequence(f("ports"), f"{where}.ports")):
        cx, cy, dia, land = p.numbers(row, f"{where}.ports[{i}]", length=4)
        ports.append(Port((cx, cy), dia, land))
    if not ports:
        raise p.PlainDataError(f"{where}.ports: expected at least one port")
    hole_loops = f("hole_loops")
    if hole_loops is not None:
        hole_loops = tuple(_loop_from_plain(h, f"{where}.hole_loops[{i}]")
                           for i, h in enumerate(p.sequence(hole_loops, f"{where}.hole_loops")))
    return ReedGeometry(
        outline_m=p.array(f("outline_m"), f"{where}.outline_m", shape=(None, 2)),
        holes_m=holes,
        thickness_m=p.number(f("thickness_m"), f"{where}.thickness_m"),
        clamp_line_m=((a, b), (c, d)),
        ports=tuple(ports),
        stop_lift_m=p.number(f("stop_lift_m"), f"{where}.stop_lift_m", optional=True),
        source_file=p.string(f("source_file"), f"{where}.source_file", optional=True),
        source_unit=p.string(f("source_unit"), f"{where}.source_unit", optional=True),
        outline_loop=_loop_from_plain(f("outline_loop"), f"{where}.outline_loop"),
        hole_loops=hole_loops,
    )


def mesh_to_plain(m: ReedMesh) -> dict:
    return {
        "points_m": m.points_m, "triangles": m.triangles, "clamp_edges": m.clamp_edges,
        "port_triangles": m.port_triangles, "land_triangles": m.land_triangles,
        "port_center_node": int(m.port_center_node), "geometry": geometry_to_plain(m.geometry),
        "order": int(m.order), "triangles_p2": m.triangles_p2, "regions": m.regions,
        "port_center_nodes": [int(n) for n in m.port_center_nodes],
        "element_size_m": None if m.element_size_m is None else float(m.element_size_m),
        "refined_size_m": None if m.refined_size_m is None else float(m.refined_size_m),
    }


def mesh_from_plain(tree, where: str = "mesh") -> ReedMesh:
    def f(name):
        return p.field(tree, name, where)

    points = p.array(f("points_m"), f"{where}.points_m", shape=(None, 2))
    n_points = len(points)
    triangles = p.indices(f("triangles"), f"{where}.triangles", size=n_points, shape=(None, 3))
    n_tri = len(triangles)
    if n_tri == 0:
        raise p.PlainDataError(f"{where}.triangles: expected at least one triangle")
    order = p.integer(f("order"), f"{where}.order", minimum=1)
    if order not in (1, 2):
        raise p.PlainDataError(f"{where}.order: expected 1 or 2, got {order}")
    p2 = f("triangles_p2")
    p2 = None if p2 is None else p.indices(p2, f"{where}.triangles_p2", size=n_points,
                                           shape=(n_tri, 6))
    if order == 2 and p2 is None:
        raise p.PlainDataError(f"{where}.triangles_p2: missing for an order-2 mesh")
    regions = f("regions")
    regions = None if regions is None else p.array(regions, f"{where}.regions", kind="i",
                                                   shape=(n_tri,))
    centre = p.integer(f("port_center_node"), f"{where}.port_center_node", minimum=0)
    centres = tuple(p.integer(v, f"{where}.port_center_nodes[{i}]", minimum=0) for i, v in
                    enumerate(p.sequence(f("port_center_nodes"), f"{where}.port_center_nodes")))
    if max((centre, *centres)) >= n_points:
        raise p.PlainDataError(f"{where}: a port centre node is outside the mesh")
    return ReedMesh(
        points_m=points, triangles=triangles,
        clamp_edges=p.indices(f("clamp_edges"), f"{where}.clamp_edges", size=n_points,
                              shape=(None, 2)),
        port_triangles=p.indices(f("port_triangles"), f"{where}.port_triangles", size=n_tri,
                                 ndim=1),
        land_triangles=p.indices(f("land_triangles"), f"{where}.land_triangles", size=n_tri,
                                 ndim=1),
        port_center_node=centre, geometry=geometry_from_plain(f("geometry"), f"{where}.geometry"),
        order=order, triangles_p2=p2, regions=regions, port_center_nodes=centres,
        element_size_m=p.number(f("element_size_m"), f"{where}.element_size_m", optional=True),
        refined_size_m=p.number(f("refined_size_m"), f"{where}.refined_size_m", optional=True),
    )
