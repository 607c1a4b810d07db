"""Flow backend "potential": free-streamline (Kirchhoff) flow on a planar flow section.

Reads a :class:`geometry.sections.FlowSection`, walks its boundary from the inlet edge along
both sides to the first sharp corner of each (where the jets separate), solves the
free-streamline problem with :mod:`cfd.free_streamline` and returns per-unit-depth effective
flow and force areas of the full two-sided section (``cfd.registry`` conventions). The upstream
total pressure is uniform (``dp0 = p0 - p_d``, jet speed ``U = sqrt(2 dp0 / rho)``), so

* ``A_ef`` per depth ``= Q_total / U = 2 delta`` (``delta`` the half-section jet width),
* ``A_fe`` per depth ``= 2 integral_reed (1 - (q/U)^2) n_z ds`` (the reed face wetted up to
  its separation edge; walls past a separation are in dead water at ``p_d``).

Axisymmetric free-streamline flow is not conformal; this backend solves planar sections only,
and :func:`cfd.table.flow_table` turns them into 3D areas with the 2D -> 3D rule.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from cfd.errors import FlowError
from cfd.free_streamline import Side, Solution, Wall, solve_sides
from cfd.registry import SectionFlow, register_backend
from geometry.sections import FlowSection

logger = logging.getLogger(__name__)

NAME = "potential"
_ANGLE_TOL = 1e-9
_warm_start: dict[tuple, np.ndarray] = {}


def boundary_sides(section: FlowSection) -> tuple[Side, Side, bool]:
    """Sides A (fluid on the left, polygon order) and B of the section, mirrored if needed."""
    inlets = section.edges_tagged("inlet")
    if len(inlets) != 1:
        raise FlowError(f"flow section {section.name!r}: the potential backend needs exactly one "
                        f"inlet edge, found {len(inlets)}")
    i = inlets[0]
    side_a, sep_a = _walk(section, i, +1)
    side_b, sep_b = _walk(section, i, -1)
    theta = side_a[0].angle
    if abs(_wrap(side_b[0].angle - theta)) > _ANGLE_TOL:
        raise FlowError(f"flow section {section.name!r}: the two edges next to the inlet must be "
                        "parallel (a straight inlet channel)")
    side_a = _unwrap(side_a, theta, section.name)
    side_b = _unwrap(side_b, theta, section.name)
    mirrored = False
    if not sep_a and not sep_b:
        raise FlowError(f"flow section {section.name!r}: no sharp corner on either side: no jet "
                        "separates")
    if not (sep_a and sep_b):
        symmetric, other = (side_a, side_b) if not sep_a else (side_b, side_a)
        if len(symmetric) != 1 or symmetric[0].tag != "symmetry":
            raise FlowError(f"flow section {section.name!r}: a side without a separation corner "
                            "must be one straight symmetry line up to the outlet")
        mirror = _mirror(other, symmetric[0])
        side_a, side_b = (mirror, side_b) if not sep_a else (side_a, mirror)
        mirrored = True
    return Side(tuple(side_a)), Side(tuple(side_b)), mirrored


def _walk(section, inlet, step):
    v = section.vertices_m
    n = len(v)
    sharp = set(section.sharp_corners)
    walls = []
    k = inlet
    for _ in range(n):
        k = (k + step) % n
        tag = section.edge_tags[k]
        if tag in ("outlet", "inlet"):
            return walls, False
        p, q = (v[k], v[(k + 1) % n]) if step > 0 else (v[(k + 1) % n], v[k])
        d = complex(*(q - p))
        walls.append(Wall(start=complex(*p), angle=math.atan2(d.imag, d.real), length=abs(d),
                          tag=tag, edge=k))
        end = (k + 1) % n if step > 0 else k
        if end in sharp:
            return walls, True
    raise FlowError(f"flow section {section.name!r}: the boundary walk did not end")


def _wrap(x):
    return (x + math.pi) % (2.0 * math.pi) - math.pi


def _unwrap(walls, theta0, name):
    """Continuous flow angles; collinear neighbours merged (tags joined with '+')."""
    out = [Wall(walls[0].start, theta0, walls[0].length, walls[0].tag, walls[0].edge)]
    for w in walls[1:]:
        turn = _wrap(w.angle - out[-1].angle)
        if abs(abs(turn) - math.pi) < _ANGLE_TOL:
            raise FlowError(f"flow section {name!r}: the wall folds back on itself at "
                            f"{w.start} before a separation corner")
        if abs(turn) < _ANGLE_TOL:
            last = out[-1]
            tag = last.tag if last.tag == w.tag else f"{last.tag}+{w.tag}"
            out[-1] = Wall(last.start, last.angle, last.length + w.length, tag, last.edge)
        else:
            out.append(Wall(w.start, out[-1].angle + turn, w.length, w.tag, w.edge))
    return out


def _mirror(walls, axis: Wall):
    e = np.exp(1j * axis.angle)
    p0 = axis.start

    def reflect(p):
        return p0 + e * e * np.conj(p - p0)

    return [Wall(complex(reflect(w.start)), 2.0 * axis.angle - w.angle, w.length, w.tag, -1)
            for w in walls]


def solve_section(section: FlowSection, *, tolerance: float = 1e-11) -> Solution:
    """The free-streamline :class:`~cfd.free_streamline.Solution` of a planar section."""
    if section.kind != "planar":
        raise FlowError(f"potential backend: section kind {section.kind!r} is not supported "
                        "(planar only; use the 2D -> 3D rule)")
    side_a, side_b, mirrored = boundary_sides(section)
    key = (section.name, len(side_a.walls), len(side_b.walls), mirrored)
    label = f" at lift {section.lift_m:.6g} m" if section.name == "reed" else \
        f" ({section.name})"
    sol = solve_sides(side_a, side_b, mirrored=mirrored, tolerance=tolerance,
                      initial=_warm_start.get(key), label=label)
    _warm_start[key] = np.array(sol.info["x"])
    return sol


def opening_force(sol: Solution, tag: str = "reed", direction: complex = 1j) -> float:
    """``integral (p - p_d)/dp0 n . direction ds`` over the original walls tagged ``tag``."""
    force = sol.wall_pressure_force(select=lambda w: w.edge >= 0 and tag in w.tag.split("+"))
    return float((force * np.conj(direction)).real)


def solve(section: FlowSection, *, reynolds_number: float | None = None,
          tolerance: float = 1e-11) -> SectionFlow:
    """Backend entry (``cfd.registry``): full-section per-unit-depth areas of a planar section."""
    sol = solve_section(section, tolerance=tolerance)
    half_width = sol.jet_width * sol.half_factor
    force_half = opening_force(sol)
    theta_in = sol.side_a.walls[0].angle
    e_in = np.exp(1j * theta_in)
    all_walls = sol.wall_pressure_force()
    info = {
        "jet_width_half_m": half_width,
        "jet_angle_deg": math.degrees(sol.jet_angle),
        "inlet_width_m": sol.inlet_width * sol.half_factor,
        "force_pressure_along_inlet": float((all_walls * np.conj(e_in)).real) * sol.half_factor,
        "force_momentum_along_inlet": float((sol.momentum_force() * np.conj(e_in)).real)
        * sol.half_factor,
        "residual": sol.residual,
        "evaluations": sol.evaluations,
        "unknowns": sol.unknowns,
        "cd_curtain_2d": half_width / section.lift_m,
        "cf_2d": 2.0 * force_half / section.port_width_m if section.port_width_m > 0 else None,
    }
    return SectionFlow(effective_flow_area=2.0 * half_width,
                       effective_force_area=2.0 * force_half, reynolds_number=None,
                       fields=None, info=info)


register_backend(NAME, solve, sections=("planar",), viscous=False,
                 description="free-streamline potential flow (Kirchhoff hodograph, planar)")
