"""Flow backend "potential": free-streamline (Kirchhoff) flow on a planar flow section.

Reads a :class:`geometry.sections.FlowSection`, walks its boundary from the inlet edge along
both sides to the first sharp corner of each (where the jets separate), solves the
free-streamline problem with :mod:`cfd.free_streamline` and returns per-unit-depth effective
flow and force areas of the full two-sided section (``cfd.registry`` conventions). The upstream
total pressure is uniform (``dp0 = p0 - p_d``, jet speed ``U = sqrt(2 dp0 / rho)``), so

* ``A_ef`` per depth ``= Q_total / U = 2 delta`` (``delta`` the half-section jet width),
* ``A_fe`` per depth ``= 2 integral_reed (1 - (q/U)^2) n_z ds`` (the reed face wetted up to
  its separation edge; walls past a separation are in dead water at ``p_d``).

Axisymmetric free-streamline flow is not conformal: an axisymmetric section goes to the
trial-free-surface FEM of :mod:`cfd.free_streamline_axi` (:func:`solve_axisymmetric_section`,
3D areas). The backend is still registered for planar sections only, so
:func:`cfd.table.flow_table` solves planar sections and applies the 2D -> 3D rule (the
axisymmetric solver does not yet cover the default suction table, docs/cfd.md).
"""

from __future__ import annotations

import logging
import math

import numpy as np

from cfd.errors import FlowConvergenceError, FlowError
from cfd.free_streamline import Side, Solution, Wall, solve_sides
from cfd.registry import SectionFlow, register_backend
from geometry.sections import FlowSection

logger = logging.getLogger(__name__)

NAME = "potential"
_ANGLE_TOL = 1e-9


def boundary_sides(section: FlowSection, *, wetted: int = 0) -> tuple[Side, Side, bool]:
    """Sides A (fluid on the left, polygon order) and B of the section, mirrored if needed.

    Side A separates at its first sharp corner, or, with ``wetted = k``, at its (k+1)-th: the
    flow stays attached around the first ``k`` (used when the jet from an earlier corner would
    run into a wall, e.g. the port entrance edge of a plenum-fed section at small lift).
    """
    inlets = section.edges_tagged("inlet")
    if len(inlets) != 1:
        raise FlowError(f"flow section {section.name!r}: the potential backend needs exactly one "
                        f"inlet edge, found {len(inlets)}")
    i = inlets[0]
    side_a, sep_a = _walk(section, i, +1, wetted)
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


def _walk(section, inlet, step, wetted=0):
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
            if wetted == 0:
                return walls, True
            wetted -= 1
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


#: residual tolerance of the parameter problem (log relative wall lengths): developed sections
#: reach 1e-11; plenum-fed ones, with a wide plenum next to a narrow gap (parameter ranges of
#: e^30 and more), stall at a quadrature floor of 1e-11 to 1e-10, so they use 1e-9
TOLERANCE = {"developed": 1e-11, "plenum": 1e-9}


def solve_section(section: FlowSection, *, tolerance: float | None = None,
                  initial: np.ndarray | None = None) -> Solution:
    """The free-streamline :class:`~cfd.free_streamline.Solution` of a planar section.

    A pure function of its arguments: the parameter problem starts from ``initial`` (the
    ``info["x"]`` of an earlier solution with the same wall count, if given) and otherwise from
    the fixed list of starts of :func:`cfd.free_streamline.solve_sides`. No state is kept
    between calls, so a table does not depend on what was solved before it (issue 17).
    """
    if section.kind != "planar":
        raise FlowError(f"potential backend: section kind {section.kind!r} is not supported "
                        "(planar only; use the 2D -> 3D rule)")
    label = f" at lift {section.lift_m:.6g} m" if section.name == "reed" else \
        f" ({section.name})"
    if tolerance is None:
        tolerance = TOLERANCE[getattr(section, "inlet", "developed")]
    if getattr(section, "inlet", "developed") != "plenum":
        side_a, side_b, mirrored = boundary_sides(section)
        sol = solve_sides(side_a, side_b, mirrored=mirrored, tolerance=tolerance,
                          initial=initial, label=label)
        _check_free_streamlines(section, sol)
        return sol
    # plenum-fed: the jet leaves the port entrance edge (the first sharp corner of side A)
    # unless its free streamline would run into a wall (then the flow stays attached around
    # it and separates at the next sharp corner: chamfer, then the port edge)
    entrance = _entrance_corners(section)
    reasons = []
    for wetted in range(entrance + 1):
        side_a, side_b, mirrored = boundary_sides(section, wetted=wetted)
        last = wetted == entrance
        try:
            sol = solve_sides(side_a, side_b, mirrored=mirrored, tolerance=tolerance,
                              initial=initial if wetted == 0 else None, label=label,
                              max_starts=None if last else _PLENUM_STARTS)
        except FlowConvergenceError as exc:
            if last:
                raise
            reasons.append(f"separation at sharp corner {wetted + 1} of the inlet side: {exc}")
            continue
        try:
            _check_free_streamlines(section, sol)
        except FlowError as exc:
            reasons.append(str(exc))
            continue
        sol.info["wetted_sharp_corners"] = wetted
        sol.info["separation"] = "port edge" if wetted == entrance else \
            ("entrance edge" if wetted == entrance - 1 else "chamfer start")
        sol.info["rejected"] = reasons
        return sol
    raise FlowError("; ".join(reasons))


#: cold starts of a plenum topology that may be rejected (the port-edge one gets them all)
_PLENUM_STARTS = 3


def _entrance_corners(section: FlowSection) -> int:
    """Number of sharp corners of side A below the seat plane, before the port edge."""
    tol = 1e-12 * section.size_m
    count = 0
    for c in sorted(section.sharp_corners):
        if section.vertices_m[c, 1] >= -tol:  # the port edge (z = 0) comes next
            break
        count += 1
    return count


def _check_free_streamlines(section: FlowSection, sol: Solution) -> None:
    """Raise if a free streamline runs into a wall (jet reattachment is not modelled)."""
    from shapely.geometry import LineString

    v = section.vertices_m
    n = len(v)
    reach = 2.0 * section.size_m / max(sol.inlet_width * sol.half_factor, 1e-300)
    for name, start in (("a", sol.side_a.end), ("b", sol.side_b.end)):
        if name == ("a" if sol.side_a.walls[-1].edge < 0 else "b") and sol.mirrored:
            continue  # the mirrored copy lies outside the section
        z = sol.free_streamline(name, points=400, reach=reach / sol.half_factor)
        line = LineString(np.column_stack([z.real, z.imag]))
        corner = int(np.argmin(np.abs(v[:, 0] + 1j * v[:, 1] - start)))
        for i in range(n):
            if section.edge_tags[i] not in ("wall", "seat", "reed"):
                continue
            if corner in (i, (i + 1) % n):
                continue
            edge = LineString([v[i], v[(i + 1) % n]])
            if line.intersects(edge):
                raise FlowError(
                    f"flow section {section.name!r} at lift {section.lift_m:.6g} m: the free "
                    f"streamline from vertex {corner} meets edge {i} ({section.edge_tags[i]}); "
                    "jet reattachment is not modelled by the potential backend")


def opening_force(sol: Solution, tag: str = "reed", direction: complex = 1j) -> float:
    """``integral (p - p_d)/dp0 n . direction ds`` over the original walls tagged ``tag``."""
    force = sol.wall_pressure_force(select=lambda w: w.edge >= 0 and tag in w.tag.split("+"))
    return float((force * np.conj(direction)).real)


def field_mesh(section: FlowSection, sol: Solution, *, columns: int = 160, levels: int = 28):
    """The flow field as a ``meshio.Mesh`` of quads: the parameter strip mapped to the section.

    Point data: ``speed_ratio`` ``q/U``, ``velocity_ratio`` (vector ``u/U``),
    ``pressure_coefficient`` ``(p - p_d)/dp0 = 1 - (q/U)^2`` and ``stream_function``
    ``psi/Q`` (0 on side A, 1 on side B of the solved domain). Cells beyond the section's
    bounding box (the truncated inlet channel and jet) are left out. ``None`` when the
    parameter range is too wide to map without overflow (extreme lift ratios).
    """
    import meshio

    s_j, _ = sol.jumps
    pts = np.concatenate([s_j, [sol.s0, 0.0]])
    if np.max(np.abs(pts)) > 300.0:
        return None
    grid = [np.linspace(pts.min() - 4.0, pts.max() + 4.0, columns)]
    for p in np.append(s_j, 0.0):  # cluster at the corners and toward the jet (s = 0)
        grid.append(p + np.concatenate([-np.geomspace(1e-4, 1.0, 10),
                                        np.geomspace(1e-4, 1.0, 10)]))
    s = np.unique(np.concatenate(grid))
    s = s[(np.abs(s) > 1e-3) & (np.abs(s - sol.s0) > 0.05)]
    t = 0.25 * math.pi * (1.0 - np.cos(np.linspace(0.0, math.pi, levels)))  # 0 .. pi/2
    x, w = np.polynomial.legendre.leggauss(6)
    with np.errstate(all="ignore"):
        top = _free_line_positions(sol, s, x, w)
        z = np.empty((len(s), len(t)), dtype=complex)
        z[:, -1] = top
        for k in range(len(t) - 1, 0, -1):
            a, b = t[k - 1], t[k]
            tau = 0.5 * (a + b) + 0.5 * (b - a) * x
            sig = s[:, None] + 1j * tau[None, :]
            step = (sol.dz_dsigma(sig) * 1j) @ (0.5 * (b - a) * w)
            z[:, k - 1] = z[:, k] - step
        sig = s[:, None] + 1j * t[None, :]
        omega = sol.omega(sig)
        speed = np.exp(omega.real)
        theta = -omega.imag
        kappa_term = np.angle(np.expm1(2.0 * (sig - sol.s0)))
        psi = (kappa_term - np.angle(1.0 + np.exp(2.0 * sig))) / math.pi
    lo = section.vertices_m.min(axis=0) - 1e-9 * section.size_m
    hi = section.vertices_m.max(axis=0) + 1e-9 * section.size_m
    ok = (np.isfinite(z) & (z.real >= lo[0]) & (z.real <= hi[0]) & (z.imag >= lo[1])
          & (z.imag <= hi[1]))
    index = np.arange(z.size).reshape(z.shape)
    quads = np.stack([index[:-1, :-1], index[1:, :-1], index[1:, 1:], index[:-1, 1:]], axis=-1)
    keep = ok[:-1, :-1] & ok[1:, :-1] & ok[1:, 1:] & ok[:-1, 1:]
    quads = quads[keep]
    used, inverse = np.unique(quads, return_inverse=True)
    flat = z.ravel()[used]
    points = np.column_stack([flat.real, flat.imag, np.zeros(len(flat))])
    velocity = (speed * np.exp(1j * theta)).ravel()[used]
    data = {"speed_ratio": speed.ravel()[used],
            "pressure_coefficient": 1.0 - speed.ravel()[used] ** 2,
            "stream_function": psi.ravel()[used],
            "velocity_ratio": np.column_stack([velocity.real, velocity.imag,
                                               np.zeros(len(flat))])}
    return meshio.Mesh(points, [("quad", inverse.reshape(-1, 4))], point_data=data)


def _free_line_positions(sol: Solution, s, x, w):
    """``z`` on the free streamlines ``Im(sigma) = pi/2`` at parameters ``s`` (|s| > 0)."""
    out = np.empty(len(s), dtype=complex)
    s_j, _ = sol.jumps
    far = float(np.max(np.abs(np.concatenate([s_j, [sol.s0, 0.0]])))) + 25.0
    for sign, start in ((1.0, sol.side_a.end), (-1.0, sol.side_b.end)):
        mask = np.sign(s) == sign
        order = np.argsort(-sign * s[mask])  # from the separation corner toward s = 0
        knots = np.concatenate([[sign * far], s[mask][order]])
        a, b = knots[:-1], knots[1:]
        mid, half = 0.5 * (a + b), 0.5 * (b - a)
        sig = mid[:, None] + half[:, None] * x[None, :] + 0.5j * math.pi
        steps = (sol.dz_dsigma(sig) @ w) * half
        values = start + np.cumsum(steps)
        idx = np.flatnonzero(mask)[order]
        out[idx] = values
    return out


#: axisymmetric solves: free-node streamline mismatch (fraction of the flow) and mesh
#: resolution of :func:`cfd.free_streamline_axi.solve_axisymmetric` (docs/cfd.md: the mesh
#: study behind this choice)
AXI_TOLERANCE = 1e-5
AXI_RESOLUTION = 2.0


def solve_axisymmetric_section(section: FlowSection, *, tolerance: float | None = None,
                               resolution: float | None = None, fields: bool = True,
                               initial_lines: dict | None = None) -> SectionFlow:
    """3D ``A_ef = Q / U`` and ``A_fe = F / dp0`` of an axisymmetric reed section.

    ``A_fe`` is the reed force from the momentum balance of the domain: inlet pressure and
    momentum ``(1 + (V/U)^2) A_port`` minus the axial momentum leaving the jet cut (the port
    wall is vertical and the walls past the separations are in dead water, so the reed face
    takes the rest). ``info["force_area_pressure_m2"]`` is the same force as the reed-face
    pressure integral ``2 pi int_0^(W/2) (1 - (q/U)^2) r dr``: equal to it for the exact
    solution, but it samples the field up to the reed edge, where the edge's departure zone
    leaves the free-streamline condition unmet, so it depends on that zone at large lift
    (docs/cfd.md: up to 2 % at 0.4 d, where the momentum value moves by < 1e-4 with the mesh
    and the zone). ``initial_lines``: first trial free streamlines (e.g. the ``curves`` of
    an earlier result), instead of the problem's first guess.
    """
    return _axisymmetric(section, tolerance=tolerance, resolution=resolution, fields=fields,
                         initial_lines=initial_lines)[0]


def _axisymmetric(section, *, tolerance, resolution, fields, initial_lines):
    from cfd.free_streamline_axi import reed_problem, solve_axisymmetric

    label = f" at lift {section.lift_m:.6g} m"
    sol = solve_axisymmetric(reed_problem(section), label=label,
                             tolerance=AXI_TOLERANCE if tolerance is None else tolerance,
                             resolution=AXI_RESOLUTION if resolution is None else resolution,
                             initial_lines=initial_lines)
    a_port = section.port_area
    a_ef = sol.flow_area  # U = 1 in the solver: Q / U
    pressure = sol.face_integral("b:reed", lambda q, ur, uz, nr, nz: 1.0 - q * q)
    jet_z = sol.face_integral("outlet", lambda q, ur, uz, nr, nz: uz * (ur * nr + uz * nz))
    a_fe = (1.0 + (a_ef / a_port) ** 2) * a_port - 2.0 * jet_z
    info = {
        "section": "axisymmetric",
        "cd_port": a_ef / a_port,
        "cd_curtain": a_ef / (math.pi * section.port_width_m * section.lift_m),
        "cf": a_fe / a_port,
        "force_area_momentum_m2": a_fe,
        "force_area_pressure_m2": pressure,
        "jet_axial_momentum_area_m2": 2.0 * jet_z,
        "iterations": sol.iterations,
        "remeshes": sol.remeshes,
        "residual": sol.residual,
        "dofs": int(sol.basis.N),
        "inlet": section.inlet,
    }
    mesh = axisymmetric_field_mesh(sol) if fields else None
    # the jet boundaries in section coordinates (r, z), for the report's flow-sections figure
    curves = {f"free_streamline_{side}": np.array(sol.lines[side]) for side in ("a", "b")} \
        if fields else {}
    return SectionFlow(effective_flow_area=a_ef, effective_force_area=a_fe,
                       reynolds_number=None, fields=mesh, info=info, curves=curves), sol.lines


def axisymmetric_field_mesh(sol):
    """The converged field as a ``meshio.Mesh`` of triangles (the mesh vertices) with point
    data ``stream_function`` (``psi / Psi``), ``speed_ratio``, ``velocity_ratio`` and
    ``pressure_coefficient`` (element values averaged to the vertices)."""
    import meshio

    mesh, basis = sol.mesh, sol.basis
    grad = basis.interpolate(sol.psi).grad  # (2, elements, points)
    x = basis.mapping.F(basis.X)
    ur = np.mean(-grad[1] / x[0], axis=1)
    uz = np.mean(grad[0] / x[0], axis=1)
    n_v = mesh.p.shape[1]
    count = np.bincount(mesh.t.ravel(), minlength=n_v).astype(float)
    ur_v = np.bincount(mesh.t.ravel(), weights=np.tile(ur, 3), minlength=n_v) / count
    uz_v = np.bincount(mesh.t.ravel(), weights=np.tile(uz, 3), minlength=n_v) / count
    speed = np.hypot(ur_v, uz_v)
    points = np.column_stack([mesh.p[0], mesh.p[1], np.zeros(n_v)])
    data = {"stream_function": sol.psi[:n_v] / sol.flow, "speed_ratio": speed,
            "pressure_coefficient": 1.0 - speed**2,
            "velocity_ratio": np.column_stack([ur_v, uz_v, np.zeros(n_v)])}
    return meshio.Mesh(points, [("triangle", mesh.t.T.copy())], point_data=data)


def solve(section: FlowSection, *, reynolds_number: float | None = None,
          tolerance: float | None = None, fields: bool = True) -> SectionFlow:
    """Backend entry (``cfd.registry``): full-section per-unit-depth areas of a planar section,
    3D areas of an axisymmetric one (:func:`solve_axisymmetric_section`)."""
    if section.kind == "axisymmetric":
        return solve_axisymmetric_section(section, tolerance=tolerance, fields=fields)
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
        "inlet": getattr(section, "inlet", "developed"),
    }
    for key in ("separation", "wetted_sharp_corners", "rejected"):
        if key in sol.info:
            info[key] = sol.info[key]
    mesh = field_mesh(section, sol) if fields else None
    curves = {}
    if fields:  # the jet boundaries the report draws (its flow-sections figure)
        for side in ("a", "b"):
            z = sol.free_streamline(side)
            curves[f"free_streamline_{side}"] = np.column_stack([z.real, z.imag])
    return SectionFlow(effective_flow_area=2.0 * half_width,
                       effective_force_area=2.0 * force_half, reynolds_number=None,
                       fields=mesh, info=info, curves=curves)


register_backend(NAME, solve, sections=("planar",), viscous=False,
                 opt_in_sections=("axisymmetric",),
                 description="free-streamline potential flow (Kirchhoff hodograph, planar; "
                 "axisymmetric trial-free-surface FEM on request)")
