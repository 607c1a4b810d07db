"""Pressure-pulse rig (Bhakta et al. 2012, sec. 4.2): network, contact and the paper's
observations.

References: Cavalieri's principle for the slotted-disc opening; the isentropic nozzle
(Saad, *Compressible Fluid Flow*, ch. 4) for orifices in series; the undamped oscillator
(Rao, *Mechanical Vibrations*, sec. 2.2) for the first seat arrival; the paper's Figs. 7, 8
and 10 for the behaviour with a stop, without one and under a constant supply.
"""

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from reedsim.pipeline import build
from rom.errors import ModelError
from rom.flow import ValveFlow
from rom.rig import (
    ConstantOpening,
    RigInputs,
    SlottedDisc,
    oscillation_metrics,
    pulse_metrics,
    simulate_rig,
)

DISC = SlottedDisc(4, 8.0, 0.010, 0.05, 0.006)


@pytest.fixture(scope="module")
def suction(default_case):
    return build.valve_from_case(default_case, "suction")


def _mdot(area, p0, t0, p1, r=287.05, kappa=1.4):
    """Isentropic nozzle, written out independently of the kernel (Saad, eq. 4.24)."""
    rho0 = p0 / (r * t0)
    pr = max(p1 / p0, (2 / (kappa + 1)) ** (kappa / (kappa - 1)))
    psi = 2 * kappa / (kappa - 1) * (pr ** (2 / kappa) - pr ** ((kappa + 1) / kappa))
    return area * np.sqrt(p0 * rho0 * psi)


def test_disc_opening_integral_and_full_opening():
    # Cavalieri: a band of width w sweeping a disk at speed v gives int A dt = A_disk w / v
    t = np.linspace(0, DISC.pulse_period_s, 200001)
    a = DISC.open_area_m2(t)
    a_nozzle = np.pi * 0.003**2
    expected = DISC.discharge_coefficient * a_nozzle * DISC.slot_width_m / DISC.slot_speed_m_s
    integral = np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(t))
    assert integral == pytest.approx(expected, rel=1e-6)  # trapezoid rule on 2e5 intervals
    assert a.max() == pytest.approx(DISC.discharge_coefficient * a_nozzle, rel=1e-12)
    assert np.count_nonzero(a > 0) / a.size == pytest.approx(
        DISC.open_duration_s / DISC.pulse_period_s, abs=1e-4)
    round_disc = replace(DISC, slot_shape="round", slot_width_m=0.004)
    # a 4 mm hole inside a 6 mm nozzle: at most the hole's area
    assert round_disc.open_area_m2(t).max() == pytest.approx(0.8 * np.pi * 0.002**2, rel=1e-6)


def test_bad_rig_inputs_name_the_field(suction):
    with pytest.raises(ModelError, match="slot_width_m"):
        SlottedDisc(40, 8.0, 0.010, 0.05, 0.006)
    with pytest.raises(ModelError, match="manifold_volume_m3"):
        RigInputs(suction, 1e4, DISC, -1.0)
    with pytest.raises(ModelError, match="gas"):
        RigInputs(suction, 1e4, DISC, 1e-5, gas="helium")


@pytest.mark.parametrize(("volume", "model"), [(2e-5, "adiabatic"), (2e-5, "isothermal"),
                                               (0.0, "adiabatic")])
def test_orifices_in_series_steady_state(suction, volume, model):
    """Reed held on a stop: disc and valve are two fixed orifices in series; the manifold
    settles where their mass flows agree (independent nozzle formula and brentq)."""
    valve = replace(suction, stop_lift_m=0.5e-3, stop_restitution=0.0)
    a_disc = 1.2e-5
    inp = RigInputs(valve, 1.0e4, ConstantOpening(a_disc), volume, manifold_model=model,
                    duration_s=0.6, sample_rate_hz=2000)
    res = simulate_rig(inp)
    assert res.valve_state[-1] == 2  # held on the stop
    a_valve = float(valve.flow.flow_area(0.5e-3))
    ps, pa, t0 = 101325.0 + 1.0e4, 101325.0, 293.15
    p = brentq(lambda p: _mdot(a_disc, ps, t0, p) - _mdot(a_valve, p, t0, pa), pa + 1, ps - 1,
               xtol=1e-6)
    # steady after ~50 gas exchange times of the manifold; 1e-5: integrator tolerance scale
    assert res.differential_pressure_pa[-1] == pytest.approx(p - pa, rel=1e-5)
    # adiabatic manifold, steady: h_in = h_out, so the manifold is at the supply temperature
    assert res.manifold_temperature_k[-1] == pytest.approx(t0, rel=1e-6)
    if volume > 0:
        assert res.figures["mass_balance_error"] < 1e-9


def test_first_seat_arrival_and_rebound(suction):
    """No gas force: released from x0, the reed reaches the seat after a quarter period at
    speed x0 w and rebounds at e x0 w (contact rules of INTERFACES.md)."""
    x = np.linspace(0, 3e-3, 5)
    dead = ValveFlow(x, np.zeros(5), np.zeros(5), suction.port_area_m2)
    valve = replace(suction, flow=dead, modes=(replace(suction.modes[0], damping_ratio=0.0),))
    inp = RigInputs(valve, 0.0, ConstantOpening(1e-6), 0.0, initial_lift_m=1e-3,
                    duration_s=0.004, relative_tolerance=1e-10,
                    pressure_trace=(np.array([0.0, 1.0]), np.zeros(2)))
    res = simulate_rig(inp)
    w = valve.modes[0].omega_rad_s
    seat = res.impacts[np.isin(res.impacts[:, 1], (1, 3))]
    assert seat[0, 0] == pytest.approx(np.pi / (2 * w), rel=1e-6)  # event location 1e-12
    assert seat[0, 2] == pytest.approx(1e-3 * w, rel=1e-6)
    assert seat[1, 2] == pytest.approx(valve.seat_restitution * 1e-3 * w, rel=1e-6)


def test_stop_holds_the_reed_through_the_pulse_and_no_stop_flutters(suction):
    """Paper, Fig. 10: with a stop the reed stays on it for the pulse without flutter;
    Fig. 8: without a stop it flutters at about its natural frequency."""
    free = simulate_rig(RigInputs(suction, 1.0e4, DISC, 2e-5, duration_s=0.26))
    stop = simulate_rig(RigInputs(replace(suction, stop_lift_m=0.5e-3), 1.0e4, DISC, 2e-5,
                                  duration_s=0.26))
    f_n = suction.modes[0].frequency_hz
    for p in pulse_metrics(free):
        assert p["flutter_peaks"] >= 4
        # gas stiffness and manifold coupling shift it: measured +4 % at 10 kPa
        assert p["flutter_frequency_hz"] == pytest.approx(f_n, rel=0.10)
    for p in pulse_metrics(stop):
        assert p["flutter_peaks"] <= 1
        assert p["open_time_on_stop_fraction"] > 0.5
        assert p["peak_lift_m"] == pytest.approx(0.5e-3, rel=1e-9)


def test_constant_supply_oscillation_phase_and_volume_limit(suction):
    """Paper, Fig. 7: under a constant supply dp and lift oscillate about a mean, nearly
    180 deg apart; the manifold's compliance drives it, so it dies out as V -> 0."""
    amp = {}
    for volume in (7e-6, 2e-6, 0.0):
        res = simulate_rig(RigInputs(suction, 1.0e4, ConstantOpening(2e-5), volume,
                                     duration_s=0.3))
        osc = oscillation_metrics(res, from_time_s=0.2)
        amp[volume] = osc["lift_amplitude_m"] / osc["mean_lift_m"]
        if volume == 7e-6:
            # a sustained oscillation about the mean, off the seat
            early = oscillation_metrics(res, from_time_s=0.1)["lift_amplitude_m"]
            assert osc["lift_amplitude_m"] > 0.9 * early
            assert res.figures["seat_impacts"] == 0
            assert abs(abs(osc["phase_dp_minus_lift_deg"]) - 180) < 25  # measured 165 deg
            assert osc["frequency_hz"] == pytest.approx(suction.modes[0].frequency_hz, rel=0.15)
    assert amp[7e-6] > 0.3
    assert amp[7e-6] > amp[2e-6] > amp[0.0]
    assert amp[0.0] < 1e-3


def test_rig_gases_are_the_published_constants():
    """R = R_u / M with R_u = 8.314462618 J/(mol K) (CODATA 2018) and M = 28.9647 g/mol for
    dry air (ISO 2533 standard atmosphere) and 28.0134 g/mol for N2; kappa = 1.4 for both
    diatomic gases near room temperature. Tolerance 1e-4 (the tabulated digits)."""
    from rom.rig import GASES

    r_u = 8.314462618
    for name, molar_mass in (("air", 0.0289647), ("nitrogen", 0.0280134)):
        r, kappa = GASES[name]
        assert r == pytest.approx(r_u / molar_mass, rel=1e-4)
        assert kappa == pytest.approx(1.4, rel=1e-3)
