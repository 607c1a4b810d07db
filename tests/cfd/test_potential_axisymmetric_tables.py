"""Axisymmetric free streamline on the default valves' whole tables (issue 11 items 5, 6).

cfd.free_streamline_axi through cfd.flow_table(..., section="axisymmetric",
opt_in_section=True): every lift of the default suction table (no stop: to 0.4 d) and of the
default discharge table (to its 1 mm stop) converges, and the result is checked against:

* the small-lift limit: as h/d -> 0 the gap is locally planar, so the axisymmetric table
  tends to the planar section with the 2D -> 3D rule (docs/interfaces.md; the curtain
  coefficient -> Kirchhoff's pi/(pi+2), tests/cfd/test_potential_axisymmetric.py);
* the momentum balance of the domain (the table's A_fe) against the reed-face pressure
  integral: equal for the exact solution;
* mesh independence at the largest lift (three resolutions).
"""

import math

import numpy as np
import pytest

from cfd import flow_table
from cfd.potential import solve_axisymmetric_section
from geometry.sections import flow_section

# default case (reedsim case show): port diameter, reed width, land; discharge stop 1 mm
VALVES = {"suction": (6.5e-3, 9e-3, None), "discharge": (4.5e-3, 6.5e-3, 1.0e-3)}
LAND = 5e-4


def _tables(valve):
    d, w, stop = VALVES[valve]
    kw = dict(port_diameter_m=d, reed_width_m=w, seat_land_width_m=LAND, stop_lift_m=stop)
    axi = flow_table("potential", section="axisymmetric", opt_in_section=True, **kw)
    planar = flow_table("potential", section="planar", **kw)
    return axi, planar


@pytest.fixture(scope="module", params=sorted(VALVES))
def tables(request):
    return request.param, *_tables(request.param)


def test_every_default_lift_converges_to_the_top_of_the_range(tables):
    valve, axi, planar = tables
    d, _, stop = VALVES[valve]
    assert axi.section == "axisymmetric" and not axi.notes  # solved, no fallback
    assert axi.lift_m[-1] == pytest.approx(stop if stop else 0.4 * d, rel=1e-12)
    assert np.array_equal(axi.lift_m, planar.lift_m)
    assert all(row["residual"] < 1e-5 for row in axi.info)  # converged (AXI_TOLERANCE)
    assert np.all(np.diff(axi.cd) > 0.0) and np.all(np.diff(axi.cf) > 0.0)
    assert np.all(axi.cd[1:] < 1.0)  # below the port limit


def test_small_lift_tends_to_the_planar_section_with_the_rule(tables):
    # smallest lift (h/d = 0.044 suction, 0.025 discharge): measured Cd +0.108 % / +0.054 %,
    # Cf +2.2e-5 / +3e-6 relative against planar + rule. Tolerances 0.5 % and 2e-4 (the
    # issue's 0.5 % for Cd, 4.6x; 9x for Cf).
    _, axi, planar = tables
    assert axi.cd[1] == pytest.approx(planar.cd[1], rel=5e-3)
    assert axi.cf[1] == pytest.approx(planar.cf[1], rel=2e-4)


def test_force_momentum_balance_against_reed_pressure_integral(tables):
    # the table's A_fe (momentum balance) against the reed-face pressure integral: measured
    # <= 2.0 % (suction, 0.4 d) and <= 0.7 % (discharge, at the stop), < 0.2 % below
    # h/d = 0.1; the difference is the force on the reed-edge departure zone (docs/cfd.md).
    # Tolerance 3 % (1.5x the largest) at every lift, 0.5 % below h/d = 0.1 (2.5x).
    valve, axi, _ = tables
    d = VALVES[valve][0]
    for h, row in zip(axi.lift_m[1:], axi.info, strict=True):
        pressure, momentum = row["force_area_pressure_m2"], row["force_area_momentum_m2"]
        assert pressure == pytest.approx(momentum, rel=5e-3 if h < 0.1 * d else 3e-2)
    # the jet leaves horizontally (no axial momentum at the cut): A_fe = (1 + Cd^2) A_port
    assert axi.cf[1:] == pytest.approx(1.0 + axi.cd[1:] ** 2, rel=1e-3)


def test_mesh_convergence_at_the_largest_suction_lift():
    # h = 0.4 d: Cd_port 0.720021 / 0.719817 / 0.719805 / 0.719984 at resolutions
    # 2 / 1.4 / 1 / 0.7 (oscillatory, spread 2.2e-4; the same with the iteration tolerance
    # at 1e-7); Cf (momentum) 1.518422 / 1.518282 / 1.518119 / 1.518382. The default
    # resolution 2 is within 0.03 % of the finer ones; tolerance 0.1 % (3x).
    d, w, _ = VALVES["suction"]
    sec = flow_section("axisymmetric", lift_m=0.4 * d, port_diameter_m=d, reed_width_m=w,
                       seat_land_width_m=LAND)
    results = [solve_axisymmetric_section(sec, resolution=r, fields=False)
               for r in (2.0, 1.4, 1.0)]
    cd = [r.info["cd_port"] for r in results]
    cf = [r.info["cf"] for r in results]
    assert cd[0] == pytest.approx(np.mean(cd[1:]), rel=1e-3)
    assert cf[0] == pytest.approx(np.mean(cf[1:]), rel=1e-3)
    assert max(cd) - min(cd) < 1e-3 * cd[0]


def test_default_request_still_falls_back_to_planar():
    # the option is off by default: same table as before (planar + rule, with its note)
    d, w, _ = VALVES["suction"]
    t = flow_table("potential", port_diameter_m=d, reed_width_m=w, seat_land_width_m=LAND,
                   section="axisymmetric", lifts_m=[1e-3])
    assert t.section == "planar" and any("2D -> 3D" in n for n in t.notes)
    assert t.effective_flow_area_m2[1] == pytest.approx(
        t.info[0]["cd_curtain_2d"] * math.pi * d * 1e-3, rel=1e-12)


@pytest.mark.parametrize(("lift_over_d", "tolerance"), [(0.311, 1e-3)])
def test_restart_from_the_converged_lines_reproduces_the_flow(lift_over_d, tolerance):
    # the converged free streamlines, meshed afresh and iterated again, give the same flow:
    # measured 3.6e-4 (h/d = 0.178), 1.8e-4 (0.267), 3.1e-4 (0.311). Tolerance 1e-3 (3x).
    # (At 0.4 d the restart moves Cd by 6.4e-3: the jet height is weakly determined there,
    # docs/cfd.md "Limits".)
    d, w, _ = VALVES["suction"]
    sec = flow_section("axisymmetric", lift_m=lift_over_d * d, port_diameter_m=d,
                       reed_width_m=w, seat_land_width_m=LAND)
    first = solve_axisymmetric_section(sec)
    again = solve_axisymmetric_section(sec, initial_lines=first.curves and {
        side: first.curves[f"free_streamline_{side}"] for side in ("a", "b")})
    assert again.info["cd_port"] == pytest.approx(first.info["cd_port"], rel=tolerance)
    assert again.info["cf"] == pytest.approx(first.info["cf"], rel=tolerance)
