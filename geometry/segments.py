"""Boundary pieces of a planform: straight lines and circular arcs, chained into loops.

A *loop* is a tuple of :class:`Line` and :class:`Arc` pieces, each starting where the
previous one ends and the last ending where the first starts. Keeping arcs exact (rather
than a polygon) lets the area be computed in closed form and lets the mesher place boundary
nodes on the true curve, so meshed areas converge as the element size shrinks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: largest angle [rad] spanned by one chord when an arc is sampled into a polygon
SAMPLE_ANGLE_RAD = math.radians(2.0)


@dataclass(frozen=True)
class Line:
    """A straight piece from ``start`` to ``end`` (points in metres)."""

    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length_m(self) -> float:
        return math.dist(self.start, self.end)

    def area_term(self) -> float:
        """This piece's share of ``1/2 * closed integral (x dy - y dx)``."""
        (x0, y0), (x1, y1) = self.start, self.end
        return 0.5 * (x0 * y1 - x1 * y0)

    def sample(self) -> np.ndarray:
        """Points from the start up to (not including) the end."""
        return np.array([self.start], dtype=float)

    def transformed(self, rotation: np.ndarray, shift: np.ndarray, scale: float = 1.0) -> Line:
        return Line(_move(self.start, rotation, shift, scale), _move(self.end, rotation, shift,
                                                                     scale))

    def reversed(self) -> Line:
        return Line(self.end, self.start)


@dataclass(frozen=True)
class Arc:
    """A circular arc: centre, radius, start angle and signed sweep (CCW positive) [rad]."""

    center: tuple[float, float]
    radius: float
    start_angle: float
    sweep: float

    def point(self, angle: float) -> tuple[float, float]:
        cx, cy = self.center
        return (cx + self.radius * math.cos(angle), cy + self.radius * math.sin(angle))

    @property
    def start(self) -> tuple[float, float]:
        return self.point(self.start_angle)

    @property
    def end(self) -> tuple[float, float]:
        return self.point(self.start_angle + self.sweep)

    @property
    def mid(self) -> tuple[float, float]:
        return self.point(self.start_angle + self.sweep / 2)

    @property
    def length_m(self) -> float:
        return self.radius * abs(self.sweep)

    def area_term(self) -> float:
        (cx, cy), r = self.center, self.radius
        a0, a1 = self.start_angle, self.start_angle + self.sweep
        return 0.5 * (r * r * self.sweep + cx * r * (math.sin(a1) - math.sin(a0))
                      - cy * r * (math.cos(a1) - math.cos(a0)))

    def sample(self) -> np.ndarray:
        n = max(1, math.ceil(abs(self.sweep) / SAMPLE_ANGLE_RAD))
        angles = self.start_angle + self.sweep * np.arange(n) / n
        cx, cy = self.center
        return np.column_stack((cx + self.radius * np.cos(angles),
                                cy + self.radius * np.sin(angles)))

    def split(self, max_sweep: float) -> tuple[Arc, ...]:
        """Equal pieces each spanning at most ``max_sweep`` (gmsh needs arcs below pi)."""
        n = max(1, math.ceil(abs(self.sweep) / max_sweep - 1e-12))
        step = self.sweep / n
        return tuple(Arc(self.center, self.radius, self.start_angle + i * step, step)
                     for i in range(n))

    def transformed(self, rotation: np.ndarray, shift: np.ndarray, scale: float = 1.0) -> Arc:
        turn = math.atan2(rotation[1, 0], rotation[0, 0])
        return Arc(_move(self.center, rotation, shift, scale), self.radius * scale,
                   self.start_angle + turn, self.sweep)

    def reversed(self) -> Arc:
        return Arc(self.center, self.radius, self.start_angle + self.sweep, -self.sweep)


Segment = Line | Arc


def _move(p, rotation, shift, scale):
    q = rotation @ (np.asarray(p, dtype=float) * scale) + shift
    return (float(q[0]), float(q[1]))


def circle(center: tuple[float, float], radius: float) -> tuple[Arc, ...]:
    """A full circle as a CCW loop."""
    return (Arc((float(center[0]), float(center[1])), float(radius), 0.0, 2 * math.pi),)


def polygon_loop(points) -> tuple[Line, ...]:
    """A closed polygon (first point not repeated) as a loop of lines."""
    pts = [(float(x), float(y)) for x, y in np.asarray(points, dtype=float)]
    return tuple(Line(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts)))


def loop_area(loop) -> float:
    """Signed area enclosed by a loop (positive when CCW), exact for arcs."""
    return float(sum(s.area_term() for s in loop))


def loop_length(loop) -> float:
    return float(sum(s.length_m for s in loop))


def sample_loop(loop) -> np.ndarray:
    """The loop as an ``(n, 2)`` polygon (arcs sampled every 2 degrees at most)."""
    return np.vstack([s.sample() for s in loop])


def reverse_loop(loop) -> tuple:
    return tuple(s.reversed() for s in reversed(loop))


def transform_loop(loop, rotation: np.ndarray, shift: np.ndarray, scale: float = 1.0) -> tuple:
    """Points ``p`` map to ``rotation @ (scale p) + shift``."""
    return tuple(s.transformed(rotation, shift, scale) for s in loop)


def loop_gap(loop) -> float:
    """Largest distance between one piece's end and the next piece's start."""
    return max(math.dist(a.end, b.start) for a, b in zip(loop, loop[1:] + loop[:1], strict=True))


def _arc_extremes(arc: Arc) -> list[tuple[float, float]]:
    lo, hi = sorted((arc.start_angle, arc.start_angle + arc.sweep))
    first = math.ceil(lo / (math.pi / 2))
    return [arc.point(k * math.pi / 2) for k in range(first, math.floor(hi / (math.pi / 2)) + 1)]


def loop_bounds(loop) -> tuple[float, float, float, float]:
    """Exact ``(xmin, ymin, xmax, ymax)`` of a loop (arc extremes included)."""
    pts = [s.start for s in loop]
    for s in loop:
        if isinstance(s, Arc):
            pts += _arc_extremes(s)
    xy = np.asarray(pts)
    return (float(xy[:, 0].min()), float(xy[:, 1].min()), float(xy[:, 0].max()),
            float(xy[:, 1].max()))
