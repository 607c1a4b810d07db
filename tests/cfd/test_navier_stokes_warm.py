"""Continuation in lift (warm start) of the navier_stokes backend (cfd.navier_stokes_warm).

What is checked, and against what
- The transfer of a state onto the same lift is the identity (the Piola map of the lift change
  is the identity, the probes interpolate a P2 / P1 field exactly at the nodes of its own
  mesh): to round-off.
- A warm-started lift is the same discrete solution as the cold solve (continuation in Re from
  Stokes flow) of the same section: both stop when Newton's velocity update is below 1e-9
  (``NewtonOptions.tolerance``) and Newton converges quadratically, so A_ef and A_fe agree to
  far below that; tolerance 1e-7 relative (measured: see docs/cfd.md, "Warm start").
- A table's lifts are solved in an order fixed by the lifts alone: the order the sections
  come in does not change a digit; the number of workers changes only which lifts start cold
  (within the tolerance above).
- Issue 11 item 6: the smallest default discharge lift (1 mm / 9, h/Rp 0.0494) reaches Re 500
  on the default mesh (it stalled at Re 393.9 with the far-field grad-div coefficient 1; the
  retry with 3 converges). The grad-div term vanishes for the exact solution (Olshanskii &
  Reusken, Math. Comp. 73 (2004) 1699-1718), so it may move the coefficients only by the
  discretisation error, checked against the coefficient-1 solve at the next lift.
- The grad-div retry starts from the stalled continuation's last converged state
  (``NavierStokesConvergenceError.state``) instead of Stokes flow: at that lift it arrives at
  the same discrete solution as the retry from Stokes flow (both meet the 1e-9 Newton
  tolerance; SAME_SOLUTION_RTOL); the mechanism (a continuation in Re that starts from a
  given state, ``navier_stokes_solver.solve(start=...)``) is checked on the coarse mesh at
  Re 200 against the continuation from Stokes flow.
"""

from __future__ import annotations

import numpy as np
import pytest

from cfd.navier_stokes import (
    mesh_section,
    solve_backend_sequence,
    solve_section,
)
from cfd.navier_stokes_warm import section_at_lift, transfer
from cfd.table import flow_table
from geometry.sections import flow_section
from tests.cfd.ns_support import COARSE, D, S, W, suction_section

#: warm against cold: both meet Newton's 1e-9 velocity-update tolerance (module docstring)
SAME_SOLUTION_RTOL = 1e-7


def _section(lift_over_d, kind="axisymmetric"):
    return suction_section(kind, lift_over_d)


def test_section_at_lift_is_the_section_built_at_that_lift():
    """Moving the vertices above the seat plane by the change of lift gives the polygon that
    geometry.sections builds at the new lift (same tags, same sharp corners)."""
    for kind in ("axisymmetric", "planar"):
        moved = section_at_lift(_section(0.1, kind), 0.07 * D)
        built = _section(0.07, kind)
        np.testing.assert_allclose(moved.vertices_m, built.vertices_m, rtol=0, atol=1e-15)
        assert moved.edge_tags == built.edge_tags
        assert moved.sharp_corners == built.sharp_corners
        assert moved.lift_m == pytest.approx(built.lift_m, rel=1e-15)


def test_transfer_onto_the_same_lift_is_the_identity():
    res = solve_section(_section(0.1), reynolds_number=20.0, mesh=COARSE, keep_solution=True,
                        retry_factor=1.0)
    sol = res.solution
    x = transfer(sol, 0.1, 0.1, sol.basis_u, sol.basis_p)
    state = np.concatenate([sol.velocity, sol.pressure])
    np.testing.assert_allclose(x, state, rtol=0, atol=1e-12 * np.abs(state).max())


@pytest.mark.slow
def test_warm_start_gives_the_cold_solution_with_fewer_factorisations():
    """Lift 0.08 d at Re 200 from the solution at 0.1 d: the same A_ef, A_fe as the cold solve
    (SAME_SOLUTION_RTOL) in fewer factorisations."""
    upper = solve_section(_section(0.1), reynolds_number=200.0, mesh=COARSE,
                          keep_solution=True, retry_factor=1.0)
    sec = _section(0.08)
    cold = solve_section(sec, reynolds_number=200.0, mesh=COARSE, retry_factor=1.0)
    warm = solve_section(sec, reynolds_number=200.0, mesh=COARSE, retry_factor=1.0,
                         warm_from=(upper.solution, upper.lift_m))
    assert cold.lift_steps == 0 and cold.warm_start_from_lift_m is None
    assert warm.lift_steps >= 1 and warm.warm_start_from_lift_m == upper.lift_m
    assert warm.effective_flow_area_m2 == pytest.approx(cold.effective_flow_area_m2,
                                                        rel=SAME_SOLUTION_RTOL)
    assert warm.effective_force_area_m2 == pytest.approx(cold.effective_force_area_m2,
                                                         rel=SAME_SOLUTION_RTOL)
    assert warm.newton_iterations < cold.newton_iterations


@pytest.mark.slow
def test_no_continuation_in_lift_from_a_solution_of_the_grad_div_retry():
    """A lift is not warm-started from a solution of the stronger grad-div retry (another
    discrete problem: at the next default discharge lift that warm start failed at its second
    step, then the lift was solved cold anyway). At Re 20 on the coarse mesh the warm start
    from the same lift with the default coefficient converges in one lift step (the control),
    the one from a coefficient-3 solution is refused and the lift solved cold: the same
    result as the cold solve, bit for bit."""
    sec, lower = _section(0.1), _section(0.09)
    kw = dict(reynolds_number=20.0, mesh=COARSE, keep_solution=True, retry_factor=1.0)
    same = solve_section(lower, **kw)
    retry = solve_section(lower, grad_div=3.0, **kw)
    control = solve_section(sec, warm_from=(same.solution, same.lift_m), **kw)
    assert control.warm_start_from_lift_m == same.lift_m and control.lift_steps >= 1
    refused = solve_section(sec, warm_from=(retry.solution, retry.lift_m), **kw)
    cold = solve_section(sec, **kw)
    assert refused.warm_start_from_lift_m is None and refused.lift_steps == 0
    assert refused.effective_flow_area_m2 == cold.effective_flow_area_m2
    assert refused.effective_force_area_m2 == cold.effective_force_area_m2


def test_no_continuation_in_lift_over_a_large_lift_ratio():
    """A lift more than WARM_MAX_LIFT_RATIO times (or less than its inverse) the lift it
    would start from is solved cold, without a try (checked before any mesh is made)."""
    from cfd import navier_stokes as ns

    old = solve_section(_section(0.05), reynolds_number=20.0, mesh=COARSE, keep_solution=True,
                        retry_factor=1.0).solution
    far = 0.05 * D * 1.01 * ns.WARM_MAX_LIFT_RATIO
    assert "lift ratio" in ns._no_warm_start(old, 0.05 * D, far, ns.GRAD_DIV)
    assert "lift ratio" in ns._no_warm_start(old, far, 0.05 * D, ns.GRAD_DIV)
    assert ns._no_warm_start(old, 0.05 * D, 0.05 * D * 0.99 * ns.WARM_MAX_LIFT_RATIO,
                             ns.GRAD_DIV) == ""


@pytest.mark.slow
def test_sequence_does_not_depend_on_the_order_of_the_sections():
    """The solves run from the smallest lift up whatever the order given: bit-identical."""
    sections = [_section(0.06), _section(0.1), _section(0.08)]
    options = dict(reynolds_number=100.0, mesh_resolution=0.5, fields=False, retry_factor=1.0)
    forward = solve_backend_sequence(sections, **options)
    backward = solve_backend_sequence(sections[::-1], **options)[::-1]
    for a, b in zip(forward, backward, strict=True):
        assert a.effective_flow_area == b.effective_flow_area
        assert a.effective_force_area == b.effective_force_area
    # the smallest lift is solved cold, the others warm from the next smaller one
    steps = [r.info["warm_start_from_lift_m"] for r in forward]
    assert steps[0] is None and steps[2] == pytest.approx(0.06 * D)
    assert steps[1] == pytest.approx(0.08 * D)


@pytest.mark.slow
def test_table_with_two_workers_equals_one_worker_within_the_solver_tolerance():
    kw = dict(port_diameter_m=D, reed_width_m=W, seat_land_width_m=S, section="axisymmetric",
              reynolds_number=100.0, lifts_m=[0.0, 0.045 * D, 0.06 * D, 0.08 * D, 0.1 * D],
              mesh_resolution=0.5, fields=False)
    one = flow_table("navier_stokes", workers=1, **kw)
    two = flow_table("navier_stokes", workers=2, **kw)
    np.testing.assert_allclose(two.effective_flow_area_m2, one.effective_flow_area_m2,
                               rtol=SAME_SOLUTION_RTOL, atol=0)
    np.testing.assert_allclose(two.effective_force_area_m2, one.effective_force_area_m2,
                               rtol=SAME_SOLUTION_RTOL, atol=0)
    cold = [i["warm_start_from_lift_m"] is None for i in two.info]
    # one run of neighbouring lifts per worker, each starts cold (the lifts are at most
    # WARM_MAX_LIFT_RATIO apart, so no other lift is solved cold)
    assert sum(cold) == 2


@pytest.mark.slow
def test_smallest_default_discharge_lift_reaches_re_500():
    """Default discharge valve (d 4.5 mm, W 6.5 mm, s 0.5 mm, stop 1 mm), lift 1 mm / 9: the
    retry with the far-field grad-div coefficient 3 converges at Re 500 on the default mesh,
    with Cd_port between 0 and 0.2 and Cf in the band 0.85-1.1 of the other small lifts
    (measured 0.0668 and 0.998; docs/cfd.md)."""
    d, w, s = 4.5e-3, 6.5e-3, 5e-4
    sec = flow_section("axisymmetric", lift_m=1e-3 / 9, port_diameter_m=d, reed_width_m=w,
                       seat_land_width_m=s)
    res = solve_section(sec, reynolds_number=500.0, retry_factor=1.0)
    assert res.reynolds_number == 500.0
    assert res.grad_div == 3.0
    assert 0.0 < res.cd_port < 0.2
    assert 0.85 < res.cf < 1.1
    assert mesh_section(sec).n_triangles == res.n_triangles  # the default mesh


@pytest.mark.slow
def test_continuation_from_a_given_state_reaches_the_solution_from_stokes_flow():
    """A continuation in Re that starts from the converged state of another grad-div
    coefficient at a lower Re (the retry's start) reaches the solution of the continuation from
    Stokes flow (SAME_SOLUTION_RTOL on the state); a state of the wrong size is refused."""
    from cfd import navier_stokes_solver as core
    from cfd.navier_stokes import _problem

    pmesh = mesh_section(_section(0.1), COARSE)
    weak = core.solve(_problem(pmesh.mesh, True, None, 1.0), 40.0)
    strong = _problem(pmesh.mesh, True, None, 3.0)
    cold = core.solve(strong, 150.0)
    started = core.solve(strong, 150.0,
                         start=(40.0, np.concatenate([weak.velocity, weak.pressure])))
    assert started.continuation[0] == 40.0 and started.continuation[-1] == 150.0
    scale = np.abs(cold.velocity).max()
    np.testing.assert_allclose(started.velocity, cold.velocity, rtol=0,
                               atol=SAME_SOLUTION_RTOL * scale)
    with pytest.raises(core.NavierStokesError, match="does not fit"):
        core.solve(strong, 150.0, start=(40.0, weak.velocity))


@pytest.mark.slow
def test_grad_div_retry_from_the_stalled_state_is_the_retry_from_stokes_flow():
    """Smallest default discharge lift (1 mm / 9) at Re 500: the coefficient-1 continuation
    stalls (last converged Re 380.6); the coefficient-3 retry from that state
    (the default) and the coefficient-3 continuation from Stokes flow (how the retry started
    until session 7) give the same A_ef and A_fe (SAME_SOLUTION_RTOL; measured 1e-14 or
    so), the first in 7 factorisations instead of 56."""
    d, w, s = 4.5e-3, 6.5e-3, 5e-4
    sec = flow_section("axisymmetric", lift_m=1e-3 / 9, port_diameter_m=d, reed_width_m=w,
                       seat_land_width_m=s)
    retry = solve_section(sec, reynolds_number=500.0, retry_factor=1.0)
    stokes = solve_section(sec, reynolds_number=500.0, retry_factor=1.0, grad_div=3.0)
    assert retry.grad_div == stokes.grad_div == 3.0
    assert retry.effective_flow_area_m2 == pytest.approx(stokes.effective_flow_area_m2,
                                                         rel=SAME_SOLUTION_RTOL)
    assert retry.effective_force_area_m2 == pytest.approx(stokes.effective_force_area_m2,
                                                          rel=SAME_SOLUTION_RTOL)
    assert retry.newton_iterations < stokes.newton_iterations
