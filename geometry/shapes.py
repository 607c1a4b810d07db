"""Parametric reed planforms, one registered builder per shape name.

Every shape is drawn in the reed frame: clamp line ``x = 0``, reed axis ``y = 0``, tip at
``x = free_length_m``. A new shape is one function decorated with :func:`register_shape`.

- ``rectangle``: ``free_length_m`` by ``width_m``.
- ``tongue``: straight sides and a semicircular tip of radius ``width_m / 2``.
- ``necked_tongue``: a tongue whose first ``neck_length_m`` is ``neck_width_m`` wide; the
  shoulders are square steps whose concave (inner) corners are rounded with
  ``fillet_radius_m`` (the stress-raising corners); the convex corners stay sharp. A fillet
  below 1e-6 of the width is a sharp corner.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from geometry import segments as seg
from geometry.errors import GeometryError
from geometry.reed import GEOMETRY_RTOL, Port, ReedGeometry

SHAPES: dict[str, Callable] = {}


def register_shape(name: str):
    """Decorator: register a planform builder ``f(**dimensions) -> outline loop``."""

    def deco(func):
        SHAPES[name] = func
        return func

    return deco


def _positive(**values):
    for name, v in values.items():
        if v is None or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
            raise GeometryError(f"reed {name}: expected a number > 0, got {v!r}")


@register_shape("rectangle")
def _rectangle(*, free_length_m, width_m, **_):
    _positive(free_length_m=free_length_m, width_m=width_m)
    h = width_m / 2
    return seg.polygon_loop([(0, -h), (free_length_m, -h), (free_length_m, h), (0, h)])


def _tip_start(free_length_m, width_m):
    xt = free_length_m - width_m / 2
    if xt <= 0:
        raise GeometryError(f"reed free_length_m: expected more than width_m / 2 "
                            f"({width_m / 2!r} m) for a round tip, got {free_length_m!r}")
    return xt


@register_shape("tongue")
def _tongue(*, free_length_m, width_m, **_):
    _positive(free_length_m=free_length_m, width_m=width_m)
    h, xt = width_m / 2, _tip_start(free_length_m, width_m)
    return (seg.Line((0.0, -h), (xt, -h)),
            seg.Arc((xt, 0.0), h, -math.pi / 2, math.pi),
            seg.Line((xt, h), (0.0, h)),
            seg.Line((0.0, h), (0.0, -h)))


@register_shape("necked_tongue")
def _necked_tongue(*, free_length_m, width_m, neck_width_m=None, neck_length_m=None,
                   fillet_radius_m=0.0, **_):
    _positive(free_length_m=free_length_m, width_m=width_m, neck_width_m=neck_width_m,
              neck_length_m=neck_length_m)
    h, xt = width_m / 2, _tip_start(free_length_m, width_m)
    hn, ln, rf = neck_width_m / 2, neck_length_m, float(fillet_radius_m or 0.0)
    if hn >= h:
        raise GeometryError(f"reed neck_width_m: expected less than width_m ({width_m!r}), "
                            f"got {neck_width_m!r}")
    if ln >= xt:
        raise GeometryError(f"reed neck_length_m: expected less than the start of the tip "
                            f"(free_length_m - width_m / 2 = {xt!r}), got {neck_length_m!r}")
    if not (math.isfinite(rf) and 0 <= rf < min(ln, h - hn)):
        raise GeometryError(f"reed fillet_radius_m: expected 0 <= r < min(neck_length_m, "
                            f"(width_m - neck_width_m) / 2) = {min(ln, h - hn)!r}, got {rf!r}")
    if rf < GEOMETRY_RTOL * width_m:  # a fillet below the geometric tolerance is a sharp corner
        rf = 0.0
    lower = _shoulder(hn, h, ln, rf)  # from the clamp to the full width, lower side (y < 0)
    upper = _shoulder_upper(hn, h, ln, rf)
    return (*lower, seg.Line((ln, -h), (xt, -h)), seg.Arc((xt, 0.0), h, -math.pi / 2, math.pi),
            seg.Line((xt, h), (ln, h)), *upper, seg.Line((0.0, hn), (0.0, -hn)))


def _shoulder(hn, h, ln, rf):
    """Lower side: neck edge, filleted concave corner, step out to the full width."""
    if rf == 0:
        return (seg.Line((0.0, -hn), (ln, -hn)), seg.Line((ln, -hn), (ln, -h)))
    # concave corner at (ln, -hn): the arc centre is outside the material at (ln-rf, -hn-rf)
    return (seg.Line((0.0, -hn), (ln - rf, -hn)),
            seg.Arc((ln - rf, -hn - rf), rf, math.pi / 2, -math.pi / 2),
            seg.Line((ln, -hn - rf), (ln, -h)))


def _shoulder_upper(hn, h, ln, rf):
    """Upper side, from the full width back to the neck edge and the clamp."""
    if rf == 0:
        return (seg.Line((ln, h), (ln, hn)), seg.Line((ln, hn), (0.0, hn)))
    return (seg.Line((ln, h), (ln, hn + rf)),
            seg.Arc((ln - rf, hn + rf), rf, 0.0, -math.pi / 2),
            seg.Line((ln - rf, hn), (0.0, hn)))


def reed_geometry(shape: str, *, free_length_m, width_m, thickness_m, port: Port,
                  stop_lift_m=None, neck_width_m=None, neck_length_m=None, fillet_radius_m=0.0,
                  holes=()) -> ReedGeometry:
    """A parametric reed (see the module doc for the shapes); clamp line ``x = 0``.

    ``holes``: circles ``(x, y, radius)`` or ``(n, 2)`` polygons in the reed frame [m].
    """
    try:
        build = SHAPES[shape]
    except (KeyError, TypeError):
        raise GeometryError(f"reed shape: unknown {shape!r} (known: {', '.join(SHAPES)})") from None
    loop = build(free_length_m=free_length_m, width_m=width_m, neck_width_m=neck_width_m,
                 neck_length_m=neck_length_m, fillet_radius_m=fillet_radius_m)
    clamp = [s for s in loop if isinstance(s, seg.Line) and s.start[0] == 0 == s.end[0]][0]
    return ReedGeometry.from_loops(
        loop, tuple(_hole_loop(h, i) for i, h in enumerate(holes)), thickness_m=thickness_m,
        clamp_line_m=(clamp.end, clamp.start), ports=(port,), stop_lift_m=stop_lift_m)


def _hole_loop(hole, i):
    arr = np.asarray(hole, dtype=float)
    if arr.shape == (3,):
        if not arr[2] > 0:
            raise GeometryError(f"hole {i + 1}: expected a radius > 0, got {arr[2]!r}")
        return seg.reverse_loop(seg.circle((arr[0], arr[1]), arr[2]))
    if arr.ndim == 2 and arr.shape[1] == 2 and len(arr) >= 3:
        loop = seg.polygon_loop(arr)
        return seg.reverse_loop(loop) if seg.loop_area(loop) > 0 else loop
    raise GeometryError(f"hole {i + 1}: expected (x, y, radius) or an (n, 2) polygon")
