"""DXF reader through ezdxf: the reed planform as a drawing (no thickness).

Units from the header variable ``$INSUNITS`` (1 in, 2 ft, 4 mm, 5 cm, 6 m, 13 um); when it is
0 or absent the caller's unit is needed. Layer convention (names case-insensitive):

- ``OUTLINE``: the closed outline (LINE, ARC, CIRCLE, LWPOLYLINE/POLYLINE with bulges, SPLINE,
  ELLIPSE, in any order and direction);
- ``HOLES``: closed inner boundaries (rivet holes ...);
- ``CLAMP``: one LINE on the clamped edge (optional; the case's clamp line wins);
- ``PORT``: a CIRCLE for the port (optional, informative only: the port comes from the case).

Without an ``OUTLINE`` layer every entity except those on ``CLAMP`` and ``PORT`` is used: the
largest closed loop is the outline, loops inside it are holes. Arcs and bulges stay exact;
splines and ellipses are flattened to a chord error of 1e-6 of the drawing's size.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from geometry import segments as seg
from geometry.cad import UNITS_M, CadPlanform, register_reader
from geometry.cad._loops import chain, outer_and_holes
from geometry.errors import GeometryError

logger = logging.getLogger(__name__)

#: $INSUNITS code -> case unit name
INSUNITS = {1: "in", 2: "ft", 4: "mm", 5: "cm", 6: "m", 13: "um"}
OUTLINE, HOLES, CLAMP, PORT = "OUTLINE", "HOLES", "CLAMP", "PORT"


@register_reader(".dxf")
def read_dxf(path, unit):
    import ezdxf

    try:
        doc = ezdxf.readfile(str(path))
    except (OSError, ezdxf.DXFError) as exc:
        raise GeometryError(f"{path}: cannot read DXF file ({exc})") from None
    file_unit = _unit(doc, unit, path)
    scale = UNITS_M[file_unit]
    msp = doc.modelspace()
    layers = {e.dxf.layer.upper() for e in msp}
    use = ({OUTLINE, HOLES} if OUTLINE in layers
           else {n for n in layers if n not in (CLAMP, PORT)})
    pieces, labels, loops = [], [], []
    for e in msp:
        if e.dxf.layer.upper() in use:
            _entity(e, scale, pieces, labels, loops, path)
    if not pieces and not loops:
        raise GeometryError(f"{path}: no outline entities (expected layer {OUTLINE} or "
                            "LINE/ARC/POLYLINE/CIRCLE/SPLINE entities)")
    size = _size(pieces, loops)
    loops += chain(pieces, labels, 1e-6 * size, str(path))
    outer, holes = outer_and_holes(loops, str(path))
    return CadPlanform(outer, tuple(holes), file_unit, None, _clamp(msp, scale, path))


def _unit(doc, unit, path):
    code = int(doc.header.get("$INSUNITS", 0))
    if code == 0:
        if unit is None:
            raise GeometryError(f"{path}: missing units: $INSUNITS is unset; give the file's "
                                "unit (file_unit)")
        return unit
    if code not in INSUNITS:
        raise GeometryError(f"{path}: unsupported $INSUNITS = {code} (supported: "
                            f"{', '.join(f'{k} {v}' for k, v in INSUNITS.items())})")
    if unit is not None and unit != INSUNITS[code]:
        logger.warning("%s: $INSUNITS says %s; file_unit %s is ignored", path, INSUNITS[code],
                       unit)
    return INSUNITS[code]


def _size(pieces, loops):
    pts = [p.start for p in pieces] + [s.start for lp in loops for s in lp]
    pts += [(lp[0].center[0] + lp[0].radius, lp[0].center[1]) for lp in loops]
    xy = np.asarray(pts)
    return float(np.ptp(xy, axis=0).max()) or 1.0


def _xy(v, scale):
    return (float(v[0]) * scale, float(v[1]) * scale)


def _entity(e, scale, pieces, labels, loops, path):
    kind, label = e.dxftype(), f"{e.dxftype()} #{e.dxf.handle}"
    if hasattr(e.dxf, "extrusion") and not np.allclose(tuple(e.dxf.extrusion), (0, 0, 1)):
        raise GeometryError(f"{path}: {label}: not drawn in the XY plane (extrusion "
                            f"{tuple(e.dxf.extrusion)})")
    if kind == "LINE":
        new = [seg.Line(_xy(e.dxf.start, scale), _xy(e.dxf.end, scale))]
    elif kind == "ARC":
        a0 = math.radians(e.dxf.start_angle)
        sweep = math.radians((e.dxf.end_angle - e.dxf.start_angle) % 360) or 2 * math.pi
        new = [seg.Arc(_xy(e.dxf.center, scale), e.dxf.radius * scale, a0, sweep)]
    elif kind == "CIRCLE":
        loops.append(seg.circle(_xy(e.dxf.center, scale), e.dxf.radius * scale))
        return
    elif kind in ("LWPOLYLINE", "POLYLINE"):
        new = _polyline(e, scale, label, path)
    elif kind in ("SPLINE", "ELLIPSE"):
        new = _flattened(e, scale)
    else:
        logger.info("%s: %s ignored (not outline geometry)", path, label)
        return
    pieces += new
    labels += [label] * len(new)


def _polyline(e, scale, label, path):
    if e.dxftype() == "LWPOLYLINE":
        verts = [(x, y, b) for x, y, b in e.get_points("xyb")]
    else:
        if e.is_3d_polyline or e.is_poly_face_mesh or e.is_polygon_mesh:
            raise GeometryError(f"{path}: {label}: 3D polylines and meshes are not outlines")
        verts = [(v.dxf.location[0], v.dxf.location[1], v.dxf.bulge) for v in e.vertices]
    n = len(verts) if e.closed else len(verts) - 1
    out = []
    for i in range(n):
        (x0, y0, b), (x1, y1, _) = verts[i], verts[(i + 1) % len(verts)]
        p0, p1 = (x0 * scale, y0 * scale), (x1 * scale, y1 * scale)
        if math.dist(p0, p1) == 0:
            continue
        out.append(seg.Line(p0, p1) if abs(b) < 1e-12 else _bulge_arc(p0, p1, b))
    return out


def _bulge_arc(p0, p1, bulge):
    """Arc from p0 to p1 with DXF bulge ``tan(sweep / 4)`` (positive: CCW)."""
    sweep = 4 * math.atan(bulge)
    chord = math.dist(p0, p1)
    radius = chord / (2 * abs(math.sin(sweep / 2)))
    mx, my = (p0[0] + p1[0]) / 2, (p0[1] + p1[1]) / 2
    ux, uy = (p1[0] - p0[0]) / chord, (p1[1] - p0[1]) / chord
    offset = radius * math.cos(sweep / 2) * math.copysign(1, bulge)  # centre left of chord
    cx, cy = mx - uy * offset, my + ux * offset
    return seg.Arc((cx, cy), radius, math.atan2(p0[1] - cy, p0[0] - cx), sweep)


def _flattened(e, scale):
    from ezdxf import path as dxfpath

    p = dxfpath.make_path(e)
    box = np.array([tuple(v)[:2] for v in p.control_vertices()])
    size = float(np.ptp(box, axis=0).max()) if len(box) else 1.0
    pts = [_xy(v, scale) for v in p.flattening(1e-6 * size)]
    return [seg.Line(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True)
            if math.dist(a, b) > 0]


def _clamp(msp, scale, path):
    lines = [e for e in msp if e.dxf.layer.upper() == CLAMP and e.dxftype() == "LINE"]
    if not lines:
        return None
    if len(lines) > 1:
        raise GeometryError(f"{path}: layer {CLAMP}: expected one LINE, found {len(lines)}")
    return (_xy(lines[0].dxf.start, scale), _xy(lines[0].dxf.end, scale))
