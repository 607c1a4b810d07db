"""Optional physics of the cycle: plenums, pressure traces, leakage, stiction, several modes.

Each option is checked against a limit in which it must reproduce the plain model, and for
the direction of its effect."""

from dataclasses import replace

import numpy as np
import pytest

from rom.cycle import Plenum, simulate
from rom.valve import ValveMode


def test_large_plenum_with_free_line_reproduces_the_plain_boundary(default_inputs,
                                                                  default_result):
    """A suction plenum 1000 swept volumes large behind a short, loss-free, wide line is the
    fixed boundary again: EER measured 6.8e-5 off (bound 7e-4), mass balance 1.6e-5 (bound
    2e-4); a small plenum behind a narrow line pulsates and costs capacity."""
    vs = default_inputs.kinematics.swept_volume_m3
    big = Plenum(1000 * vs, 0.02, 0.01, 0.0)
    r = simulate(replace(default_inputs, suction_plenum=big))
    assert r.eer_btu_per_wh == pytest.approx(default_result.eer_btu_per_wh, rel=7e-4)
    assert r.figures["mass_balance_error"] < 2e-4
    small = Plenum(5 * vs, 0.003, 0.05, 2.0)
    r2 = simulate(replace(default_inputs, suction_plenum=small))
    assert r2.figures["mass_flow_kg_s"] < default_result.figures["mass_flow_kg_s"]
    assert np.ptp(r2.suction_side_pressure_pa) > 0.02 * r2.inputs.suction_pressure_pa


def test_constant_pressure_trace_equals_the_boundary(default_inputs, default_result):
    deg = np.linspace(0, 359, 50)
    ps = default_inputs.suction_pressure_pa
    r = simulate(replace(default_inputs, suction_pressure_trace=(deg, np.full(50, ps))))
    # measured 3.8e-6 (periodic-state noise); bound 4e-5
    assert r.eer_btu_per_wh == pytest.approx(default_result.eer_btu_per_wh, rel=4e-5)
    # a trace 3 % above suction pressure (supercharging): the inlet density follows
    # isentropically, +1.03^(1/kappa) - 1 = 2.7 %, and the lower pressure ratio re-expands
    # less clearance gas (about +0.7 %): measured +3.9 %; bounds 2.7 % to 5 %
    r2 = simulate(replace(default_inputs, suction_pressure_trace=(deg, np.full(50, 1.03 * ps))))
    gain = r2.figures["mass_flow_kg_s"] / default_result.figures["mass_flow_kg_s"] - 1
    kappa = default_inputs.gas.rating.inlet_kappa
    assert 1.03 ** (1 / kappa) - 1 < gain < 0.05


def test_leaking_discharge_valve_loses_mass_flow(default_inputs, default_result):
    leaky = replace(default_inputs.discharge, leakage_gap_m=5e-6)
    r = simulate(replace(default_inputs, discharge=leaky))
    assert r.figures["mass_flow_kg_s"] < default_result.figures["mass_flow_kg_s"]
    assert r.discharge.backflow_kg > default_result.discharge.backflow_kg


def test_squeeze_film_stiction_delays_the_suction_opening(default_inputs, default_result):
    oily = replace(default_inputs.suction, stiction=True, oil_viscosity_pa_s=0.01,
                   oil_film_thickness_m=5e-6, seat_land_width_m=1.0e-3)
    r = simulate(replace(default_inputs, suction=oily))
    # The film (force cap: the suction pressure over the 1 mm land, 1.48 N) holds the reed
    # long past the dry opening at 53.5 deg: measured 116.75 deg, 63 deg later (118 deg with
    # the former cap of 1 bar). Bound: at least 10 deg later.
    assert r.suction.open_angle_deg > default_result.suction.open_angle_deg + 10
    assert r.figures["mass_balance_error"] < 1e-3


def test_second_mode_without_port_coupling_changes_nothing(default_inputs, default_result):
    """A second mode with negligible port participation (phi, gamma 1e-6 of mode 1) leaves
    the cycle as the single-mode valve (INTERFACES.md: such modes do not enter)."""
    m1 = default_inputs.suction.modes[0]
    m2 = ValveMode(6.3 * m1.frequency_hz, m1.damping_ratio, 1e-6 * m1.phi_port,
                   1e-6 * m1.gamma_port)
    two = replace(default_inputs.suction, modes=(m1, m2))
    r = simulate(replace(default_inputs, suction=two))
    # periodic-state noise: measured 1.6e-5 at the default case's shell-balance inlet state
    # (1.2e-6 at the former fixed-effectiveness one); bound 1e-4, the periodic tolerance
    assert r.eer_btu_per_wh == pytest.approx(default_result.eer_btu_per_wh, rel=1e-4)


def test_two_mode_reed_runs_and_balances(default_inputs):
    """A reed with a real second bending mode (eta about 0.8 of mode 1's port share)."""
    m1 = default_inputs.suction.modes[0]
    m2 = ValveMode(6.27 * m1.frequency_hz, m1.damping_ratio, 0.9 * m1.phi_port,
                   0.72 * m1.gamma_port)
    r = simulate(replace(default_inputs, suction=replace(default_inputs.suction, modes=(m1, m2))))
    assert r.figures["mass_balance_error"] < 1e-3
    assert r.figures["energy_balance_error"] < 5e-3
    assert r.suction.peak_lift_m > 0


def test_typed_figures_are_the_json_figures(default_result):
    """CycleResult.performance holds the figures as typed fields; to_dict() and the kept
    ``figures`` alias give the same dict, in the JSON key order, as summary()."""
    from dataclasses import FrozenInstanceError

    perf = default_result.performance
    d = perf.to_dict()
    assert d == default_result.figures
    assert list(d) == list(default_result.summary())[:len(d)]
    assert d["eer_btu_per_wh"] == perf.eer_btu_per_wh == default_result.eer_btu_per_wh
    assert perf.cop > 0 and perf.mass_flow_kg_s > 0
    with pytest.raises(FrozenInstanceError):
        perf.cop = 0.0
