"""The reed planform, its clamp line, the port(s) beneath it, and the stop: :class:`ReedGeometry`.

Frame (the *reed frame*): ``x`` along the reed from the clamp line (the clamp line is
``x = 0``, the free reed is ``x >= 0``), ``y`` across it; the reed axis is ``y = 0`` for the
parametric shapes. All lengths in metres. The outline is stored both as a polygon
(``outline_m``, arcs sampled every 2 degrees at most) and, when known, as exact pieces (lines
and arcs, ``outline_loop``), which the area and the mesher use.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from geometry import segments as seg
from geometry.errors import GeometryError

#: relative tolerance (of the reed's size) for "on the line", "inside", "closed"
GEOMETRY_RTOL = 1e-6


@dataclass(frozen=True)
class Port:
    """A round port beneath the reed, in the reed frame, with its seat land ring."""

    center_m: tuple[float, float]
    diameter_m: float
    seat_land_width_m: float = 0.0

    def __post_init__(self):
        cx, cy = (float(v) for v in self.center_m)
        object.__setattr__(self, "center_m", (cx, cy))
        if not (math.isfinite(cx) and math.isfinite(cy)):
            raise GeometryError(f"port centre: expected finite coordinates, got {self.center_m}")
        if not (math.isfinite(self.diameter_m) and self.diameter_m > 0):
            raise GeometryError(f"port diameter_m: expected a number > 0, got {self.diameter_m!r}")
        if not (math.isfinite(self.seat_land_width_m) and self.seat_land_width_m >= 0):
            raise GeometryError("port seat_land_width_m: expected a number >= 0, got "
                                f"{self.seat_land_width_m!r}")

    @property
    def radius_m(self) -> float:
        return self.diameter_m / 2

    @property
    def area_m2(self) -> float:
        return math.pi * self.diameter_m ** 2 / 4


def _as_loop(loop, what):
    if loop is None:
        return None
    loop = tuple(loop)
    if not loop or not all(isinstance(s, seg.Line | seg.Arc) for s in loop):
        raise GeometryError(f"{what}: expected a loop of Line/Arc pieces")
    return loop


@dataclass(frozen=True, eq=False)
class ReedGeometry:
    """A flat reed: planform (with holes), thickness, clamp line, ports, stop; SI units."""

    outline_m: np.ndarray
    holes_m: tuple[np.ndarray, ...]
    thickness_m: float
    clamp_line_m: tuple[tuple[float, float], tuple[float, float]]
    ports: tuple[Port, ...]
    stop_lift_m: float | None = None
    source_file: str | None = None
    source_unit: str | None = None
    #: exact outline pieces (Line/Arc), CCW; None: the polygon ``outline_m`` is exact
    outline_loop: tuple | None = field(default=None, repr=False)
    #: exact hole pieces, one loop per hole (CW); None: the polygons ``holes_m`` are exact
    hole_loops: tuple | None = field(default=None, repr=False)

    def __post_init__(self):
        _normalise(self)
        _validate(self)

    @classmethod
    def from_loops(cls, outline_loop, hole_loops=(), **kwargs) -> ReedGeometry:
        """Build from exact pieces; the polygons are sampled from them."""
        outline_loop = _as_loop(outline_loop, "outline")
        hole_loops = tuple(_as_loop(h, "hole") for h in hole_loops)
        return cls(seg.sample_loop(outline_loop), tuple(seg.sample_loop(h) for h in hole_loops),
                   outline_loop=outline_loop, hole_loops=hole_loops, **kwargs)

    # -- exact loops (polygon loops when no exact pieces were given)
    @cached_property
    def outer_loop(self) -> tuple:
        return self.outline_loop or seg.polygon_loop(self.outline_m)

    @cached_property
    def inner_loops(self) -> tuple:
        if self.hole_loops is not None:
            return self.hole_loops
        return tuple(seg.polygon_loop(h) for h in self.holes_m)

    # -- derived quantities
    @cached_property
    def area_m2(self) -> float:
        """Planform area (outline minus holes), exact for arcs."""
        return seg.loop_area(self.outer_loop) - sum(abs(seg.loop_area(h))
                                                    for h in self.inner_loops)

    @cached_property
    def perimeter_m(self) -> float:
        """Length of the outer outline (holes not included)."""
        return seg.loop_length(self.outer_loop)

    @cached_property
    def bounds_m(self) -> tuple[float, float, float, float]:
        return seg.loop_bounds(self.outer_loop)

    @cached_property
    def free_length_m(self) -> float:
        return self.bounds_m[2]

    @cached_property
    def width_m(self) -> float:
        return self.bounds_m[3] - self.bounds_m[1]

    @property
    def port(self) -> Port:
        return self.ports[0]

    @cached_property
    def clamp_length_m(self) -> float:
        """Length of the outline lying on the clamp line (the clamped edge)."""
        return sum(s.length_m for s in clamp_pieces(self))

    @cached_property
    def digest(self) -> str:
        """SHA-256 of the geometry's numbers (for cache keys and flow-table metadata)."""
        h = hashlib.sha256()
        for arr in (self.outline_m, *self.holes_m):
            h.update(np.ascontiguousarray(arr).tobytes())
        h.update(repr((self.thickness_m, self.clamp_line_m, self.ports, self.stop_lift_m,
                       self.outline_loop, self.hole_loops)).encode())
        return h.hexdigest()

    @property
    def scale_m(self) -> float:
        """The reed's size (largest extent), for relative tolerances."""
        x0, y0, x1, y1 = self.bounds_m
        return max(x1 - x0, y1 - y0)


def clamp_pieces(geometry: ReedGeometry) -> list:
    """Straight outline pieces lying on the clamp line ``x = 0``."""
    tol = GEOMETRY_RTOL * geometry.scale_m
    return [s for s in geometry.outer_loop if isinstance(s, seg.Line)
            and abs(s.start[0]) <= tol and abs(s.end[0]) <= tol and s.length_m > tol]


def _normalise(g: ReedGeometry) -> None:
    outline = np.array(g.outline_m, dtype=float)
    if outline.ndim != 2 or outline.shape[1] != 2 or len(outline) < 3:
        raise GeometryError(f"outline: expected an (n >= 3, 2) array, got shape {outline.shape}")
    if not np.isfinite(outline).all():
        raise GeometryError("outline: expected finite coordinates")
    if np.allclose(outline[0], outline[-1]) and len(outline) > 3:
        outline = outline[:-1]
    loop = _as_loop(g.outline_loop, "outline")
    if seg.loop_area(loop or seg.polygon_loop(outline)) < 0:
        outline = outline[::-1].copy()
        loop = seg.reverse_loop(loop) if loop else None
    holes = []
    for i, hole in enumerate(g.holes_m):
        h = np.array(hole, dtype=float)
        if h.ndim != 2 or h.shape[1] != 2 or len(h) < 3 or not np.isfinite(h).all():
            raise GeometryError(f"hole {i + 1}: expected an (n >= 3, 2) array of finite numbers")
        holes.append(h)
    hole_loops = None if g.hole_loops is None else tuple(
        _as_loop(h, f"hole {i + 1}") for i, h in enumerate(g.hole_loops))
    for arr in (outline, *holes):
        arr.setflags(write=False)
    set_ = object.__setattr__
    set_(g, "outline_m", outline)
    set_(g, "holes_m", tuple(holes))
    set_(g, "outline_loop", loop)
    set_(g, "hole_loops", hole_loops)
    set_(g, "ports", tuple(g.ports))
    set_(g, "thickness_m", float(g.thickness_m))
    (a, b), (c, d) = g.clamp_line_m
    set_(g, "clamp_line_m", ((float(a), float(b)), (float(c), float(d))))


def _validate(g: ReedGeometry) -> None:
    if not (math.isfinite(g.thickness_m) and g.thickness_m > 0):
        raise GeometryError(f"reed thickness_m: expected a number > 0, got {g.thickness_m!r}")
    if g.stop_lift_m is not None and not (math.isfinite(g.stop_lift_m) and g.stop_lift_m > 0):
        raise GeometryError(f"stop_lift_m: expected a lift > 0 m or None, got {g.stop_lift_m!r}")
    for loop, what in [(g.outline_loop, "outline"), *[(h, f"hole {i + 1}")
                                                     for i, h in enumerate(g.hole_loops or ())]]:
        if loop is not None and seg.loop_gap(loop) > GEOMETRY_RTOL * max(g.scale_m, 1e-12):
            raise GeometryError(f"{what}: open loop (pieces do not join end to end)")
    planform = _check_planform(g)
    _check_clamp(g)
    if not g.ports:
        raise GeometryError("ports: expected at least one port beneath the reed")
    _check_ports(g, planform)


def _check_planform(g: ReedGeometry):
    from shapely.geometry import LinearRing, Polygon
    from shapely.validation import explain_validity

    ring = LinearRing(g.outline_m)
    if not ring.is_simple:
        raise GeometryError(f"outline: self-intersecting ({explain_validity(Polygon(ring))})")
    outer = Polygon(ring)
    if outer.area <= 0:
        raise GeometryError("outline: encloses no area")
    holes = []
    for i, h in enumerate(g.holes_m):
        hole = Polygon(h)
        if not LinearRing(h).is_simple:
            raise GeometryError(f"hole {i + 1}: self-intersecting outline")
        if not outer.contains(hole):
            raise GeometryError(f"hole {i + 1}: not inside the reed outline")
        if any(hole.intersects(o) for o in holes):
            raise GeometryError(f"hole {i + 1}: overlaps another hole")
        holes.append(hole)
    planform = Polygon(ring, [Polygon(h).exterior.coords for h in g.holes_m])
    if not planform.is_valid:
        raise GeometryError(f"planform: invalid ({explain_validity(planform)})")
    return planform


def _check_clamp(g: ReedGeometry) -> None:
    tol = GEOMETRY_RTOL * g.scale_m
    (x1, y1), (x2, y2) = g.clamp_line_m
    if math.dist((x1, y1), (x2, y2)) <= tol:
        raise GeometryError("clamp line: the two points coincide")
    if abs(x1) > tol or abs(x2) > tol:
        raise GeometryError("clamp line: expected the line x = 0 of the reed frame, got "
                            f"{g.clamp_line_m}")
    if g.bounds_m[0] < -tol:
        raise GeometryError(f"outline: extends behind the clamp line (x min = "
                            f"{g.bounds_m[0]:.6g} m < 0); draw only the free reed")
    if not clamp_pieces(g):
        raise GeometryError("clamp line: not on the outline (no straight outline edge lies on "
                            "x = 0 of the reed frame)")


def _check_ports(g: ReedGeometry, planform) -> None:
    from shapely.geometry import Point

    disks = []
    for i, p in enumerate(g.ports):
        disk = Point(p.center_m).buffer(p.radius_m, quad_segs=64)
        name = f"port {i + 1} (centre {p.center_m} m, diameter {p.diameter_m} m)"
        if not planform.contains(disk):
            raise GeometryError(f"{name}: outside the planform (the port disk must lie under "
                                "the reed, clear of its edge and holes)")
        if any(disk.intersects(d) for d in disks):
            raise GeometryError(f"{name}: overlaps another port")
        disks.append(disk)
