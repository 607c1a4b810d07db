"""STL reader through trimesh: a flat reed solid given as triangles, with no units.

STL carries no unit, so the caller must give it (``[*.reed] file_unit``) or the import
raises. The solid must be one closed body whose two largest coplanar facets are parallel and
equal, with the volume of a prism between them; the planform is the boundary of the lower
facet, so its arcs are the STL's facets (the facet error is the file's, not ours).
"""

from __future__ import annotations

import logging

import numpy as np

from geometry import segments as seg
from geometry.cad import UNITS_M, CadPlanform, register_reader
from geometry.cad._loops import chain, outer_and_holes
from geometry.cad._plane import basis, check_flat
from geometry.errors import GeometryError

logger = logging.getLogger(__name__)


@register_reader(".stl")
def read_stl(path, unit):
    if unit is None:
        raise GeometryError(f"{path}: missing units: STL files have none; give the file's unit "
                            "(file_unit = 'mm', 'm', ...)")
    import trimesh

    try:
        mesh = trimesh.load(str(path), file_type="stl", force="mesh", process=True)
    except Exception as exc:  # trimesh raises assorted errors on bad files
        raise GeometryError(f"{path}: cannot read STL file ({exc})") from None
    if len(mesh.faces) == 0:
        raise GeometryError(f"{path}: no triangles")
    mesh.apply_scale(UNITS_M[unit])
    bodies = mesh.split(only_watertight=False)
    if len(bodies) != 1:
        raise GeometryError(f"{path}: expected one solid body, found {len(bodies)}")
    if not mesh.is_watertight:
        raise GeometryError(f"{path}: not a closed solid (the triangles leave holes)")
    return _planform(mesh, path, unit)


def _planform(mesh, path, unit):
    if len(mesh.facets) < 2:
        raise GeometryError(f"{path}: non-flat solid: no two large plane faces")
    order = np.argsort(-mesh.facets_area)
    a, b = order[:2]
    na, nb = mesh.facets_normal[a], mesh.facets_normal[b]
    n, e1, e2 = basis(na)
    va = mesh.vertices[mesh.faces[mesh.facets[a][0]][0]]
    vb = mesh.vertices[mesh.faces[mesh.facets[b][0]][0]]
    thickness = abs((vb - va) @ n)
    check_flat(path, area_a=mesh.facets_area[a], area_b=mesh.facets_area[b], normal_a=na,
               normal_b=nb, thickness=thickness, volume=abs(mesh.volume))
    low = a if va @ n <= vb @ n else b
    xy = np.column_stack((mesh.vertices @ e1, mesh.vertices @ e2))
    edges = mesh.facets_boundary[low]
    pieces = [seg.Line(tuple(xy[i]), tuple(xy[j])) for i, j in edges]
    size = float(np.sqrt(mesh.facets_area[a]))
    loops = chain(pieces, [f"edge {i}-{j}" for i, j in edges], 1e-9 * size, str(path))
    outer, holes = outer_and_holes([_merge_collinear(lp) for lp in loops], str(path))
    return CadPlanform(outer, tuple(holes), unit, float(thickness))


def _merge_collinear(loop):
    """Join consecutive collinear edges (a triangulated straight side is one line)."""
    pts = [s.start for s in loop]
    keep = []
    for k, p in enumerate(pts):
        a, c = np.array(pts[k - 1]), np.array(pts[(k + 1) % len(pts)])
        u, v = np.array(p) - a, c - np.array(p)
        cross = u[0] * v[1] - u[1] * v[0]
        if abs(cross) > 1e-6 * np.linalg.norm(u) * np.linalg.norm(v) or u @ v < 0:
            keep.append(p)
    return seg.polygon_loop(keep)
