"""Convergence of what the user sees: the default case's EER against every numerical setting.

Each test refines one setting around its default and asserts (1) that the change between the
last two refinements is below a stated bound and (2) that the default is within 0.1 % of the
finest value (issue 12: "the defaults are where the default case's EER has converged to
0.1 %"). The default case is beam reeds and analytic flow (``reedsim cycle``); the plate-FEM /
potential-flow route of ``reedsim run`` ("computed") is tested in the slow tests below.
Measured values are in docs/verification.md.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from rom.cycle import simulate
from rom.flow import analytic_flow

#: the EER noise floor: the periodic state is converged to periodic_tolerance = 1e-4 of the
#: TDC state, which leaves EER changes of 1e-6..1e-5 between runs that differ only in a
#: setting (measured); the bounds below are 10x that.
NOISE = 1e-4


def _eer(inputs, **solver):
    return simulate(replace(inputs, solver=replace(inputs.solver, **solver))).eer_btu_per_wh


def _assert_converged(values, default):
    *_, a, b = values
    assert abs(a / b - 1) < NOISE, values
    assert abs(default / b - 1) < 1e-3, values


def test_eer_against_integrator_tolerance(default_inputs, default_result):
    """rtol 1e-6 (default), 1e-7, 1e-8 at periodic tolerance 1e-6: measured changes 2e-6,
    2e-6 relative."""
    values = [_eer(default_inputs, relative_tolerance=rt, periodic_tolerance=1e-6,
                   max_cycles=300) for rt in (1e-6, 1e-7, 1e-8)]
    _assert_converged(values, default_result.eer_btu_per_wh)


def test_eer_against_step_cap(default_inputs, default_result):
    """max_step_deg 0.5 (default), 0.25, 0.125: measured changes 6e-6, 7e-7."""
    values = [_eer(default_inputs, max_step_deg=h) for h in (0.5, 0.25, 0.125)]
    _assert_converged(values, default_result.eer_btu_per_wh)


def test_eer_against_number_of_cycles(default_inputs, default_result):
    """periodic_tolerance 1e-4 (default, 5 revolutions), 1e-5 (6), 1e-6 (29): measured
    changes 9e-6, 8e-6."""
    results = [simulate(replace(default_inputs, solver=replace(
        default_inputs.solver, periodic_tolerance=tol, max_cycles=300)))
        for tol in (1e-4, 1e-5, 1e-6)]
    counts = [r.cycles_to_converge for r in results]
    assert counts == sorted(counts)
    _assert_converged([r.eer_btu_per_wh for r in results], default_result.eer_btu_per_wh)


def test_eer_against_flow_table_lifts(default_inputs, default_result):
    """Analytic table with 41 (default), 81, 161 lifts (PCHIP in between): measured changes
    2e-6, 7e-6 (the noise floor)."""
    values = []
    for n in (41, 81, 161):
        valves = {}
        for name in ("suction", "discharge"):
            v = getattr(default_inputs, name)
            valves[name] = replace(v, flow=analytic_flow(v.port_diameter_m,
                                                         max_lift_m=v.flow.lift_m[-1], n=n))
        values.append(simulate(replace(default_inputs, **valves)).eer_btu_per_wh)
    _assert_converged(values, default_result.eer_btu_per_wh)


# --------------------------------------------------------------------------- plate modes


@pytest.fixture(scope="module")
def plate_suction(default_case):
    """The default suction reed through the plate FEM (default element and mesh), its valve."""
    from reedsim.pipeline import build, plate_models

    model = plate_models(default_case, ("suction",))["suction"]
    case = default_case.replace({"suction_valve.structure": "plate"})
    return model, build.valve_from_case(case, "suction", structural=model)


@pytest.mark.slow
def test_why_more_modes_change_nothing(plate_suction, default_case):
    """``modes = 3`` gives the numbers of 1 mode because the 1 % rule of INTERFACES.md ("Mode
    table") admits only mode 1 of the default reeds: mode 2 is torsion (phi_port = 0 on the
    symmetry axis) and mode 3, the second bending mode, has its nodal line next to the port
    centre (0.783 L for a uniform cantilever, Blevins Table 8-1; the port is at 15.5 / 20 mm =
    0.775 L), so its static port share |phi gamma| / omega^2 is 0.07 % of mode 1's; mode 5
    (third bending) 0.04 %. Measured with the default Morley mesh."""
    import numpy as np

    model, _valve = plate_suction
    share = np.array([abs(m.phi_port * m.gamma_port) / m.frequency_hz**2 for m in model.modes])
    share /= share.max()
    types = [m.mode_type for m in model.modes]
    assert types[:3] == ["bending", "torsion", "bending"]
    assert share[1] == 0.0 and 0 < share[2] < 1e-2 and 0 < share[4] < 1e-2
    assert len(model.port_modes(3)) == 1


@pytest.mark.slow
@pytest.mark.xfail(reason="with point contact at the port (INTERFACES.md), modes that the 1 % "
                   "static rule leaves out still change the impacts: forcing the first three "
                   "bending modes in moves EER by -0.29 % (1 + 2nd bending: -0.024 %)",
                   strict=True)
def test_eer_with_three_bending_modes_within_a_tenth_of_a_percent(plate_suction,
                                                                   default_inputs):
    from rom.valve import ValveMode

    model, valve = plate_suction
    inputs = replace(default_inputs, suction=valve)
    one = simulate(inputs).eer_btu_per_wh
    z = valve.modes[0].damping_ratio
    bending = tuple(ValveMode(m.frequency_hz, z, m.phi_port, m.gamma_port, m.mode_type)
                    for m in model.modes if m.mode_type == "bending")[:3]
    three = simulate(replace(inputs, suction=replace(valve, modes=bending))).eer_btu_per_wh
    assert abs(three / one - 1) < 1e-3


# --------------------------------------------------------------------- the computed route


def _computed_route_eer(case, *, size=None, lifts=None):
    """EER of `reedsim run`'s computed route (plate FEM for both reeds, potential flow) with
    the mesh size (refined size half of it) or the flow-table lift count changed."""
    from cfd import flow_table
    from reedsim.pipeline import build, plate_models

    changes = {}
    for v in ("suction", "discharge"):
        changes[f"{v}_valve.structure"] = "plate"
        if size is not None:
            changes[f"{v}_valve.mesh.element_size_m"] = size
            changes[f"{v}_valve.mesh.refined_size_m"] = size / 2
        if lifts is not None:
            changes[f"{v}_valve.flow.lifts"] = lifts
    case = case.replace(changes)
    valves = {}
    for v in ("suction", "discharge"):
        sec = getattr(case, f"{v}_valve")
        table = flow_table("potential", port_diameter_m=sec.port.diameter_m,
                           reed_width_m=sec.reed.width_m,
                           seat_land_width_m=sec.port.seat_land_width_m, lifts_m=None,
                           section=sec.flow.section, reynolds_number=sec.flow.reynolds_number,
                           stop_lift_m=sec.stop_lift_m, lift_count=sec.flow.lifts)
        model = plate_models(case, (v,))[v]
        valves[v] = build.valve_from_case(case, v, structural=model, flow=table)
    return simulate(build.cycle_inputs(case, **valves)).eer_btu_per_wh


@pytest.mark.slow
def test_computed_route_eer_against_mesh_and_flow_lifts(default_case):
    """Defaults: Morley, 0.5 / 0.25 mm mesh, 10 lifts. Measured: halving the mesh moves EER
    by +3.2e-5, doubling the lifts by -1.0e-6 (5 lifts: +1.2e-4). Bound 3e-4 each (the
    issue's 0.1 % target holds with margin)."""
    base = _computed_route_eer(default_case)
    fine_mesh = _computed_route_eer(default_case, size=2.5e-4)
    more_lifts = _computed_route_eer(default_case, lifts=20)
    assert abs(fine_mesh / base - 1) < 3e-4
    assert abs(more_lifts / base - 1) < 3e-4
