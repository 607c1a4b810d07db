"""The production cycle against an independent reference implementation (issue 12, item 1).

tests/rom/reference_cycle.py integrates the equations of docs/rom.md with scipy's LSODA
(rtol 1e-9) and CoolProp called at every right-hand side, sharing no code with rom._kernels.
Five cases: the default case; ideal valves; the plate-FEM suction reed with the potential
flow table; a suction reed with two modes; a discharge plenum. The production runs with each
case's own solver settings (what the user sees).

Acceptance (issue 12): mass flow, indicated work and EER within 0.3 %; the valve lift up to
its first impact within 1 % of the peak lift; opening and closing angles within 1 deg. Beside
each bound a tighter one, about 10 x the measured difference, so that a regression shows.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rom.cycle import Plenum, simulate
from rom.valve import ValveMode
from tests.rom.reference_cycle import ReferenceCycle, logged_event_angles

pytestmark = pytest.mark.slow

ISSUE_RTOL = 3e-3
#: measured |production / reference - 1| (mass flow, work, EER) per case at the default
#: case's state (the shell balance's converged inlet, 322.5 K), and the bound used: default
#: 6e-5 / 5.4e-5 / 6.6e-6; ideal valves 4e-6 / 5e-6 / 8.9e-6; plate + potential 2.4e-5 /
#: 2.7e-5 / 3.6e-6; two-mode suction reed 3.6e-5 / 4e-5 / 3.6e-6; discharge plenum (0.5 V_s)
#: 2.3e-4 / 3.3e-5 / 2.7e-4 at the default periodic tolerance 1e-4 (the plenum's slow
#: thermal transient, docs/rom.md "Assumptions and limits"; at 327.7 K 6.6e-4 / 4.5e-5 /
#: 6.2e-4, 5e-6 / 8e-6 converged to 1e-6), where the bound is the issue's
FIGURE_RTOL = {"default": 2e-4, "ideal": 1e-4, "plate": 2e-4, "twomode": 2e-4,
               "plenum": ISSUE_RTOL}
#: lift up to the first impact, max |difference| / peak: measured 7.8e-5 .. 5.1e-4
LIFT_TOL = 5e-3
#: opening / closing angles, the production's located events (rom.events.logged_counts)
#: against the reference's (LSODA event search, rtol 1e-9): measured <= 4.7e-3 deg (default
#: suction opening; the production integrates at rtol 1e-6), bound 0.05 deg; the issue's bound
#: is 1 deg (the sampled angles of before issue 15 were within 0.2 deg)
ANGLE_TOL_DEG = 1.0
EVENT_ANGLE_TOL_DEG = 0.05


def _case_inputs(name, default_inputs, default_case, tmp_path_factory):
    if name == "default":
        return default_inputs
    if name == "ideal":
        return replace(default_inputs, ideal_valves=True)
    if name == "plenum":
        vs = default_inputs.kinematics.swept_volume_m3
        return replace(default_inputs, discharge_plenum=Plenum(0.5 * vs, 0.004, 0.03, 1.5))
    if name == "twomode":  # a reed with a real second bending mode (modal path, N = 2)
        m1 = default_inputs.suction.modes[0]
        m2 = ValveMode(6.27 * m1.frequency_hz, m1.damping_ratio, 0.9 * m1.phi_port,
                       0.72 * m1.gamma_port)
        return replace(default_inputs, suction=replace(default_inputs.suction, modes=(m1, m2)))
    if name == "plate":
        from reedsim import case as casemod
        from reedsim import pipeline
        from reedsim.pipeline.cache import StageCache
        from tests.integration.cases import write_case

        work = tmp_path_factory.mktemp("plate")
        case = casemod.load(write_case(Path(work) / "coarse.toml")).replace(
            {"suction_valve.structure": "plate", "suction_valve.flow.backend": "potential"})
        ctx = pipeline.Context(cache=StageCache(Path(work) / "cache"))
        valves = pipeline.case_valves(case, ctx=ctx)
        assert valves["suction"].structure == "plate"
        assert valves["suction"].flow.backend == "potential"
        return replace(default_inputs, suction=valves["suction"])
    raise KeyError(name)


_REFERENCES = {}


def _reference(name, inputs):
    if name not in _REFERENCES:
        _REFERENCES[name] = ReferenceCycle(inputs).run(periodic_tolerance=1e-5)
    return _REFERENCES[name]


@pytest.fixture(scope="module", params=["default", "ideal", "plate", "twomode", "plenum"])
def pair(request, default_inputs, default_case, tmp_path_factory):
    inputs = _case_inputs(request.param, default_inputs, default_case, tmp_path_factory)
    production = simulate(inputs)
    return request.param, inputs, production, _reference(request.param, inputs)


def test_figures_agree(pair):
    name, _inputs, prod, ref = pair
    for key in ("mass_flow_kg_s", "indicated_power_w", "eer_btu_per_wh"):
        assert prod.figures[key] == pytest.approx(ref.figures[key], rel=ISSUE_RTOL), key
        assert prod.figures[key] == pytest.approx(ref.figures[key], rel=FIGURE_RTOL[name]), key


def _first_impact_deg(ref, k):
    """Angle of the valve's first impact after the release that opens it (reference log)."""
    events = [e for e in ref.events if e[1] == k]
    for i, e in enumerate(events):
        if e[2] == "release_seat":
            later = [f for f in events[i + 1:] if f[2] in ("seat", "stop", "seat_rest",
                                                            "stop_rest")]
            return e[0], later[0][0] if later else None
    return None, None


@pytest.mark.parametrize(("k", "valve"), [(0, "suction"), (1, "discharge")])
def test_lift_up_to_the_first_impact(pair, k, valve):
    name, _inputs, prod, ref = pair
    if name == "ideal":  # no lift in either model
        assert not np.any(getattr(prod, f"{valve}_lift_m")) and not np.any(
            getattr(ref, f"{valve}_lift_m"))
        return
    release, impact = _first_impact_deg(ref, k)
    assert release is not None and impact is not None
    theta = prod.theta_deg
    window = (np.mod(theta - release, 360.0) <= np.mod(impact - release, 360.0))
    x_prod = getattr(prod, f"{valve}_lift_m")
    x_ref = getattr(ref, f"{valve}_lift_m")
    peak = x_ref.max()
    err = np.max(np.abs(x_prod[window] - x_ref[window])) / peak
    assert err < 1e-2
    assert err < LIFT_TOL
    assert prod.figures and getattr(prod, valve).peak_lift_m == pytest.approx(peak, rel=1e-2)


@pytest.mark.parametrize(("k", "valve"), [(0, "suction"), (1, "discharge")])
def test_opening_and_closing_angles(pair, k, valve):
    name, _inputs, prod, ref = pair
    summary = getattr(prod, valve)
    if name == "ideal":  # no events to report
        assert summary.open_angle_deg is None and summary.close_angle_deg is None
        return
    open_ref, close_ref = logged_event_angles(ref.events, k, ref.fine_theta_deg,
                                              ref.fine_lift[k], ref.fine_held[k])
    for got, want in ((summary.open_angle_deg, open_ref), (summary.close_angle_deg, close_ref)):
        diff = (got - want + 180.0) % 360.0 - 180.0
        assert abs(diff) < ANGLE_TOL_DEG, (valve, got, want)
        assert abs(diff) < EVENT_ANGLE_TOL_DEG, (valve, got, want)


def test_pressure_traces(pair):
    """The cylinder pressure at every sample within 1e-3 of p_d (measured <= 2.7e-4, at the
    valve openings and impacts, where p changes fastest)."""
    _name, inputs, prod, ref = pair
    err = np.max(np.abs(prod.pressure_pa - ref.pressure_pa)) / inputs.discharge_pressure_pa
    assert err < 1e-3


def _lift_error(prod, ref, k, valve):
    release, impact = _first_impact_deg(ref, k)
    window = np.mod(prod.theta_deg - release, 360.0) <= np.mod(impact - release, 360.0)
    x_prod, x_ref = getattr(prod, f"{valve}_lift_m"), getattr(ref, f"{valve}_lift_m")
    return np.max(np.abs(x_prod[window] - x_ref[window])) / x_ref.max()


def test_the_comparison_catches_a_ten_percent_gas_force_error(default_inputs):
    """The issue's example of an error no rom test caught: the gas force 10 % high (A_fe
    scaled in the production's inputs only). Against the reference of the unchanged case
    the lifts up to the first impact differ by 7.3 % (suction) and 9.1 % (discharge) of the
    peak, beyond the 1 % bound, and the EER by 5.8e-3, beyond the 0.3 % bound."""
    ref = _reference("default", default_inputs)
    wrong = {}
    for name in ("suction", "discharge"):
        v = getattr(default_inputs, name)
        flow = replace(v.flow, effective_force_area_m2=1.1 * np.asarray(
            v.flow.effective_force_area_m2))
        wrong[name] = replace(v, flow=flow)
    prod = simulate(replace(default_inputs, **wrong))
    for k, name in ((0, "suction"), (1, "discharge")):
        assert _lift_error(prod, ref, k, name) > 1e-2, name
    assert abs(prod.eer_btu_per_wh / ref.figures["eer_btu_per_wh"] - 1) > ISSUE_RTOL
