"""Axisymmetric free-streamline solver (cfd.free_streamline_axi), first checks.

The trial-free-surface iteration is checked in its planar form against an exact planar
result, then run axisymmetric on the circular orifice in a plane wall.

References:
* von Mises, "Berechnung von Ausfluss- und Ueberfallzahlen", Z. VDI 61 (1917) 447-452: slot of
  half-width a in a channel of half-width B, formula in cfd.canonical.von_mises_slot_cc
  (Kirchhoff's pi/(pi+2) as B -> infinity).
* Circular orifice, axisymmetric potential flow: Garabedian, Pacific J. Math. 6 (1956) 611-684
  and Trefftz, Z. Math. Phys. 64 (1916) 34-61 computed Cc below the planar value; the figure
  quoted from memory, 0.58-0.61, could not be read from here, so this test only pins the
  solver's own mesh convergence and the ordering against the planar value.
"""

import math

import pytest

from cfd.canonical import von_mises_slot_cc
from cfd.errors import FlowConvergenceError
from cfd.free_streamline_axi import borda_tube, plane_wall_orifice, solve_axisymmetric
from cfd.potential import solve
from geometry.sections import flow_section

RESERVOIR = 8.0


def test_planar_form_reproduces_von_mises_slot():
    # same iteration, planar stream function: slot of half-width 1 in a channel of half-width
    # 8. Measured against von Mises 0.612877: -0.118 % (resolution 2), -0.055 % (1.4),
    # -0.028 % (1), observed order 2.1 / 2.0 (the corner treatment dominates). Tolerance
    # 0.5 % (the target; 4.3x the measured error at resolution 2).
    sol = solve_axisymmetric(plane_wall_orifice(reservoir_ratio=RESERVOIR), resolution=2.0,
                             tolerance=1e-5, planar=True)
    exact = von_mises_slot_cc(1.0 / RESERVOIR)
    assert sol.flow == pytest.approx(exact, rel=5e-3)


def test_axisymmetric_orifice_contraction():
    # axisymmetric: Cc = 2 Psi. Measured 0.5899 (resolution 2), 0.5908 (1.4) in a reservoir
    # of radius 8 (docs/cfd.md). No published value could be read from here, so this only
    # checks the ordering the literature reports (the axisymmetric jet contracts more than
    # the planar one: Garabedian 1956, Trefftz 1916) and a lower bound well below it.
    coarse = solve_axisymmetric(plane_wall_orifice(reservoir_ratio=RESERVOIR), resolution=2.0,
                                tolerance=1e-5)
    cc = 2.0 * coarse.flow
    planar = von_mises_slot_cc(1.0 / RESERVOIR)
    assert 0.55 < cc < planar
    assert coarse.residual < 1e-5


def test_axisymmetric_borda_tube_momentum():
    # Borda's re-entrant tube: Cc = 1/2 for any tube cross-section (momentum theorem;
    # Batchelor, An Introduction to Fluid Dynamics, sec. 6.13; Milne-Thomson ch. XI); in a
    # reservoir of radius B the same balance gives 1/2 + Cc^2 (a + t)^2 / (2 B^2). Measured
    # against it: -0.21 % (resolution 2), -0.15 % (1.4), -0.10 % (1); +0.22 % against 1/2.
    # Tolerance 0.5 % (the issue's; 2.3x the measured error).
    sol = solve_axisymmetric(borda_tube(reservoir_ratio=RESERVOIR), resolution=2.0,
                             tolerance=1e-5, max_iterations=80)
    lip = 1.05
    cc = 2.0 * sol.flow / lip**2
    momentum = 0.5 + 0.5 * cc**2 * (lip / RESERVOIR) ** 2
    assert cc == pytest.approx(momentum, rel=5e-3)
    assert cc == pytest.approx(0.5, rel=5e-3)


def test_iteration_limit_raises_convergence_error():
    with pytest.raises(FlowConvergenceError, match="not converged in 2 iterations"):
        solve_axisymmetric(plane_wall_orifice(), resolution=2.0, tolerance=1e-12,
                           max_iterations=2, label=" (orifice)")


# ---- reed (disk valve) sections through the backend entry cfd.potential.solve ----

KIRCHHOFF = math.pi / (math.pi + 2.0)


def _disk(h_over_d, w_over_d, land_over_d=0.05):
    return flow_section("axisymmetric", lift_m=h_over_d, port_diameter_m=1.0,
                        reed_width_m=w_over_d, seat_land_width_m=land_over_d)


def test_disk_small_lift_curtain_coefficient_tends_to_planar_sharp_edge_value():
    # as h/d -> 0 the gap entrance is locally planar: Cd_curtain = Q / (U pi d h) -> the
    # Kirchhoff value pi/(pi+2) (docs/interfaces.md). Overhang 20 h. Measured at the backend's
    # resolution: -0.38 % (h = d/25), -0.073 % (d/50), -0.019 % (d/100).
    errors = []
    for h in (0.04, 0.01):
        result = solve(_disk(h, 1.0 + 40.0 * h))
        errors.append(result.info["cd_curtain"] / KIRCHHOFF - 1.0)
    assert abs(errors[1]) < 5e-3  # the 0.5 % (measured 0.125 %)
    assert abs(errors[1]) < 0.5 * abs(errors[0])  # approaches the limit (measured ratio 3.9)


def test_disk_force_pressure_integral_matches_momentum_balance():
    # reed-face pressure integral vs the momentum balance of the domain (inlet pressure and
    # momentum minus the axial momentum leaving the jet cut; the backend's A_fe): measured
    # 8.8e-4 relative at h = d/25; tolerance 2e-3 (2.3x; the P2 gradient on the wall)
    result = solve(_disk(0.04, 2.6))
    assert result.effective_force_area == result.info["force_area_momentum_m2"]
    assert result.info["force_area_pressure_m2"] == pytest.approx(
        result.effective_force_area, rel=2e-3)
    assert result.fields is not None
    assert {"stream_function", "speed_ratio", "pressure_coefficient"} <= set(
        result.fields.point_data)


def test_disk_large_lift_port_limited_and_momentum_turned():
    # h = 2 d under a disk W = 10 d: the port jet is turned through 90 degrees, so
    # A_ef -> A_port and A_fe -> 2 A_ef (momentum). Measured: Cd_port 0.99982 (0.99982 at
    # resolution 1 too); A_fe / A_ef 2.0000 from the momentum balance, 2.0031 from the
    # pressure integral. Tolerances 1e-3 (5x) and 1 % (3x: the coarse stagnation region on
    # the wide disk at the backend resolution).
    result = solve(_disk(2.0, 10.0))
    assert result.info["cd_port"] == pytest.approx(1.0, abs=1e-3)
    assert result.effective_force_area / result.effective_flow_area == pytest.approx(
        2.0, rel=1e-3)
    assert result.info["force_area_pressure_m2"] / result.effective_flow_area == \
        pytest.approx(2.0, rel=1e-2)
