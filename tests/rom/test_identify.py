"""Identification of natural frequency, damping ratio, modal mass and stiffness.

Synthetic traces come from the rig model with a linear force (constant force area, a
prescribed pressure step), whose exact answers are the valve's mode 1 frequency and damping
ratio (single degree of freedom: Rao, *Mechanical Vibrations*, sec. 4.6 step response) and,
with a point mass dm at the port, f = f_n / sqrt(1 + dm / m). Noise: white, 1 % of the
step's static lift, fixed seed. Tolerances are the issue's (0.5 % frequency, 5 % damping,
2 % mass and stiffness); the reported 1-sigma uncertainty must cover the error within 4 sigma.
"""

from dataclasses import replace

import numpy as np
import pytest

from reedsim.pipeline import build
from rom.flow import ValveFlow
from rom.identify import (
    IdentificationError,
    identify_response,
    modal_from_added_mass,
    modal_from_static_stiffness,
)
from rom.rig import ConstantOpening, RigInputs, SlottedDisc, simulate_rig


@pytest.fixture(scope="module")
def linear_valve(default_case):
    v = build.valve_from_case(default_case, "suction")
    x = np.linspace(0, 3e-3, 5)
    flow = ValveFlow(x, np.zeros(5), np.full(5, v.port_area_m2), v.port_area_m2)
    return replace(v, flow=flow)


def _trace(valve, *, added_mass=0.0, dp=5e3, initial_lift=0.0, seed=1, duration=0.1):
    inp = RigInputs(valve, 0.0, ConstantOpening(1e-6), 0.0, oil_added_mass_kg=added_mass,
                    pressure_trace=(np.array([0.0, 1.0]), np.array([dp, dp])),
                    duration_s=duration, relative_tolerance=1e-9, initial_lift_m=initial_lift)
    res = simulate_rig(inp)
    static = dp * valve.port_area_m2 * valve.eta / valve.modal_stiffness_n_per_m
    rng = np.random.default_rng(seed)
    return res.time_s, res.lift_m + rng.normal(0.0, 0.01 * static, res.lift_m.size)


def _check(ident, f_true, zeta_true):
    assert ident.natural_frequency_hz == pytest.approx(f_true, rel=5e-3)
    assert ident.damping_ratio == pytest.approx(zeta_true, rel=5e-2)
    assert abs(ident.natural_frequency_hz - f_true) < 4 * ident.natural_frequency_uncertainty_hz \
        + 1e-6 * f_true
    assert abs(ident.damping_ratio - zeta_true) < 4 * ident.damping_ratio_uncertainty \
        + 1e-4 * zeta_true


def test_step_response(linear_valve):
    t, x = _trace(linear_valve)
    ident = identify_response(t, x, kind="step")
    m = linear_valve.modes[0]
    _check(ident, m.frequency_hz, m.damping_ratio)
    assert ident.kind == "step" and ident.cycles > 10


def test_free_decay_about_a_rest_lift_auto(linear_valve):
    # released from 1.8x the static lift of the applied pressure: a free decay about it
    t, x = _trace(linear_valve, initial_lift=0.7e-3, seed=2)
    ident = identify_response(t, x)
    assert ident.kind == "decay"
    m = linear_valve.modes[0]
    _check(ident, m.frequency_hz, m.damping_ratio)


def test_mass_and_stiffness_from_static_stiffness_and_added_mass(linear_valve):
    m_true, k_true = linear_valve.modal_mass_kg, linear_valve.modal_stiffness_n_per_m
    base = identify_response(*_trace(linear_valve, seed=3), kind="step")
    dm = 0.3 * m_true
    loaded = identify_response(*_trace(linear_valve, added_mass=dm, seed=4), kind="step")
    assert loaded.natural_frequency_hz == pytest.approx(
        linear_valve.modes[0].frequency_hz / np.sqrt(1.3), rel=5e-3)
    by_mass = modal_from_added_mass(base, loaded, dm)
    assert by_mass.modal_mass_kg == pytest.approx(m_true, rel=0.02)
    assert by_mass.modal_stiffness_n_per_m == pytest.approx(k_true, rel=0.02)
    assert by_mass.modal_mass_uncertainty_kg > 0
    by_k = modal_from_static_stiffness(base, k_true)
    assert by_k.modal_mass_kg == pytest.approx(m_true, rel=0.02)
    with pytest.raises(IdentificationError, match="not below"):
        modal_from_added_mass(loaded, base, dm)


def test_pulse_response_of_the_rig(default_case):
    """The flutter inside a rig pulse (gas-coupled): auto picks the pulse window; the
    frequency is the natural one shifted by gas stiffness (measured +4 % at 10 kPa)."""
    v = build.valve_from_case(default_case, "suction")
    res = simulate_rig(RigInputs(v, 1e4, SlottedDisc(4, 8.0, 0.010, 0.05, 0.006), 2e-5,
                                 duration_s=0.13))
    ident = identify_response(res.time_s, res.lift_m)
    assert ident.kind == "pulse"
    assert ident.natural_frequency_hz == pytest.approx(v.modes[0].frequency_hz, rel=0.10)


def test_bad_traces_are_named():
    t = np.linspace(0, 0.01, 200)
    x = 1e-3 * np.exp(-50 * t) * np.cos(2 * np.pi * 300 * t)
    with pytest.raises(IdentificationError, match="too short"):
        identify_response(t[:20], x[:20])
    with pytest.raises(IdentificationError, match="oscillations"):
        identify_response(t[:75], x[:75], kind="decay")  # 1.1 cycles, 0.85 fitted
    bad = x.copy()
    bad[17] = np.nan
    with pytest.raises(IdentificationError, match="sample 17"):
        identify_response(t, bad)
    tt = t.copy()
    tt[40] = tt[39]
    with pytest.raises(IdentificationError, match="not increasing at sample 40"):
        identify_response(tt, x)
    with pytest.raises(IdentificationError, match="kind"):
        identify_response(t, x, kind="chirp")
