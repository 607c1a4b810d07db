"""Backend "navier_stokes" with the plenum-fed set-up (issue 11 item 2).

dp0 = upstream plenum total pressure (energy-flux mean of p + |u|^2/2 over the plenum's far
boundary) minus the outlet static pressure (docs/interfaces.md, "dp0 in a solver").

References
- Creeping flow through a circular hole of length L in a plate between two reservoirs:
  Sampson's thin-orifice resistance 3 mu / a^3 (Sampson, Phil. Trans. R. Soc. A 182 (1891) 449;
  Happel & Brenner, Low Reynolds Number Hydrodynamics, 1965, sec. 4-29) plus the Poiseuille
  resistance of the pore 8 mu L / (pi a^4); Dagan, Weinbaum & Pfeffer, J. Fluid Mech. 115
  (1982) 505-523, found this sum within about 1 % of their exact solution for every L/a (it
  slightly overestimates the resistance at intermediate L/a). Tolerance 2 %: that 1 % plus
  the mesh (the re-entrant sharp edges; one refinement moves the result by 0.15-0.2 %).
- Small lift, Re 1: the gap dominates the resistance, so the plenum and the developed set-up
  agree (measured 0.3 % on A_ef, 0.03 % on A_fe).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cfd import navier_stokes as ns
from cfd import navier_stokes_solver as core
from cfd.navier_stokes import MeshSettings, solve_section
from cfd.navier_stokes_mesh import Refinement, mesh_polygon
from geometry.sections import flow_section

D = 6.5e-3


@pytest.mark.slow
@pytest.mark.parametrize("length", [0.05, 0.25])  # L/a = 0.1 and 0.5 (a = d/2 = 0.5)
def test_creeping_flow_through_a_pore_matches_sampson_plus_poiseuille(length):
    a, big = 0.5, 5.0  # port radius and reservoir size in d
    v = np.array([(0, -length - big), (big, -length - big), (big, -length), (a, -length),
                  (a, 0), (big, 0), (big, big), (0, big)])
    tags = ["inlet", "wall", "wall", "wall", "wall", "outlet", "outlet", "symmetry"]
    pm = mesh_polygon(v, tags, size=0.5, refinements=[
        Refinement(size=0.02, radius=0.05, vertices=(3, 4), growth=0.2),
        Refinement(size=0.05, edges=(3,), growth=0.2)])
    re = 1e-2
    sol = core.solve(ns._problem(pm.mesh, True, a), re)  # port mean velocity 1
    dp = ns.plenum_total_pressure(sol) - ns.outlet_pressure(sol)
    closed = (1.0 / re) * (math.pi / a) * (3.0 + 8.0 * length / (math.pi * a))
    assert dp == pytest.approx(closed, rel=2e-2)  # measured -0.75 % (L/a 0.1), -1.2 % (0.5)


@pytest.mark.slow
def test_small_lift_plenum_agrees_with_developed_inflow():
    out = {}
    for inlet in ("developed", "plenum"):
        kw = {"plate_thickness_m": 0.3 * D} if inlet == "plenum" else {}
        sec = flow_section("axisymmetric", lift_m=0.02 * D, port_diameter_m=D,
                           reed_width_m=9e-3, seat_land_width_m=5e-4, inlet=inlet, **kw)
        out[inlet] = solve_section(sec, reynolds_number=1.0, mesh=MeshSettings(resolution=0.5))
    dev, ple = out["developed"], out["plenum"]
    assert ple.effective_flow_area_m2 == pytest.approx(dev.effective_flow_area_m2, rel=1e-2)
    assert ple.effective_force_area_m2 == pytest.approx(dev.effective_force_area_m2, rel=5e-3)
    # momentum balance closes in the plenum set-up as well
    assert ple.force_area_momentum_m2 == pytest.approx(ple.effective_force_area_m2, rel=1e-3)
