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
    fixed boundary again: EER within 0.5 %; a small plenum behind a narrow line pulsates and
    costs capacity."""
    vs = default_inputs.kinematics.swept_volume_m3
    big = Plenum(1000 * vs, 0.02, 0.01, 0.0)
    r = simulate(replace(default_inputs, suction_plenum=big))
    assert r.eer_btu_per_wh == pytest.approx(default_result.eer_btu_per_wh, rel=5e-3)
    assert r.figures["mass_balance_error"] < 1e-3
    small = Plenum(5 * vs, 0.003, 0.05, 2.0)
    r2 = simulate(replace(default_inputs, suction_plenum=small))
    assert r2.figures["mass_flow_kg_s"] < default_result.figures["mass_flow_kg_s"]
    assert np.ptp(r2.suction_side_pressure_pa) > 0.02 * r2.inputs.suction_pressure_pa


def test_constant_pressure_trace_equals_the_boundary(default_inputs, default_result):
    deg = np.linspace(0, 359, 50)
    ps = default_inputs.suction_pressure_pa
    r = simulate(replace(default_inputs, suction_pressure_trace=(deg, np.full(50, ps))))
    assert r.eer_btu_per_wh == pytest.approx(default_result.eer_btu_per_wh, rel=1e-4)
    # a trace 3 % above suction pressure raises the mass flow (supercharging)
    r2 = simulate(replace(default_inputs, suction_pressure_trace=(deg, np.full(50, 1.03 * ps))))
    assert r2.figures["mass_flow_kg_s"] > default_result.figures["mass_flow_kg_s"]


def test_leaking_discharge_valve_loses_mass_flow(default_inputs, default_result):
    leaky = replace(default_inputs.discharge, leakage_gap_m=5e-6)
    r = simulate(replace(default_inputs, discharge=leaky))
    assert r.figures["mass_flow_kg_s"] < default_result.figures["mass_flow_kg_s"]
    assert r.discharge.backflow_kg > default_result.discharge.backflow_kg


def test_squeeze_film_stiction_delays_the_suction_opening(default_inputs, default_result):
    oily = replace(default_inputs.suction, stiction=True, oil_viscosity_pa_s=0.01,
                   oil_film_thickness_m=5e-6, seat_land_width_m=1.0e-3)
    r = simulate(replace(default_inputs, suction=oily))
    assert r.suction.open_angle_deg >= default_result.suction.open_angle_deg
    assert r.figures["mass_balance_error"] < 1e-3


def test_second_mode_without_port_coupling_changes_nothing(default_inputs, default_result):
    """A second mode with negligible port participation (phi, gamma 1e-6 of mode 1) leaves
    the cycle as the single-mode valve (INTERFACES.md: such modes do not enter)."""
    m1 = default_inputs.suction.modes[0]
    m2 = ValveMode(6.3 * m1.frequency_hz, m1.damping_ratio, 1e-6 * m1.phi_port,
                   1e-6 * m1.gamma_port)
    two = replace(default_inputs.suction, modes=(m1, m2))
    r = simulate(replace(default_inputs, suction=two))
    assert r.eer_btu_per_wh == pytest.approx(default_result.eer_btu_per_wh, rel=1e-3)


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
