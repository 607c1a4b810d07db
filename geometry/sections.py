"""Flow sections through the port and the reed gap at a given lift.

A :class:`FlowSection` is a closed, counter-clockwise polygon in the (x, z) plane (planar
section) or the (r, z) half-plane (axisymmetric section), with one tag per edge and the
vertices at which jets may separate. It is the common input of every flow backend
(``cfd``: free-streamline potential flow, Navier-Stokes), so both solve the same domain.

Conventions (``docs/interfaces.md``, "Sections"):

* ``z = 0`` is the seat plane, the port passage lies at ``z < 0`` and the reed face at
  ``z = lift``. The symmetry axis is ``x = 0`` (planar) or ``r = 0`` (axisymmetric); only the
  half-domain ``x >= 0`` is described.
* Planar: port width ``d_2D = d / 2`` and reed width ``W_2D = W - d / 2`` (so the overhang
  ``(W - d) / 2`` and the land width ``s`` are those of the real valve).
  Axisymmetric: a disk of diameter ``W`` over a round port of diameter ``d``.
* Around the seat land the valve plate is recessed by ``recess_depth_m`` (default ``d / 2``),
  so the land is a raised ring from the port edge to ``port_width / 2 + s``. With
  ``recess_depth_m = 0`` the plate is flat to the outlet.

Vertex order of the default section (``a`` = port half-width, ``b`` = reed half-width,
``s`` land, ``h`` lift, ``t`` reed thickness, ``L`` passage length, ``D`` recess, ``E`` outlet
extent)::

    0 (0, -L)      -> 1 (a, -L)           inlet
    1              -> 2 (a, 0)            wall      (port passage)
    2 port edge    -> 3 (a + s, 0)        seat      (land)
    3 land edge    -> 4 (a + s, -D)       wall      (step down to the recess)
    4              -> 5 (b + E, -D)       wall      (recess floor)
    5              -> 6 (b + E, h + t + E) outlet
    6              -> 7 (0, h + t + E)    outlet
    7              -> 8 (0, h + t)        symmetry
    8              -> 9 (b, h + t)        wall      (reed back)
    9              -> 10 (b, h)           wall      (reed tip)
    10 reed edge   -> 11 (0, h)           reed      (reed face toward the port)
    11             -> 0                   symmetry

With ``D = 0`` vertex 4 is dropped (the land and the plate beyond it are collinear, the land
edge is not sharp).

Plenum-fed section (``inlet="plenum"``, issue 11): the port is as long as the valve plate is
thick (``T = plate_thickness_m``, from the seat plane to the plate underside) and is fed from an
upstream plenum of extent ``P`` (``plenum_extent_m``) beyond the port edge, radially and below
the plate; the plenum's far boundary is the ``inlet`` edge. The vertices up to the port edge are
replaced by::

    0 (0, -T - P)  -> 1 (a + P, -T - P)   inlet     (far boundary of the upstream plenum)
    1              -> 2 (a + P, -T)       wall      (plenum side)
    2              -> 3 (a, -T)           wall      (plate underside)
    3 entrance edge-> 4 (a, 0)            wall      (port, length T)
    4 port edge    -> ...                 as above from vertex 2

With a 45-degree entrance chamfer of leg ``c`` the corner 3 becomes the two corners
``(a + c, -T)`` and ``(a, -T + c)``, both sharp. Sharp corners: the entrance edge(s), the port
edge, the land edge and the reed edge. Only numpy and :mod:`geometry.errors` are imported, so
every stage may import it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from geometry.errors import GeometryError

KINDS = ("planar", "axisymmetric")
INLETS = ("developed", "plenum")
EDGE_TAGS = ("inlet", "outlet", "wall", "seat", "reed", "symmetry")

#: two vertices closer than this fraction of the section size are "the same point"
_COINCIDENT = 1e-12


@dataclass(frozen=True, eq=False)
class FlowSection:
    """A closed polygonal flow domain (half-domain about the symmetry axis).

    Attributes:
        kind: ``"planar"`` or ``"axisymmetric"``.
        lift_m: reed lift at the port centre (> 0). For the canonical validation sections of
            ``cfd.canonical`` it is the opening they are measured against.
        port_width_m: planar ``d_2D = d / 2``; axisymmetric ``d``.
        reed_width_m: planar ``W_2D = W - d / 2``; axisymmetric the disk diameter ``W``.
        land_width_m: seat land width ``s``.
        vertices_m: ``(n, 2)`` array of ``(x or r, z)``; the polygon closes from the last vertex
            to the first, counter-clockwise (fluid on the left of each edge).
        edge_tags: tag of edge ``i`` (vertex ``i`` to ``i + 1``), one of :data:`EDGE_TAGS`.
        sharp_corners: vertex indices of sharp edges where a jet may separate (port edge,
            land outer edge, reed edge), in increasing order.
        name: what the section is (``"reed"`` or a canonical case name).
        port_diameter_m: the 3D port diameter ``d`` (``nan`` for canonical sections).
        inlet: ``"developed"`` (a port passage with developed inflow at its bottom edge) or
            ``"plenum"`` (an upstream plenum feeding a port as long as the valve plate is
            thick; the plenum's far boundary is the ``inlet`` edge).
        plate_thickness_m: valve-plate thickness = port length of a ``"plenum"`` section
            (``None`` for ``"developed"`` and canonical sections).
    """

    kind: str
    lift_m: float
    port_width_m: float
    reed_width_m: float
    land_width_m: float
    vertices_m: np.ndarray = field(repr=False)
    edge_tags: tuple[str, ...]
    sharp_corners: tuple[int, ...]
    name: str = "reed"
    port_diameter_m: float = float("nan")
    inlet: str = "developed"
    plate_thickness_m: float | None = None

    def __post_init__(self):
        vertices = np.array(self.vertices_m, dtype=float)
        vertices.setflags(write=False)
        object.__setattr__(self, "vertices_m", vertices)
        object.__setattr__(self, "edge_tags", tuple(self.edge_tags))
        object.__setattr__(self, "sharp_corners", tuple(int(i) for i in self.sharp_corners))
        _validate(self)

    @property
    def axisymmetric(self) -> bool:
        return self.kind == "axisymmetric"

    @cached_property
    def port_area(self) -> float:
        """Port area: per unit depth ``port_width_m`` (planar) or ``pi d^2 / 4`` [m or m^2]."""
        if self.axisymmetric:
            return float(np.pi * self.port_width_m**2 / 4.0)
        return float(self.port_width_m)

    @property
    def edges(self) -> list[tuple[int, int, str]]:
        """``(i, j, tag)`` for each edge from vertex ``i`` to vertex ``j``."""
        n = len(self.vertices_m)
        return [(i, (i + 1) % n, self.edge_tags[i]) for i in range(n)]

    def edges_tagged(self, tag: str) -> list[int]:
        """Indices of the edges carrying ``tag``."""
        return [i for i, t in enumerate(self.edge_tags) if t == tag]

    @cached_property
    def area(self) -> float:
        """Signed area of the polygon (> 0: counter-clockwise) [m^2]."""
        return _signed_area(self.vertices_m)

    @cached_property
    def size_m(self) -> float:
        """Largest extent of the polygon (a length scale for tolerances)."""
        span = self.vertices_m.max(axis=0) - self.vertices_m.min(axis=0)
        return float(span.max())


def flow_section(
    kind: str,
    *,
    lift_m: float,
    port_diameter_m: float,
    reed_width_m: float,
    seat_land_width_m: float,
    passage_length_m: float | None = None,
    outlet_extent_m: float | None = None,
    recess_depth_m: float | None = None,
    reed_thickness_m: float | None = None,
    inlet: str = "developed",
    plate_thickness_m: float | None = None,
    entrance_chamfer_m: float = 0.0,
    plenum_extent_m: float | None = None,
) -> FlowSection:
    """The flow section of a reed over a port at ``lift_m`` (see the module docstring).

    Args:
        kind: ``"planar"`` (cut through the port centre across the reed) or ``"axisymmetric"``
            (disk of diameter ``reed_width_m`` over a round port).
        lift_m: reed lift > 0 (lift 0 is a table limit, never a section).
        port_diameter_m: 3D port diameter ``d``.
        reed_width_m: 3D reed width ``W`` (> ``d``: the reed must cover the port).
        seat_land_width_m: seat land width ``s`` >= 0.
        passage_length_m: port passage length below the seat (default ``3 d``;
            ``inlet="developed"`` only).
        outlet_extent_m: distance from the reed edge to the outlet boundaries, radially and
            above the reed back (default ``3 d``).
        recess_depth_m: depth of the valve-plate recess around the land (default ``d / 2``,
            with ``inlet="plenum"`` ``min(d / 2, t / 2)``; 0: flat plate).
        reed_thickness_m: reed thickness in the section (default ``d / 20``).
        inlet: ``"developed"`` (default; today's section, a developed-inflow passage) or
            ``"plenum"``: upstream plenum -> port of the plate thickness with a sharp entrance
            edge -> seat land -> gap -> downstream plenum.
        plate_thickness_m: valve-plate thickness ``t`` = port length (``"plenum"``; default
            ``d / 2``); it must exceed the recess depth.
        entrance_chamfer_m: 45-degree chamfer of the port entrance edge, leg length ``c``
            (``"plenum"``; 0: sharp edge; ``c`` < ``t`` - recess and ``c`` < the plenum
            extent).
        plenum_extent_m: size of the upstream plenum beyond the port edge, radially and below
            the plate (``"plenum"``; default ``3 d``).
    """
    if kind not in KINDS:
        raise GeometryError(f"flow section kind {kind!r}: expected one of {KINDS}")
    if inlet not in INLETS:
        raise GeometryError(f"flow section inlet {inlet!r}: expected one of {INLETS}")
    d = _positive("port_diameter_m", port_diameter_m)
    w = _positive("reed_width_m", reed_width_m)
    h = _positive("lift_m", lift_m, why="lift 0 is the table's limit, not a section")
    s = _nonnegative("seat_land_width_m", seat_land_width_m)
    plenum = inlet == "plenum"
    if plenum:
        if passage_length_m is not None:
            raise GeometryError("flow section: passage_length_m applies to inlet = "
                                "'developed'; with inlet = 'plenum' the port is "
                                "plate_thickness_m long")
        plate = _positive("plate_thickness_m", 0.5 * d if plate_thickness_m is None else
                          plate_thickness_m)
        chamfer = _nonnegative("entrance_chamfer_m", entrance_chamfer_m)
        feed = _positive("plenum_extent_m", 3.0 * d if plenum_extent_m is None else
                         plenum_extent_m)
        length = plate
    else:
        for name, value, unset in (("plate_thickness_m", plate_thickness_m, None),
                                   ("entrance_chamfer_m", entrance_chamfer_m, 0.0),
                                   ("plenum_extent_m", plenum_extent_m, None)):
            if value != unset:
                raise GeometryError(f"flow section: {name} applies to inlet = 'plenum' only "
                                    "(inlet = 'developed' has a developed-inflow passage)")
        plate, chamfer, feed = None, 0.0, 0.0
        length = _positive("passage_length_m", 3.0 * d if passage_length_m is None else
                           passage_length_m)
    extent = _positive("outlet_extent_m", 3.0 * d if outlet_extent_m is None else
                       outlet_extent_m)
    default_recess = 0.5 * d if not plenum else min(0.5 * d, 0.5 * plate)
    recess = _nonnegative("recess_depth_m", default_recess if recess_depth_m is None else
                          recess_depth_m)
    thick = _positive("reed_thickness_m", d / 20.0 if reed_thickness_m is None else
                      reed_thickness_m)
    if w <= d:
        raise GeometryError(f"reed_width_m = {w:g} must exceed port_diameter_m = {d:g} "
                            "(the reed must cover the port and its edge)")
    if plenum and recess >= plate:
        raise GeometryError(f"flow section: recess_depth_m = {recess:g} must be less than "
                            f"plate_thickness_m = {plate:g} (the recess is cut into the plate)")
    if plenum and chamfer > 0.0 and (chamfer >= plate - (recess if s > 0.0 else 0.0)
                                     or chamfer >= feed):
        raise GeometryError(f"flow section: entrance_chamfer_m = {chamfer:g} must be less than "
                            "the port length left below the recess and the plenum extent "
                            f"(plate_thickness_m = {plate:g}, recess {recess:g})")
    if kind == "planar":
        port_width, reed_width = d / 2.0, w - d / 2.0
    else:
        port_width, reed_width = d, w
    a, b = port_width / 2.0, reed_width / 2.0
    outer = max(b, a + s) + extent
    top = h + thick + extent
    if s == 0.0 and recess > 0.0:
        recess = 0.0  # a knife-edge land would be a zero-thickness wall: use a flat plate
    if plenum:
        # plenum (inlet at its far end) -> plate underside -> (chamfer) -> entrance edge
        verts = [(0.0, -plate - feed), (a + feed, -plate - feed), (a + feed, -plate)]
        tags = ["inlet", "wall"]
        sharp = []
        if chamfer > 0.0:
            verts += [(a + chamfer, -plate), (a, -plate + chamfer)]
            tags += ["wall", "wall"]
            sharp += [3, 4]
        else:
            verts.append((a, -plate))
            tags.append("wall")
            sharp.append(3)
        verts.append((a, 0.0))
        tags.append("wall")
    else:
        verts = [(0.0, -length), (a, -length), (a, 0.0)]
        tags = ["inlet", "wall"]
        sharp = []
    sharp.append(len(verts) - 1)  # the port edge
    if s > 0.0:
        verts.append((a + s, 0.0))
        tags.append("seat")
        if recess > 0.0:
            sharp.append(len(verts) - 1)
            verts.append((a + s, -recess))
            tags.append("wall")
    tags.append("wall")  # recess floor or flat plate, to the outlet
    verts += [(outer, -recess), (outer, top), (0.0, top), (0.0, h + thick), (b, h + thick),
              (b, h), (0.0, h)]
    tags += ["outlet", "outlet", "symmetry", "wall", "wall", "reed", "symmetry"]
    sharp.append(len(verts) - 2)
    return FlowSection(kind=kind, lift_m=h, port_width_m=port_width, reed_width_m=reed_width,
                       land_width_m=s, vertices_m=np.array(verts), edge_tags=tuple(tags),
                       sharp_corners=tuple(sharp), name="reed", port_diameter_m=d,
                       inlet=inlet, plate_thickness_m=plate)


def _positive(name, value, why=""):
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        extra = f" ({why})" if why else ""
        raise GeometryError(f"flow section: {name} = {value!r}: expected a number > 0{extra}")
    return value


def _nonnegative(name, value):
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise GeometryError(f"flow section: {name} = {value!r}: expected a number >= 0")
    return value


def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _validate(sec: FlowSection) -> None:
    where = f"flow section {sec.name!r}"
    if sec.kind not in KINDS:
        raise GeometryError(f"{where}: kind {sec.kind!r}: expected one of {KINDS}")
    v = sec.vertices_m
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
        raise GeometryError(f"{where}: vertices_m must be a finite (n >= 3, 2) array")
    if len(sec.edge_tags) != len(v):
        raise GeometryError(f"{where}: {len(sec.edge_tags)} edge tags for {len(v)} edges")
    bad = sorted(set(sec.edge_tags) - set(EDGE_TAGS))
    if bad:
        raise GeometryError(f"{where}: unknown edge tags {bad}; expected {EDGE_TAGS}")
    if sec.inlet not in INLETS:
        raise GeometryError(f"{where}: inlet {sec.inlet!r}: expected one of {INLETS}")
    if "inlet" not in sec.edge_tags:
        raise GeometryError(f"{where}: no edge tagged 'inlet'")
    if any(not 0 <= i < len(v) for i in sec.sharp_corners):
        raise GeometryError(f"{where}: sharp corner index out of range")
    if not np.isfinite(sec.lift_m) or sec.lift_m <= 0.0:
        raise GeometryError(f"{where}: lift_m = {sec.lift_m!r}: expected > 0")
    scale = float(np.ptp(v, axis=0).max())
    step = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    if np.any(step <= _COINCIDENT * scale):
        i = int(np.argmin(step))
        raise GeometryError(f"{where}: vertices {i} and {(i + 1) % len(v)} coincide "
                            "(the section does not close properly)")
    _check_simple(v, where)
    if _signed_area(v) <= 0.0:
        raise GeometryError(f"{where}: the polygon is not counter-clockwise "
                            "(fluid must lie on the left of each edge)")
    if sec.kind == "axisymmetric" and np.any(v[:, 0] < -_COINCIDENT * scale):
        raise GeometryError(f"{where}: an axisymmetric section must lie in r >= 0")


def _check_simple(v: np.ndarray, where: str) -> None:
    """Raise unless the closed polygon is simple (no two non-adjacent edges touch)."""
    n = len(v)
    p, q = v, np.roll(v, -1, axis=0)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if _segments_touch(p[i], q[i], p[j], q[j]):
                raise GeometryError(f"{where}: edges {i} and {j} cross or touch: the section "
                                    "does not close as a simple polygon")


def _segments_touch(a, b, c, d) -> bool:
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    def on(p, q, r):
        return (min(p[0], q[0]) <= r[0] <= max(p[0], q[0])
                and min(p[1], q[1]) <= r[1] <= max(p[1], q[1]))

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    return ((o1 == 0 and on(a, b, c)) or (o2 == 0 and on(a, b, d))
            or (o3 == 0 and on(c, d, a)) or (o4 == 0 and on(c, d, b)))
