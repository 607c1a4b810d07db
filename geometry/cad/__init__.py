"""CAD import: a registry of readers by file suffix, and the move into the reed frame.

Each reader turns a file into a :class:`CadPlanform` (outline and hole loops in the file's own
frame, already in metres; the thickness for solids). :func:`read_cad` then places it in the
reed frame:

- **clamp line**: the two points given (``clamp_line``, in the file's units), else the DXF
  ``CLAMP`` layer, else the straight outline edge(s) at the planform's smallest ``x`` (the
  default convention: draw the reed along +x with its clamped edge at the left);
- **frame**: ``x`` perpendicular to the clamp line, pointing into the reed; ``y`` along it,
  right-handed; the origin at the middle of the clamped edge (the outline part on the line).

The port is not taken from the CAD; it is given in the reed frame.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geometry import segments as seg
from geometry.errors import GeometryError
from geometry.reed import GEOMETRY_RTOL, Port, ReedGeometry
from reedcore.units import LENGTH_UNITS_M

logger = logging.getLogger(__name__)

#: metres per unit for the unit names of the case (``[*.reed] file_unit``)
UNITS_M = LENGTH_UNITS_M  # metres per unit (reedcore.units)


@dataclass(frozen=True)
class CadPlanform:
    """What a reader finds: loops in the file frame [m], thickness [m] if a solid, unit."""

    outer: tuple
    holes: tuple
    unit: str
    thickness_m: float | None = None
    clamp_line_m: tuple | None = None  # from the file (DXF CLAMP layer), metres, file frame


READERS: dict[str, Callable] = {}


def register_reader(*suffixes: str):
    """Decorator: ``reader(path: Path, unit: str | None) -> CadPlanform`` for these suffixes."""

    def deco(func):
        for s in suffixes:
            READERS[s.lower()] = func
        return func

    return deco


def unit_scale(unit: str | None, source: str) -> float:
    if unit not in UNITS_M:
        raise GeometryError(f"{source}: unknown unit {unit!r} (known: {', '.join(UNITS_M)})")
    return UNITS_M[unit]


def read_cad(path, *, unit: str | None = None, clamp_line=None, port: Port,
             stop_lift_m: float | None = None, thickness_m: float | None = None) -> ReedGeometry:
    """Read a reed planform from STEP/STP, STL or DXF and place it in the reed frame.

    ``unit`` is used only when the file has none (STL; DXF without ``$INSUNITS``).
    ``clamp_line``: two points ``((x1, y1), (x2, y2))`` in the file's units and frame.
    ``thickness_m`` is needed for DXF (a drawing has none); for a solid the file's thickness
    is used, and a different ``thickness_m`` is logged as a warning.
    """
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise GeometryError(f"{path}: unknown CAD file suffix {path.suffix!r} (known: "
                            f"{', '.join(sorted(READERS))})")
    if not path.is_file():
        raise GeometryError(f"{path}: file not found")
    if unit is not None:
        unit_scale(unit, str(path))
    cad = reader(path, unit)
    thickness = _thickness(cad, thickness_m, path)
    scale = UNITS_M[cad.unit]
    clamp = None if clamp_line is None else np.asarray(clamp_line, dtype=float) * scale
    if clamp is not None and clamp.shape != (2, 2):
        raise GeometryError(f"{path}: clamp line: expected two points ((x1, y1), (x2, y2))")
    if clamp is None and cad.clamp_line_m is not None:
        clamp = np.asarray(cad.clamp_line_m, dtype=float)
    rotation, shift, clamp_m = _reed_frame(cad.outer, clamp, path)
    outer = seg.transform_loop(cad.outer, rotation, shift)
    holes = tuple(seg.transform_loop(h, rotation, shift) for h in cad.holes)
    try:
        return ReedGeometry.from_loops(
            outer, holes, thickness_m=thickness, clamp_line_m=clamp_m, ports=(port,),
            stop_lift_m=stop_lift_m, source_file=str(path), source_unit=cad.unit)
    except GeometryError as exc:
        raise GeometryError(f"{path}: {exc} (reed frame)") from None


def _thickness(cad: CadPlanform, thickness_m, path) -> float:
    if cad.thickness_m is None:
        if thickness_m is None:
            raise GeometryError(f"{path}: a drawing has no thickness; give thickness_m")
        return thickness_m
    if thickness_m is not None and not math.isclose(thickness_m, cad.thickness_m, rel_tol=1e-3):
        logger.warning("%s: thickness %.6g m from the file is used, not %.6g m", path,
                       cad.thickness_m, thickness_m)
    return cad.thickness_m


def _reed_frame(outer, clamp, path):
    """Rotation, shift (reed = R file + shift) and the clamp edge ends in the reed frame."""
    x0, y0, x1, y1 = seg.loop_bounds(outer)
    tol = GEOMETRY_RTOL * max(x1 - x0, y1 - y0)
    if clamp is None:
        a, b = np.array([x0, 0.0]), np.array([x0, 1.0])
    else:
        a, b = clamp
        if np.linalg.norm(b - a) <= tol:
            raise GeometryError(f"{path}: clamp line: the two points coincide")
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([t[1], -t[0]])
    centroid = seg.sample_loop(outer).mean(axis=0)
    if (centroid - a) @ n < 0:
        n = -n
    t = np.array([-n[1], n[0]])
    def off(p):
        return abs((np.array(p) - a) @ n)

    on_line = [s for s in outer if isinstance(s, seg.Line) and s.length_m > tol
               and off(s.start) <= tol and off(s.end) <= tol]
    if not on_line:
        where = "at the smallest x" if clamp is None else f"on the line {clamp.tolist()} m"
        raise GeometryError(f"{path}: clamp line not on the outline: no straight outline edge "
                            f"{where}" + ("; give the clamp line's two points" if clamp is None
                                          else ""))
    along = [(np.array(p) - a) @ t for s in on_line for p in (s.start, s.end)]
    lo, hi = min(along), max(along)
    origin = a + t * (lo + hi) / 2
    rotation = np.vstack((n, t))
    shift = -rotation @ origin
    half = (hi - lo) / 2
    return rotation, shift, ((0.0, -half), (0.0, half))


# register the readers (each module decorates its reader)
from geometry.cad import dxf, step, stl  # noqa: E402, F401

__all__ = ["READERS", "UNITS_M", "CadPlanform", "read_cad", "register_reader"]
