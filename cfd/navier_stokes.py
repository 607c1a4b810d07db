"""Backend "navier_stokes": laminar steady viscous flow through a reed-valve flow section.

The section (``geometry.sections.FlowSection``: a CCW polygon in (x or r, z), z = 0 the seat
plane, the port passage at z < 0, the reed face at z = lift, edges tagged inlet / outlet / wall /
seat / reed / symmetry) is meshed with gmsh, made non-dimensional with the port diameter d and
the port mean velocity U_port, and solved with :mod:`cfd.navier_stokes_solver` at
Re = U_port d / nu (``docs/interfaces.md``, "Reynolds number").

Set-up (``docs/interfaces.md``, "dp0 in a solver"): developed inflow (plane Poiseuille over the
port width d_2D = d/2 for the planar section, Hagen-Poiseuille for the round port), no slip on
walls, seat and reed, symmetry line / axis, do-nothing outlet. Then

    dp0 = p_mean(seat plane) + rho U_port^2 / 2 - p_d,

with p_mean(seat plane) the section-mean pressure of the developed part of the passage
(z <= -1 d) extrapolated to z = 0 along the developed gradient (12 mu U / d_2D^2 planar,
32 mu U / d^2 round) and p_d the mean pressure on the outlet. A_ef = mdot / sqrt(2 rho dp0),
A_fe = F / dp0, F = integral of (p - p_d) over the reed face toward the port; planar values per
unit depth are scaled by the 2D -> 3D rule (times pi d / 2), axisymmetric ones are 3D already.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from cfd import navier_stokes_solver as core
from cfd.navier_stokes_mesh import Refinement, mesh_polygon
from cfd.navier_stokes_post import (  # noqa: F401  (re-exported: the module's public API)
    DEVELOPED_FROM_SEAT,
    _inlet_geometry,
    outlet_pressure,
    plenum_total_pressure,
    reed_forces,
    seat_plane_pressure,
)
from cfd.navier_stokes_solver import (
    FlowProblem,
    FlowSolution,
    NavierStokesConvergenceError,
    NavierStokesError,
    NewtonOptions,
)
from cfd.navier_stokes_warm import section_at_lift, transfer
from cfd.registry import SectionFlow, port_area_3d, register_backend

logger = logging.getLogger(__name__)

BACKEND = "navier_stokes"
#: default Reynolds-number cap (the case default, ``[<valve>.flow] reynolds_number``)
DEFAULT_REYNOLDS_NUMBER = 500.0
#: accepted range: below, inertia-free Stokes flow (use a small Re anyway); above, steady
#: laminar 2D solutions stop being credible for jets through reed gaps (docs/cfd.md)
REYNOLDS_RANGE = (1e-3, 2000.0)
#: grad-div coefficient gamma of the section solves (docs/cfd.md, "Nonlinear solve": without
#: it the under-resolved free jet folds the steady branch below Re 400 at small lifts)
GRAD_DIV = 1.0
#: the grad-div term acts beyond the outer edge of the seat land, ramping up to gamma over
#: this many port diameters; the port, the gap and the land are solved without it
GRAD_DIV_RAMP = 0.2
#: far-field grad-div coefficient of the retry after a stall (the smallest default discharge
#: lift, h/Rp 0.049, reaches Re 500 with it; docs/cfd.md "Nonlinear solve")
RETRY_GRAD_DIV = 3.0
#: continuation in lift (warm start), lift ratio of one Newton step: first, largest, smallest
#: (below it the lift is solved cold); docs/cfd.md "Warm start"
WARM_LIFT_RATIO = (1.15, 1.35, 1.04)
#: factorisations a Newton solve of one lift step may take: a step from a good predictor
#: converges in 1-4, one that needs more is failing (docs/cfd.md "Warm start")
WARM_MAX_FACTORISATIONS = 6
#: failed lift steps after which a lift is solved cold (1: give up at the first failure)
WARM_FAILURES = 1
#: largest ratio of two lifts a continuation in lift spans (two lift steps, 1.15 x 1.15^1.5
#: = 1.42); beyond it the lift is solved cold (docs/cfd.md "Warm start")
WARM_MAX_LIFT_RATIO = 1.45
WALL_TAGS = ("wall", "seat", "reed")
SYMMETRY_TAGS = ("symmetry", "axis")


@dataclass(frozen=True)
class MeshSettings:
    """Element sizes as fractions of the port diameter d (or of the lift in the gap).

    ``resolution`` divides every size (2 halves them all), for convergence studies.
    """

    resolution: float = 0.6  # the default: A_ef within ~1 % of the mesh limit at Re 500
    background: float = 0.12  # far field, in d
    passage: float = 0.06  # near port-passage walls and the seat plane, in d
    gap_cells: float = 5.0  # elements across the gap, h / size
    corner_factor: float = 0.35  # size at sharp corners relative to the gap size
    max_gap_size: float = 0.04  # gap size cap at large lift, in d
    jet: float = 0.03  # size in the zone around the sharp edges where the jets form, in d
    jet_radius: float = 0.3  # radius of that zone, in d
    uniform_refinements: int = 0  # split every triangle in four this many times (nested meshes)

    def scaled(self, factor: float) -> MeshSettings:
        return MeshSettings(**{**self.__dict__, "resolution": self.resolution * factor})


@dataclass(frozen=True)
class NavierStokesResult:
    """Result of one Navier-Stokes solve at one lift (3D SI areas, laminar at Re)."""

    kind: str
    lift_m: float
    port_diameter_m: float
    reynolds_number: float
    effective_flow_area_m2: float
    effective_force_area_m2: float
    force_area_momentum_m2: float  # A_fe from the momentum balance over the domain
    force_area_total_m2: float  # A_fe from pressure + shear over every reed-tagged edge
    dp0_nondim: float  # dp0 / (rho U_port^2)
    seat_pressure_nondim: float  # developed: seat-plane mean; plenum: plenum total pressure
    outlet_pressure_nondim: float
    n_unknowns: int
    n_triangles: int
    mesh_resolution: float
    newton_iterations: int
    wall_time_s: float
    solution: FlowSolution | None = field(default=None, repr=False, compare=False)
    grad_div: float = GRAD_DIV  # far-field grad-div coefficient of the solve
    warm_start_from_lift_m: float | None = None  # continuation in lift from this lift
    lift_steps: int = 0  # Newton solves of that continuation (0: cold, continuation in Re)

    @property
    def port_area_m2(self) -> float:
        return math.pi * self.port_diameter_m**2 / 4.0

    @property
    def cd_port(self) -> float:
        return self.effective_flow_area_m2 / self.port_area_m2

    @property
    def cf(self) -> float:
        return self.effective_force_area_m2 / self.port_area_m2


# ---------------------------------------------------------------------------------------------
# section handling
# ---------------------------------------------------------------------------------------------


def port_diameter_m(section) -> float:
    """3D port diameter d of a flow section (planar sections store d_2D = d / 2)."""
    d = getattr(section, "port_diameter_m", None)
    if d is not None and math.isfinite(d) and d > 0.0:
        return float(d)
    width = float(section.port_width_m)
    return 2.0 * width if section.kind == "planar" else width


def check_inputs(section, reynolds_number: float) -> None:
    """Raise :class:`NavierStokesError` for inputs the backend does not solve."""
    if section.kind not in ("planar", "axisymmetric"):
        raise NavierStokesError(
            f"section kind must be 'planar' or 'axisymmetric', got {section.kind!r}")
    lift = float(section.lift_m)
    if not (np.isfinite(lift) and lift > 0.0):
        raise NavierStokesError(
            f"lift_m must be > 0 for a Navier-Stokes solve, got {lift!r} (lift 0 is the flow "
            "table's defined limit, A_ef = 0 and A_fe = A_port + kappa A_land, not a solve)")
    lo, hi = REYNOLDS_RANGE
    re = float(reynolds_number)
    if not (np.isfinite(re) and lo <= re <= hi):
        raise NavierStokesError(
            f"[<valve>.flow] reynolds_number = {reynolds_number!r} is out of range "
            f"[{lo:g}, {hi:g}] for the laminar Navier-Stokes backend")
    tags = set(section.edge_tags)
    for needed in ("inlet", "outlet", "reed"):
        if needed not in tags:
            raise NavierStokesError(f"flow section has no '{needed}' edge (tags: {sorted(tags)})")
    unknown = tags - {"inlet", "outlet", *WALL_TAGS, *SYMMETRY_TAGS}
    if unknown:
        raise NavierStokesError(f"flow section has unknown edge tags {sorted(unknown)}")


def _refinements(section, v, h, settings: MeshSettings):
    """Gap size over the seat land (the narrow gap) and at the sharp edges; twice that along
    the reed face (the turning flow over the port); a passage size on the port walls."""
    r = settings.resolution
    gap = min(h / settings.gap_cells, settings.max_gap_size) / r
    tags = list(section.edge_tags)
    seat = tuple(i for i, t in enumerate(tags) if t == "seat")
    reed = tuple(i for i, t in enumerate(tags) if t == "reed")
    passage = tuple(i for i, t in enumerate(tags) if t in ("wall", "inlet"))
    corners = tuple(int(c) for c in getattr(section, "sharp_corners", ()) or ())
    out = [
        Refinement(size=2.0 * gap, radius=h, edges=reed, growth=0.25),
        Refinement(size=settings.passage / r, radius=0.0, edges=passage, growth=0.3),
    ]
    if seat:
        out.append(Refinement(size=gap, radius=1.2 * h, edges=seat, growth=0.25))
    if corners:
        out.append(Refinement(size=settings.corner_factor * gap, radius=0.5 * gap,
                              vertices=corners, growth=0.15))
        # where the jets form: a moderately fine zone around the sharp edges
        out.append(Refinement(size=settings.jet / r, radius=settings.jet_radius,
                              vertices=corners, growth=0.15))
    return out


def mesh_section(section, settings: MeshSettings | None = None):
    """Non-dimensional mesh (lengths in port diameters) of a flow section."""
    settings = settings or MeshSettings()
    d = port_diameter_m(section)
    v = np.asarray(section.vertices_m, dtype=float) / d
    h = float(section.lift_m) / d
    pmesh = mesh_polygon(v, list(section.edge_tags),
                         size=settings.background / settings.resolution,
                         refinements=_refinements(section, v, h, settings),
                         name=f"{section.kind} flow section at lift {section.lift_m * 1e3:.4g} mm")
    if settings.uniform_refinements > 0:
        pmesh = replace(pmesh, mesh=pmesh.mesh.refined(int(settings.uniform_refinements)))
    return pmesh


def _problem(mesh, axisymmetric, port_half_width=None, grad_div=GRAD_DIV):
    """Developed inflow with port mean velocity 1: over the port itself (``developed``) or, for
    a plenum-fed section, over the plenum's far boundary with the mean velocity scaled by the
    area ratio (``port_half_width`` nondim)."""
    a, _ = _inlet_geometry(mesh, axisymmetric)
    mean = 1.0 if port_half_width is None else \
        (port_half_width / a) ** (2 if axisymmetric else 1)
    peak = (2.0 if axisymmetric else 1.5) * mean  # developed profile with that mean

    def inflow(x):
        return np.vstack([np.zeros_like(x[0]), peak * (1.0 - (x[0] / a) ** 2)])

    tags = set(mesh.boundaries)
    bc = {"inlet": inflow, **{t: None for t in WALL_TAGS if t in tags}}
    sym = tuple(t for t in SYMMETRY_TAGS if t in tags)
    region = _far_field(mesh)
    return FlowProblem(mesh, axisymmetric=axisymmetric, velocity_bc=bc, symmetry=sym,
                       grad_div=grad_div if region is not None else 0.0,
                       grad_div_region=region)


def _far_field(mesh):
    """Weight of the grad-div term: 0 over the port, the gap and the seat land (up to the
    land's outer edge, or the reed tip without a land), rising linearly to 1 over
    ``GRAD_DIV_RAMP`` port diameters beyond (the jet leaving the gap, through the recess and
    the coarse far field). ``None`` (no grad-div term) for a mesh with neither (no gap)."""
    tags = [t for t in ("seat", "reed") if t in mesh.boundaries]
    if not tags:
        return None
    f = mesh.boundaries[tags[0]]
    edge = float(mesh.p[0, mesh.facets[:, f]].max())

    def region(x):
        return np.clip((x[0] - edge) / GRAD_DIV_RAMP, 0.0, 1.0)

    return region


# ---------------------------------------------------------------------------------------------
# cold and warm solves
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Setup:
    axi: bool
    d: float
    port_half: float | None
    reynolds_number: float
    options: NewtonOptions | None
    where: str


@dataclass(frozen=True)
class _Run:
    solution: FlowSolution
    pmesh: object
    mesh: MeshSettings
    grad_div: float
    warm_from_lift_m: float | None = None
    lift_steps: int = 0
    factorisations: int = 0  # over every Newton solve of a continuation in lift

    @property
    def newton_iterations(self) -> int:
        return self.factorisations or self.solution.newton_iterations


def _cold(section, mesh, grad_div, setup, pmesh=None, start=None):
    pmesh = pmesh or mesh_section(section, mesh)
    sol = core.solve(_problem(pmesh.mesh, setup.axi, setup.port_half, grad_div),
                     setup.reynolds_number, options=setup.options, where=setup.where,
                     start=start)
    return _Run(sol, pmesh, mesh, grad_div)


def _retry_grad_div(section, mesh, gamma, setup, pmesh, stalled):
    """The stronger far-field grad-div retry on the same mesh: first by continuation in Re
    from the stalled continuation's last converged state (``stalled.state`` at
    ``stalled.reynolds_number_reached``), then, if that does not converge, from Stokes flow
    (docs/cfd.md, "Far-field grad-div term")."""
    if stalled.state is not None:
        try:
            return _cold(section, mesh, gamma, setup, pmesh=pmesh,
                         start=(stalled.reynolds_number_reached, stalled.state))
        except NavierStokesConvergenceError as exc:
            logger.info("%s; grad-div %g from Stokes flow", exc, gamma)
    return _cold(section, mesh, gamma, setup, pmesh=pmesh)


def _cold_solve(section, mesh, grad_div, retry_grad_div, retry_factor, setup):
    """Continuation in Re from Stokes flow; on a stall, once more with the stronger far-field
    grad-div term (the stall is an under-resolved jet, docs/cfd.md "Limits"), from the stalled
    state, then once on a finer mesh."""
    pmesh = mesh_section(section, mesh)
    try:
        return _cold(section, mesh, grad_div, setup, pmesh=pmesh)
    except NavierStokesConvergenceError as first:
        errors, tries = [first], []
        if grad_div > 0.0 and retry_grad_div > grad_div:
            tries.append((mesh, retry_grad_div, f"far-field grad-div {retry_grad_div:g}"))
        if retry_factor > 1.0:
            tries.append((mesh.scaled(retry_factor), grad_div,
                          f"a mesh {retry_factor:.2g} times finer"))
        if not tries:
            raise
        for settings, gamma, what in tries:
            logger.warning("%s; retrying with %s", errors[-1], what)
            try:
                if settings is mesh:
                    return _retry_grad_div(section, mesh, gamma, setup, pmesh, first)
                return _cold(section, settings, gamma, setup)
            except NavierStokesConvergenceError as exc:
                errors.append(exc)
        reached = max(e.reynolds_number_reached for e in errors)
        raise NavierStokesConvergenceError(
            f"{errors[-1]} (also with {' and with '.join(t[2] for t in tries)}; largest Re "
            f"reached at this lift: {reached:.4g})",
            reynolds_number_reached=reached,
            reynolds_number_failed=errors[-1].reynolds_number_failed) from None


def _no_warm_start(old, h_old, h_new, grad_div) -> str:
    """Why the lift ``h_new`` is not started from the solution ``old`` at ``h_old`` ("" when
    it is), docs/cfd.md "Warm start":

    - ``old`` was solved with the stronger grad-div retry: another discrete problem (its far
      field is penalised three times as strongly); the continuation in lift from it failed
      at its second lift step (11 factorisations) at the next lift of the default discharge
      table;
    - the lifts differ by more than ``WARM_MAX_LIFT_RATIO`` (three lift steps or more): at
      Re 500 such continuations (the second and third lifts of the default tables, ratios 2
      and 1.5) failed, after up to 13 factorisations, or cost as much as the cold solve.

    The cold solve that follows a failed try does not depend on it, so starting it at once
    gives the same result."""
    if old.problem.grad_div not in (0.0, float(grad_div)):
        return f"solved with grad-div {old.problem.grad_div:g}, this lift {float(grad_div):g}"
    ratio = max(h_new / h_old, h_old / h_new)
    if ratio > WARM_MAX_LIFT_RATIO:
        return f"lift ratio {ratio:.3g} > {WARM_MAX_LIFT_RATIO:g}"
    return ""


def _warm_solve(section, warm_from, mesh, grad_div, setup):
    """Continuation in lift at the target Re from ``warm_from = (solution, lift_m)``: Newton
    from the transferred state at each lift step; the steps are chosen adaptively in log(h)
    (first ``WARM_LIFT_RATIO[0]``, grown by 1.5 after a converged step up to
    ``WARM_LIFT_RATIO[1]``, halved after a failed one down to ``WARM_LIFT_RATIO[2]``), each
    Newton solve capped at ``WARM_MAX_FACTORISATIONS``. ``None`` (the caller solves cold)
    after ``WARM_FAILURES`` failed steps or when the steps become too small."""
    old, h_old = warm_from
    h_new = float(section.lift_m)
    if not (old is not None and h_old > 0.0 and old.reynolds_number == setup.reynolds_number):
        return None
    why = _no_warm_start(old, h_old, h_new, grad_div)
    if why:
        logger.info("%s: no continuation in lift from %.4g mm (%s); solving cold", setup.where,
                    h_old * 1e3, why)
        return None
    first, largest, smallest = (math.log(r) for r in WARM_LIFT_RATIO)
    target = math.log(h_new / h_old)
    sol, done, step, steps, total, failures = old, 0.0, first, 0, 0, 0
    options = setup.options or NewtonOptions()
    options = replace(options, max_iterations=min(options.max_iterations,
                                                  WARM_MAX_FACTORISATIONS))
    while abs(target - done) > 1e-12:
        nxt = done + math.copysign(min(step, abs(target - done)), target)
        last = abs(target - nxt) <= 1e-12
        h_from, lift = h_old * math.exp(done), (h_new if last else h_old * math.exp(nxt))
        sec = section if last else section_at_lift(section, lift)
        pmesh = mesh_section(sec, mesh)
        problem = _problem(pmesh.mesh, setup.axi, setup.port_half, grad_div)
        trial = core.solve_from(problem, setup.reynolds_number,
                                partial(transfer, sol, h_from / setup.d, lift / setup.d),
                                options=options)
        steps += 1
        if trial is None:
            step *= 0.5
            failures += 1
            if step < smallest or failures >= WARM_FAILURES:
                logger.info("%s: continuation in lift from %.4g mm stalled at %.4g mm; "
                            "solving cold", setup.where, h_old * 1e3, h_from * 1e3)
                return None
            continue
        sol, done, total = trial, (target if last else nxt), total + trial.newton_iterations
        step = min(largest, 1.5 * step)
    return _Run(sol, pmesh, mesh, grad_div, warm_from_lift_m=float(h_old), lift_steps=steps,
                factorisations=total)


# ---------------------------------------------------------------------------------------------
# entry point
# ---------------------------------------------------------------------------------------------


def solve_section(section, *, reynolds_number: float = DEFAULT_REYNOLDS_NUMBER,
                  mesh: MeshSettings | None = None, options: NewtonOptions | None = None,
                  keep_solution: bool = False, retry_factor: float = 1.5,
                  grad_div: float = GRAD_DIV, retry_grad_div: float = RETRY_GRAD_DIV,
                  warm_from: tuple[FlowSolution, float] | None = None) -> NavierStokesResult:
    """Laminar steady flow through ``section`` at ``reynolds_number``; 3D areas in m^2.

    ``warm_from = (solution, lift_m)``: a converged solution of the same section at another
    lift (same Re, mesh settings and grad-div), the initial guess of a continuation in lift
    (:mod:`cfd.navier_stokes_warm`); when it does not converge the lift is solved cold. A cold
    solve whose continuation in Re stalls is retried with the far-field grad-div coefficient
    ``retry_grad_div``, then on a mesh ``retry_factor`` times finer (``docs/cfd.md``)."""
    check_inputs(section, reynolds_number)
    axi = section.kind == "axisymmetric"
    d = port_diameter_m(section)
    plenum = getattr(section, "inlet", "developed") == "plenum"
    port_half = 0.5 * float(section.port_width_m) / d if plenum else None
    mesh = mesh or MeshSettings()
    where = f"lift {section.lift_m * 1e3:.4g} mm ({section.kind}, Re {reynolds_number:g})"
    setup = _Setup(axi=axi, d=d, port_half=port_half, reynolds_number=float(reynolds_number),
                   options=options, where=where)
    run = None
    if warm_from is not None:
        run = _warm_solve(section, warm_from, mesh, grad_div, setup)
    if run is None:
        run = _cold_solve(section, mesh, grad_div, retry_grad_div, retry_factor, setup)
    sol, pmesh, mesh = run.solution, run.pmesh, run.mesh
    p_d = outlet_pressure(sol)
    if plenum:  # dp0 = upstream plenum total pressure - outlet static pressure
        p_seat = plenum_total_pressure(sol)
        dp0 = p_seat - p_d
    else:
        p_seat = seat_plane_pressure(sol, reynolds_number=float(reynolds_number))
        dp0 = p_seat + 0.5 - p_d
    if not dp0 > 0.0:
        raise NavierStokesConvergenceError(
            f"non-physical solution at {where}: dp0 / (rho U^2) = {dp0:.3g} <= 0")
    forces = reed_forces(sol, p_d)
    a_port = math.pi * d**2 / 4.0
    # 3D force area per unit nondim force: planar 2 halves x pi d / 2 depth; axi 2 pi rad
    scale = (2.0 * math.pi / 2.0 if not axi else 2.0 * math.pi) * d**2 / dp0
    return NavierStokesResult(
        kind=section.kind, lift_m=float(section.lift_m), port_diameter_m=d,
        reynolds_number=float(reynolds_number),
        effective_flow_area_m2=a_port / math.sqrt(2.0 * dp0),
        effective_force_area_m2=forces["face"] * scale,
        force_area_momentum_m2=forces["momentum"] * scale,
        force_area_total_m2=forces["total"] * scale,
        dp0_nondim=dp0, seat_pressure_nondim=p_seat, outlet_pressure_nondim=p_d,
        n_unknowns=sol.n_unknowns, n_triangles=pmesh.n_triangles,
        mesh_resolution=mesh.resolution,
        newton_iterations=run.newton_iterations, wall_time_s=sol.wall_time_s,
        solution=sol if keep_solution else None, grad_div=run.grad_div,
        warm_start_from_lift_m=run.warm_from_lift_m, lift_steps=run.lift_steps)


# ---------------------------------------------------------------------------------------------
# the registered backend (cfd.registry contract)
# ---------------------------------------------------------------------------------------------


def zero_lift_force_area(kind: str, port_diameter_m: float, seat_land_width_m: float) -> float:
    """Viscous limit A_fe(0) = A_port + kappa A_land (``docs/interfaces.md``, "Lift 0"): the
    lubrication pressure over the land falls linearly (planar, kappa = 1/2, land area by the
    2D -> 3D rule pi d s) or logarithmically (radial, kappa = 1/(2 ln(Ro/Ri)) -
    Ri^2/(Ro^2 - Ri^2), land area pi (Ro^2 - Ri^2))."""
    d, s = float(port_diameter_m), float(seat_land_width_m)
    a_port = port_area_3d(d)
    if s <= 0.0:
        return a_port
    if kind == "planar":
        return a_port + 0.5 * math.pi * d * s
    ri, ro = d / 2.0, d / 2.0 + s
    kappa = 1.0 / (2.0 * math.log(ro / ri)) - ri**2 / (ro**2 - ri**2)
    return a_port + kappa * math.pi * (ro**2 - ri**2)


def _fields(section, result: NavierStokesResult):
    """meshio mesh of the field: SI coordinates, velocity / U_port, (p - p_d) / (rho U^2)."""
    import meshio

    sol = result.solution
    mesh = sol.problem.mesh
    d = result.port_diameter_m
    bu = sol.basis_u
    vel = np.zeros((mesh.p.shape[1], 3))
    vel[:, 0] = sol.velocity[bu.nodal_dofs[0]]
    vel[:, 1] = sol.velocity[bu.nodal_dofs[1]]
    pts = np.zeros((mesh.p.shape[1], 3))
    pts[:, :2] = mesh.p.T * d
    return meshio.Mesh(pts, [("triangle", mesh.t.T.copy())], point_data={
        "velocity_over_u_port": vel,
        "pressure_over_rho_u_port2": sol.pressure[: mesh.p.shape[1]]
        - result.outlet_pressure_nondim})


def solve_backend(section, *, reynolds_number: float | None = None,
                  mesh_resolution: float | None = None, newton: NewtonOptions | None = None,
                  fields: bool = True, retry_factor: float = 1.5, warm_from=None) -> SectionFlow:
    """``cfd.registry`` entry: one section, one lift. Planar values per unit depth of the full
    two-sided section, axisymmetric values in 3D (the table applies the 2D -> 3D rule)."""
    return _section_flow(section, _backend_result(section, reynolds_number, mesh_resolution,
                                                  newton, retry_factor, warm_from), fields)


def solve_backend_sequence(sections, *, reynolds_number: float | None = None,
                           mesh_resolution: float | None = None,
                           newton: NewtonOptions | None = None, fields: bool = True,
                           retry_factor: float = 1.5,
                           warm_start: bool = True) -> list[SectionFlow]:
    """``cfd.registry`` sequence entry (the lifts of one table): the lifts are solved from the
    smallest up, the first cold (continuation in Re from Stokes flow), each next one
    (``warm_start``) by continuation in lift from the one solved before it
    (:func:`solve_section`, ``warm_from``), falling back to a cold solve when that stalls;
    returned in the order given. The order of the solves depends only on the lifts, so the
    results do not depend on the order given. Upward, not downward: the smallest lifts are
    where two steady states were found at Re 500 (docs/cfd.md, "Warm start"), and starting
    there cold keeps the branch of the cold solves."""
    sections = list(sections)
    order = sorted(range(len(sections)), key=lambda i: (float(sections[i].lift_m), i))
    out: list[SectionFlow | None] = [None] * len(sections)
    previous = None
    for i in order:
        sec = sections[i]
        res = _backend_result(sec, reynolds_number, mesh_resolution, newton, retry_factor,
                              previous if warm_start else None)
        out[i] = _section_flow(sec, res, fields)
        previous = (res.solution, res.lift_m) if _same_family(sec, sections[order[0]]) else None
    return out


def _same_family(section, reference) -> bool:
    """Whether ``section`` is ``reference`` at another lift (the warm-start map applies)."""
    if section.kind != reference.kind or len(section.vertices_m) != len(reference.vertices_m):
        return False
    moved = section_at_lift(reference, float(section.lift_m)).vertices_m
    scale = float(np.ptp(reference.vertices_m))
    return bool(np.allclose(moved, section.vertices_m, rtol=0.0, atol=1e-12 * scale)
                and section.edge_tags == reference.edge_tags)


def _backend_result(section, reynolds_number, mesh_resolution, newton, retry_factor, warm_from):
    re = DEFAULT_REYNOLDS_NUMBER if reynolds_number is None else float(reynolds_number)
    settings = MeshSettings() if mesh_resolution is None else \
        MeshSettings(resolution=float(mesh_resolution))
    return solve_section(section, reynolds_number=re, mesh=settings, options=newton,
                         keep_solution=True, retry_factor=retry_factor, warm_from=warm_from)


def _section_flow(section, res: NavierStokesResult, fields: bool) -> SectionFlow:
    re = res.reynolds_number
    per_depth = 2.0 / (math.pi * res.port_diameter_m)  # inverse of the 2D -> 3D rule
    k = per_depth if section.kind == "planar" else 1.0
    info = {
        "reynolds_number": re, "laminar": True, "n_unknowns": res.n_unknowns,
        "n_triangles": res.n_triangles, "newton_iterations": res.newton_iterations,
        "wall_time_s": res.wall_time_s, "dp0_over_rho_u2": res.dp0_nondim,
        "cd_port": res.cd_port, "cf": res.cf,
        "effective_force_area_momentum": res.force_area_momentum_m2 * k,
        "mesh_resolution": res.mesh_resolution,
        "inlet": getattr(section, "inlet", "developed"),
        "grad_div": res.grad_div, "warm_start_from_lift_m": res.warm_start_from_lift_m,
        "lift_steps": res.lift_steps,
    }
    return SectionFlow(effective_flow_area=res.effective_flow_area_m2 * k,
                       effective_force_area=res.effective_force_area_m2 * k,
                       reynolds_number=re, fields=_fields(section, res) if fields else None,
                       info=info)


register_backend(BACKEND, solve_backend, sections=("planar", "axisymmetric"), viscous=True,
                 zero_lift_force_area=zero_lift_force_area, solve_sequence=solve_backend_sequence,
                 description="laminar steady Navier-Stokes (scikit-fem Taylor-Hood P2/P1, "
                             "Newton with continuation in Re), labelled with its Re")
