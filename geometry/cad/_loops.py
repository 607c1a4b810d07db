"""Chain loose outline pieces (from a CAD file) into closed loops, outer first."""

from __future__ import annotations

import math

from geometry import segments as seg
from geometry.errors import GeometryError


def chain(pieces, labels, tol: float, source: str) -> list[tuple]:
    """Closed loops from pieces given in any order and direction.

    ``labels[i]`` names piece ``i`` in errors (e.g. "LINE #2F"). A full circle is a loop by
    itself. Raises :class:`GeometryError` naming the piece at an open end.
    """
    loops, todo = [], list(range(len(pieces)))
    while todo:
        i = todo.pop(0)
        loop, first, names = [pieces[i]], pieces[i].start, [labels[i]]
        while math.dist(loop[-1].end, first) > tol:
            j = _next(pieces, todo, loop[-1].end, tol)
            if j is None:
                x, y = loop[-1].end
                raise GeometryError(f"{source}: open outline: nothing continues {names[-1]} "
                                    f"at ({x:.6g}, {y:.6g}) (file frame, metres)")
            todo.remove(j)
            p = pieces[j]
            loop.append(p if math.dist(p.start, loop[-1].end) <= tol else p.reversed())
            names.append(labels[j])
        loops.append(_snap(tuple(loop)))
    return loops


def _next(pieces, todo, point, tol):
    best, best_d = None, tol
    for j in todo:
        d = min(math.dist(pieces[j].start, point), math.dist(pieces[j].end, point))
        if d <= best_d:
            best, best_d = j, d
    return best


def _snap(loop):
    """Make each line start exactly where the previous piece ends (arcs stay exact)."""
    out = list(loop)
    for k in range(len(out)):
        if isinstance(out[k], seg.Line):
            out[k] = seg.Line(out[k - 1].end, out[k].end)
    return tuple(out)


def outer_and_holes(loops, source: str):
    """The loop of largest area is the outline (made CCW); the others are holes (made CW)."""
    if not loops:
        raise GeometryError(f"{source}: no outline found")
    loops = sorted(loops, key=lambda lp: -abs(seg.loop_area(lp)))
    outer = loops[0] if seg.loop_area(loops[0]) > 0 else seg.reverse_loop(loops[0])
    holes = [lp if seg.loop_area(lp) < 0 else seg.reverse_loop(lp) for lp in loops[1:]]
    from shapely.geometry import Point, Polygon

    poly = Polygon(seg.sample_loop(outer))
    for k, h in enumerate(holes):
        if not poly.contains(Point(h[0].start)):
            raise GeometryError(f"{source}: {len(loops)} separate outlines (loop {k + 2} is not "
                                "inside the largest); expected one reed, one body")
    return outer, holes
