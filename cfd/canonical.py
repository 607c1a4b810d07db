"""Canonical planar free-streamline sections for validation, as :class:`FlowSection` polygons.

They go through exactly the same code path as the reed sections (``cfd.potential``); only the
polygon differs. Lengths are in units of the opening (any unit works: the solver is scale
free).

* :func:`slot_in_channel`: a sharp-edged slot of width ``2 a`` in a plate across a channel of
  width ``2 B`` (von Mises 1917); ``B >> a`` is the slot in an infinite plane wall
  (Kirchhoff/Helmholtz, ``Cc = pi / (pi + 2)``).
* :func:`borda_mouthpiece`: a thin-walled tube of inner width ``2 a`` re-entrant into a wide
  reservoir (Borda; ``Cc = 1/2`` in an infinite reservoir).

``lift_m`` of these sections is the opening half-width the contraction coefficient refers to.

* :func:`plenum_orifice`: a port without reed through a plate, fed from a plenum (the
  thin-plate orifice and the short tube used to validate the ``openfoam`` backend).
"""

from __future__ import annotations

import numpy as np

from cfd.errors import FlowError
from geometry.sections import FlowSection


def slot_in_channel(opening_ratio: float, *, half_width: float = 1.0,
                    plate_thickness: float | None = None) -> FlowSection:
    """Half-domain of a symmetric slot (half-width ``a``) in a channel of half-width ``a/n``.

    ``Cc = jet half-width / a``; the flow goes up (+z) through the plate at ``z = 0``.
    """
    n = float(opening_ratio)
    if not 0.0 < n < 1.0:
        raise ValueError(f"opening_ratio = {n!r}: expected 0 < n < 1")
    a = float(half_width)
    b = a / n
    t = 0.05 * a if plate_thickness is None else float(plate_thickness)
    length = 2.0 * b
    verts = [(0.0, -length), (b, -length), (b, 0.0), (a, 0.0), (a, t), (b, t), (b, length),
             (0.0, length)]
    tags = ("inlet", "wall", "wall", "wall", "wall", "wall", "outlet", "symmetry")
    return FlowSection(kind="planar", lift_m=a, port_width_m=2.0 * b, reed_width_m=0.0,
                       land_width_m=0.0, vertices_m=np.array(verts), edge_tags=tags,
                       sharp_corners=(3,), name="slot_in_channel")


def borda_mouthpiece(*, half_width: float = 1.0, wall_thickness: float | None = None,
                     reservoir_ratio: float = 1000.0) -> FlowSection:
    """Half-domain of a Borda tube (inner half-width ``a``, wall ``t``) in a channel of
    half-width ``reservoir_ratio (a + t)``, flow downward into the tube.

    The jet separates at the outer lip corner; ``Cc = jet half-width / (a + t)``, which tends to
    1/2 as the reservoir grows (Borda's momentum argument).
    """
    a = float(half_width)
    t = 0.01 * a if wall_thickness is None else float(wall_thickness)
    b = reservoir_ratio * (a + t)
    depth = b  # reservoir bottom below the lip: the pocket beside the tube is stagnant
    tube = 4.0 * a
    top = 2.0 * b
    verts = [(0.0, -tube), (a, -tube), (a, 0.0), (a + t, 0.0), (a + t, -depth), (b, -depth),
             (b, top), (0.0, top)]
    tags = ("outlet", "wall", "wall", "wall", "wall", "wall", "inlet", "symmetry")
    return FlowSection(kind="planar", lift_m=a + t, port_width_m=2.0 * a, reed_width_m=0.0,
                       land_width_m=0.0, vertices_m=np.array(verts), edge_tags=tags,
                       sharp_corners=(3,), name="borda_mouthpiece")


def von_mises_slot_cc(opening_ratio: float) -> float:
    """Contraction coefficient of a symmetric slot in a channel, von Mises (1917).

    ``1/Cc = 1 + (2/pi) (1/(n Cc) - n Cc) arctan(n Cc)``, ``n`` = slot / channel width
    (R. von Mises, "Berechnung von Ausfluss- und Ueberfallzahlen", Z. VDI 61 (1917) 447-452;
    as quoted e.g. in Gurevich, *Theory of Jets in Ideal Fluids*, 1965). Solved by fixed-point
    iteration; ``n -> 0`` gives ``pi / (pi + 2)``.
    """
    n = float(opening_ratio)
    if n == 0.0:
        return float(np.pi / (np.pi + 2.0))
    cc = 0.6
    for _ in range(200):
        x = n * cc
        new = 1.0 / (1.0 + (2.0 / np.pi) * (1.0 / x - x) * np.arctan(x))
        if abs(new - cc) < 1e-15:
            break
        cc = new
    return float(cc)


def plenum_orifice(*, port_diameter_m: float = 1.0, plate_thickness_m: float,
                   kind: str = "axisymmetric", plenum_radius_ratio: float = 4.0,
                   upstream_length_ratio: float = 3.0,
                   downstream_length_ratio: float = 6.0) -> FlowSection:
    """A sharp-edged port (no reed) of diameter ``d`` through a plate of thickness ``t``, fed
    from an upstream plenum and discharging into a downstream plenum (half-domain, CCW).

    ``t / d`` small is the thin-plate orifice, ``t / d = 2`` the short tube of Lichtarowicz,
    Duggins & Markland (J. Mech. Eng. Sci. 7 (1965) 210-219). The upstream plenum (radius
    ``plenum_radius_ratio d``, depth ``upstream_length_ratio d``) has the ``inlet`` at its far
    end; the downstream plenum (same radius, height ``downstream_length_ratio d``) is bounded
    by ``outlet`` edges; the plate faces and the bore are ``wall``. ``lift_m`` is the port
    radius (the section has no reed). Planar: the same layout with port width ``d``.
    """
    d = float(port_diameter_m)
    t = float(plate_thickness_m)
    for name, value in (("port_diameter_m", d), ("plate_thickness_m", t)):
        if not (np.isfinite(value) and value > 0.0):
            raise FlowError(f"plenum_orifice: {name} = {value!r}: expected a number > 0")
    a, rp = d / 2.0, plenum_radius_ratio * d
    zu, zd = -t - upstream_length_ratio * d, downstream_length_ratio * d
    verts = [(0.0, zu), (rp, zu), (rp, -t), (a, -t), (a, 0.0), (rp, 0.0), (rp, zd), (0.0, zd)]
    tags = ("inlet", "wall", "wall", "wall", "wall", "outlet", "outlet", "symmetry")
    return FlowSection(kind=kind, lift_m=a, port_width_m=d, reed_width_m=0.0, land_width_m=0.0,
                       vertices_m=np.array(verts), edge_tags=tags, sharp_corners=(3, 4),
                       name=f"plenum_orifice_t{t / d:.3g}d", port_diameter_m=d)
