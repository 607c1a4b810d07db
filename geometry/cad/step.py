"""STEP (ISO 10303-21) reader through gmsh's OpenCASCADE kernel: a flat reed solid.

gmsh converts coordinates to metres on import (``Geometry.OCCTargetUnit = "M"``); the unit
the file declares is kept as metadata (read from its ``SI_UNIT`` / ``CONVERSION_BASED_UNIT``).
The two largest faces must be parallel planes of equal area, and the volume that of a prism
between them; the thickness is their distance, the planform is the lower face.
"""

from __future__ import annotations

import logging
import math
import re

import numpy as np

from geometry import segments as seg
from geometry.cad import CadPlanform, register_reader
from geometry.cad._loops import chain, outer_and_holes
from geometry.cad._plane import basis, check_flat
from geometry.errors import GeometryError

logger = logging.getLogger(__name__)

_PREFIX = {"": "m", "MILLI": "mm", "CENTI": "cm", "MICRO": "um"}
#: points per curve when a curve is neither a line nor a circle (B-spline, ellipse)
CURVE_SAMPLES = 400


def declared_unit(path) -> str | None:
    """The length unit a STEP file declares, as a case unit name, or None."""
    text = path.read_text("latin-1", errors="replace")
    m = re.search(r"SI_UNIT\s*\(\s*(?:\.(\w+)\.|\$)\s*,\s*\.METRE\.\s*\)", text)
    if m:
        return _PREFIX.get(m.group(1) or "", None)
    m = re.search(r"CONVERSION_BASED_UNIT\s*\(\s*'(\w+)'", text)
    if m and m.group(1).upper() in ("INCH", "IN"):
        return "in"
    if m and m.group(1).upper() in ("FOOT", "FT"):
        return "ft"
    return None


@register_reader(".step", ".stp")
def read_step(path, unit):
    file_unit = declared_unit(path)
    if file_unit is None:
        raise GeometryError(f"{path}: missing units: no length unit declared in the STEP file")
    if unit is not None and unit != file_unit:
        logger.warning("%s: the file declares %s; file_unit %s is ignored", path, file_unit, unit)
    import gmsh

    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setString("Geometry.OCCTargetUnit", "M")
        try:
            gmsh.model.occ.importShapes(str(path))
        except Exception as exc:
            raise GeometryError(f"{path}: cannot read STEP file ({exc})") from None
        gmsh.model.occ.synchronize()
        return _planform(gmsh, path, file_unit)
    finally:
        gmsh.finalize()


def _planform(gmsh, path, file_unit):
    vols = gmsh.model.getEntities(3)
    if len(vols) != 1:
        raise GeometryError(f"{path}: expected one solid body, found {len(vols)} (multi-body "
                            "or surface-only files are not a reed)")
    faces = [t for _, t in gmsh.model.getBoundary(vols, oriented=False)]
    occ = gmsh.model.occ
    areas = {f: occ.getMass(2, f) for f in faces}
    a, b = sorted(faces, key=lambda f: -areas[f])[:2]
    for f in (a, b):
        if gmsh.model.getType(2, f) != "Plane":
            raise GeometryError(f"{path}: non-flat solid: face {f} is a "
                                f"{gmsh.model.getType(2, f)}, not a plane")
    na, nb = _normal(gmsh, a), _normal(gmsh, b)
    n, e1, e2 = basis(na)
    ca, cb = np.array(occ.getCenterOfMass(2, a)), np.array(occ.getCenterOfMass(2, b))
    thickness = abs((cb - ca) @ n)
    check_flat(path, area_a=areas[a], area_b=areas[b], normal_a=na, normal_b=nb,
               thickness=thickness, volume=occ.getMass(*vols[0]))
    low = a if ca @ n <= cb @ n else b
    pieces, labels = [], []
    for _, c in gmsh.model.getBoundary([(2, low)], oriented=False):
        new = _curve(gmsh, abs(c), e1, e2)
        pieces += new
        labels += [f"curve {abs(c)}"] * len(new)
    size = math.sqrt(areas[a])
    outer, holes = outer_and_holes(chain(pieces, labels, 1e-6 * size, str(path)), str(path))
    return CadPlanform(outer, tuple(holes), file_unit, thickness)


def _normal(gmsh, face):
    lo, hi = gmsh.model.getParametrizationBounds(2, face)
    mid = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2]
    return np.array(gmsh.model.getNormal(face, mid))


def _curve(gmsh, c, e1, e2):
    (t0,), (t1,) = gmsh.model.getParametrizationBounds(1, c)
    kind = gmsh.model.getType(1, c)
    n = 2 if kind == "Line" else 3 if kind == "Circle" else CURVE_SAMPLES
    xyz = np.array(gmsh.model.getValue(1, c, list(np.linspace(t0, t1, n)))).reshape(-1, 3)
    pts = np.column_stack((xyz @ e1, xyz @ e2))
    if kind == "Line":
        return [seg.Line(tuple(pts[0]), tuple(pts[1]))]
    if kind == "Circle":
        return [_arc_through(pts[0], pts[1], pts[2], gmsh, c, t0, t1, e1, e2)]
    return [seg.Line(tuple(p), tuple(q)) for p, q in zip(pts[:-1], pts[1:], strict=True)]


def _arc_through(p0, pm, p1, gmsh, c, t0, t1, e1, e2):
    """The arc from p0 through pm to p1 (a full circle when p0 == p1)."""
    if np.linalg.norm(p1 - p0) < 1e-9 * np.linalg.norm(pm - p0):
        q = np.array(gmsh.model.getValue(1, c, [t0 + (t1 - t0) / 4])).reshape(3)
        pm, p1 = np.array([q @ e1, q @ e2]), pm  # pm was the opposite point
        center = (p0 + p1) / 2
        turn = _angle(pm - center) - _angle(p0 - center)
        sweep = math.copysign(2 * math.pi, math.remainder(turn, 2 * math.pi))
        return seg.Arc(tuple(center), float(np.linalg.norm(p0 - center)), _angle(p0 - center),
                       sweep)
    center = _circumcentre(p0, pm, p1)
    a0, am, a1 = (_angle(p - center) for p in (p0, pm, p1))
    half = math.remainder(am - a0, 2 * math.pi)
    sweep = half + math.remainder(a1 - am, 2 * math.pi)
    return seg.Arc(tuple(center), float(np.linalg.norm(p0 - center)), a0, sweep)


def _angle(v):
    return math.atan2(v[1], v[0])


def _circumcentre(a, b, c):
    d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    sa, sb, sc = a @ a, b @ b, c @ c
    return np.array([(sa * (b[1] - c[1]) + sb * (c[1] - a[1]) + sc * (a[1] - b[1])) / d,
                     (sa * (c[0] - b[0]) + sb * (a[0] - c[0]) + sc * (b[0] - a[0])) / d])
