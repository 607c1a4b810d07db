"""Backend "navier_stokes" on reed-valve flow sections (cfd.navier_stokes).

References
- Lubrication (viscous) flow in a thin gap: plane Poiseuille channel, dp/dx = 12 mu q / h^3
  per side, and radial flow between parallel disks, dp = 6 mu Q ln(r2/r1) / (pi h^3)
  (e.g. White, Viscous Fluid Flow, 3rd ed., sec. 3-3 and problem 3-40; Batchelor, An
  Introduction to Fluid Dynamics, sec. 4.8). Tolerance 2 % (the issue's), measured ~0.1 %.
- Lift-0 limit A_fe -> A_port + kappa A_land (docs/interfaces.md, "Lift 0"), from the same
  lubrication profiles over the land.
- Momentum balance: steady control-volume z-momentum over the whole domain, whose
  reed-face term must equal the reed-face pressure force (A_fe).
- Mesh convergence: observed order of A_ef from np.polyfit over four meshes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cfd.errors import FlowConvergenceError, FlowError
from cfd.navier_stokes import (
    MeshSettings,
    NavierStokesError,
    solve_backend,
    solve_section,
    zero_lift_force_area,
)
from cfd.navier_stokes_solver import NewtonOptions
from cfd.registry import get_backend
from cfd.table import flow_table
from geometry.errors import GeometryError
from geometry.sections import FlowSection, flow_section
from tests.cfd.ns_support import COARSE, D, S, W
from tests.cfd.ns_support import suction_section as _section


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["planar", "axisymmetric"])
def test_low_reynolds_gap_flow_matches_lubrication(kind):
    """Re = 1, lift 0.02 d over a wide land (s = d/4, h/s = 0.08): the pressure drop between
    30 % and 70 % of the land equals the lubrication closed form within 2 %, and A_fe is
    within 2 % of the viscous lift-0 limit A_port + kappa A_land (the rest of the face sees
    the port pressure, the overhang the outlet pressure; O(h/s) entrance effects)."""
    h, s, re = 0.02, 0.25, 1.0  # in port diameters
    sec = flow_section(kind, lift_m=h * D, port_diameter_m=D, reed_width_m=2 * D,
                       seat_land_width_m=s * D)
    res = solve_section(sec, reynolds_number=re, mesh=COARSE, keep_solution=True)
    a = 0.25 if kind == "planar" else 0.5  # port half-width in d (d_2D = d/2 planar)
    x1, x2 = a + 0.3 * s, a + 0.7 * s
    p1, p2 = res.solution.pressure_at(np.array([[x1, x2], [h / 2, h / 2]]))
    if kind == "planar":  # q per side = U d_2D / 2 = U d / 4 -> 12 q dx / (Re h^3)
        closed = 3.0 * (x2 - x1) / (re * h**3)
    else:  # Q = U pi d^2 / 4 -> 6 Q ln(r2/r1) / (pi Re h^3)
        closed = 1.5 * math.log(x2 / x1) / (re * h**3)
    assert (p1 - p2) == pytest.approx(closed, rel=0.02)
    limit = zero_lift_force_area(kind, D, s * D)
    assert res.effective_force_area_m2 == pytest.approx(limit, rel=0.02)
    assert res.reynolds_number == re


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["planar", "axisymmetric"])
def test_force_area_from_pressure_matches_momentum_balance(kind):
    """Lift 0.1 d at Re 100: A_fe from the reed-face pressure and from the z-momentum balance
    over all other boundaries (inlet, outlet, walls; pressure, shear and momentum flux) agree
    within 1 % (the floor of the recess carries a large r-weighted area, so small pressure
    errors there dominate the balance; at Re 1 they agree to 1e-4)."""
    res = solve_section(_section(kind, 0.1), reynolds_number=100.0, mesh=COARSE)
    assert res.force_area_momentum_m2 == pytest.approx(res.effective_force_area_m2, rel=0.01)
    # on a no-slip flat face the viscous normal stress vanishes (du_z/dz = 0 by continuity):
    # face pressure = total reed-face force, up to discretisation (~0.1 % on this mesh)
    assert res.force_area_total_m2 == pytest.approx(res.effective_force_area_m2, rel=5e-3)
    assert 0.0 < res.cd_port < 1.2 and res.cf > 0.5


@pytest.mark.slow
def test_mesh_convergence_of_effective_flow_area():
    """A_ef at lift 0.1 d, axisymmetric, Re 1, on three nested meshes (each triangle split in
    four): successive differences fall with an observed order near 1 (P2/P1 is second order
    for smooth flow; the re-entrant sharp edges limit it; measured 1.05 at this lift) and the
    finest step changes A_ef by less than 0.5 %."""
    sec = _section("axisymmetric", 0.1)
    spacing = np.array([1.0, 0.5, 0.25])
    areas = np.array([solve_section(sec, reynolds_number=1.0,
                                    mesh=MeshSettings(resolution=0.2, uniform_refinements=k),
                                    retry_factor=1.0).effective_flow_area_m2
                      for k in range(3)])
    diffs = np.abs(np.diff(areas))
    order = np.polyfit(np.log(spacing[:-1]), np.log(diffs), 1)[0]
    assert 0.8 <= order <= 2.5, (areas, order)
    assert diffs[-1] / areas[-1] < 5e-3


@pytest.mark.slow
def test_potential_against_navier_stokes_on_the_reed_section():
    """Same planar reed section (lift 0.1 d) with both backends, Navier-Stokes at Re 500 (the
    default cap, the highest reached at this lift). A report more than a check (docs/cfd.md,
    "Potential against Navier-Stokes"): A_fe agree within 10 % (measured -5 %: the pressure
    over the port is close to dp0 in both), A_ef within 30 % (measured +24 %; the two models
    differ in how the jet contracts after the port edge)."""
    sec = _section("planar", 0.1)
    pot = get_backend("potential").solve(sec, fields=False)
    ns = get_backend("navier_stokes").solve(sec, reynolds_number=500.0, mesh_resolution=0.5,
                                            fields=False, retry_factor=1.0)
    assert ns.reynolds_number == 500.0 and ns.info["laminar"]
    assert ns.effective_flow_area == pytest.approx(pot.effective_flow_area, rel=0.30)
    assert ns.effective_force_area == pytest.approx(pot.effective_force_area, rel=0.10)


def test_table_through_the_registry_carries_re_and_lift_zero_limit():
    """flow_table with the navier_stokes backend: Re in the metadata, A_ef(0) = 0,
    A_fe(0) = A_port + kappa A_land (planar kappa = 1/2, land area pi d s by the 2D -> 3D
    rule), and the planar row equal to the 3D value of solve_section (2D -> 3D rule)."""
    table = flow_table("navier_stokes", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                       section="planar", lifts_m=[0.1 * D], reynolds_number=20.0,
                       mesh_resolution=0.4, fields=False)
    assert table.reynolds_number == 20.0 and table.backend == "navier_stokes"
    assert table.effective_flow_area_m2[0] == 0.0
    a_port = math.pi * D**2 / 4
    assert table.effective_force_area_m2[0] == pytest.approx(a_port + math.pi * D * S / 2,
                                                             rel=1e-12)
    direct = solve_section(_section("planar", 0.1), reynolds_number=20.0,
                           mesh=MeshSettings(resolution=0.4))
    assert table.effective_flow_area_m2[1] == pytest.approx(direct.effective_flow_area_m2,
                                                            rel=1e-9)
    assert table.effective_force_area_m2[1] == pytest.approx(direct.effective_force_area_m2,
                                                             rel=1e-9)
    ro, ri = D / 2 + S, D / 2
    kappa = 1 / (2 * math.log(ro / ri)) - ri**2 / (ro**2 - ri**2)
    assert zero_lift_force_area("axisymmetric", D, S) == pytest.approx(
        a_port + kappa * math.pi * (ro**2 - ri**2), rel=1e-12)


def test_bad_input_gives_clear_errors():
    sec = _section("planar", 0.1)
    with pytest.raises(NavierStokesError, match=r"reynolds_number = 50000.*out of range"):
        solve_section(sec, reynolds_number=5e4)
    with pytest.raises(FlowError, match="reynolds_number"):
        solve_section(sec, reynolds_number=float("nan"))
    with pytest.raises(GeometryError, match="lift"):  # lift 0 is the table's limit
        _section("planar", 0.0)
    with pytest.raises(FlowError, match="above the stop"):
        flow_table("navier_stokes", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   lifts_m=[2e-3], stop_lift_m=1e-3, reynolds_number=100.0)
    verts = np.array(sec.vertices_m, dtype=float)
    verts[1] = verts[0]  # the inlet edge collapses: the polygon does not close properly
    with pytest.raises(GeometryError, match="does not close"):
        FlowSection(kind="planar", lift_m=sec.lift_m, port_width_m=sec.port_width_m,
                    reed_width_m=sec.reed_width_m, land_width_m=sec.land_width_m,
                    vertices_m=verts, edge_tags=sec.edge_tags, sharp_corners=sec.sharp_corners)


def test_non_converging_solve_names_the_lift():
    """One Newton step per continuation step (one factorisation, no chord step) and no step
    shrinking: the solve must fail
    with a FlowConvergenceError that names the lift (in mm) and the Reynolds number."""
    sec = _section("axisymmetric", 0.05)
    opts = NewtonOptions(max_iterations=1, chord_steps=1, min_ratio=1.5)
    with pytest.raises(FlowConvergenceError, match=r"lift 0\.325 mm .*Re 500") as info:
        solve_backend(sec, reynolds_number=500.0, mesh_resolution=0.3, newton=opts,
                      fields=False, retry_factor=1.0)
    # no step converged: the error says so and suggests no Re
    assert info.value.reynolds_number_reached == 0.0
    assert 0.0 < info.value.reynolds_number_failed <= 500.0
    assert "no continuation step converged" in str(info.value)


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "lift_over_d"), [("axisymmetric", 0.4 / 9.0),
                                                   ("planar", 0.025)])
def test_small_lifts_converge_at_re_500(kind, lift_over_d):
    """Issue 11 item 6: at Re 500 the default mesh gives a steady solution down to the
    smallest lifts, h/Rp = 0.05 (0.025 d) and the smallest default lift of the suction valve
    (0.4 d / 9 = 0.044 d), which without the grad-div term stalled at a spurious fold near
    Re 370 (docs/cfd.md, "Limits": the fold is absent on the nested-refined mesh). The
    converged state satisfies the solver tolerance; its coefficients lie between the lift-0
    limit of A_ef (0) and the port area, and A_fe near the port area (Cf 0.85-1.1 at these
    lifts, measured 0.93-0.97)."""
    sec = _section(kind, lift_over_d)
    res = solve_section(sec, reynolds_number=500.0, retry_factor=1.0)
    assert res.reynolds_number == 500.0
    assert 0.0 < res.cd_port < 0.2
    assert 0.85 < res.cf < 1.1


@pytest.mark.slow
def test_grad_div_term_does_not_change_resolved_coefficients():
    """The grad-div term gamma (div u, div v) vanishes for the exact solution (Olshanskii &
    Reusken, Math. Comp. 73 (2004) 1699-1718) and acts only in the far field here: where the
    unstabilised Taylor-Hood solution converges (Re 200, lift 0.1 d, both sections) both give
    the same A_ef and A_fe within 1 % (measured: see docs/cfd.md, "Nonlinear solve")."""
    for kind in ("axisymmetric", "planar"):
        sec = _section(kind, 0.1)
        plain = solve_section(sec, reynolds_number=200.0, grad_div=0.0, retry_factor=1.0)
        stab = solve_section(sec, reynolds_number=200.0, retry_factor=1.0)
        assert stab.effective_flow_area_m2 == pytest.approx(plain.effective_flow_area_m2,
                                                             rel=0.01)
        assert stab.effective_force_area_m2 == pytest.approx(plain.effective_force_area_m2,
                                                             rel=0.01)
