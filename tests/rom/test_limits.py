"""Limits of the real-valve cycle with closed forms (issue 12, item 3).

Only the public API (rom.cycle, rom.rig, rom.valve, rom.flow, rom.properties) is used, so the
checks hold across a change of the compiled kernels. Each test names its reference and the
reason for its tolerance.
"""

from dataclasses import replace
from decimal import Decimal, getcontext

import numpy as np
import pytest
from CoolProp import CoolProp as CP
from scipy.integrate import simpson
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from rom.cycle import simulate
from rom.flow import ValveFlow
from rom.rig import GASES, ConstantOpening, RigInputs, simulate_rig
from rom.valve import ValveMode

# ---------------------------------------------------------------------------------------
# orifice flux: the isentropic nozzle, choked and at low Mach number


def _isentropic_flux(area, p0, t0, p1, r, kappa):
    """Isentropic orifice mass flow (Anderson, *Modern Compressible Flow*, eq. 5.21, written
    per unit pressure ratio; Saad, *Compressible Fluid Flow*, eq. 4.24), evaluated in 50-digit
    decimal arithmetic from the same double inputs (no cancellation at low Mach number):
    ``mdot = A sqrt(p0 rho0) sqrt(2k/(k-1) (pr^(2/k) - pr^((k+1)/k)))``, ``pr`` clamped at the
    critical ratio ``(2/(k+1))^(k/(k-1))`` (choking)."""
    getcontext().prec = 50
    a, p0d, p1d = Decimal(area), Decimal(p0), Decimal(p1)
    k = Decimal(kappa)
    rho0 = p0d / (Decimal(r) * Decimal(t0))
    pr = p1d / p0d
    crit = (Decimal(2) / (k + 1)) ** (k / (k - 1))
    pr = max(pr, crit)
    psi = 2 * k / (k - 1) * (pr ** (2 / k) - pr ** ((k + 1) / k))
    return float(a * (p0d * rho0 * psi).sqrt())


def _rig_flux(valve, dp_pa, area=2.0e-5):
    """The valve mass flow the rig kernel reports for a prescribed constant manifold
    pressure (docs/rig.md: manifold at supply temperature) through a flow table whose
    effective area is ``area`` at every lift, so that the reed's motion does not matter."""
    lift = np.linspace(0.0, 2e-3, 5)
    flow = ValveFlow(lift, np.full(5, area), np.full(5, valve.port_area_m2),
                     valve.port_area_m2)
    v = replace(valve, flow=flow, stop_lift_m=None)
    t = np.array([0.0, 1.0])
    inputs = RigInputs(v, 0.0, ConstantOpening(1e-6), 1e-6, duration_s=2e-4,
                       sample_rate_hz=2e4, pressure_trace=(t, np.full(2, dp_pa)))
    res = simulate_rig(inputs)
    return float(np.median(res.valve_mass_flow_kg_s)), inputs


@pytest.fixture(scope="module")
def suction(default_inputs):
    return default_inputs.suction


# series-expansion range (dp/p0 < 1e-7), the cancellation range just above it, subsonic,
# choked (p0/p1 = 3 > 1.893 for kappa 1.4), and reverse flow
FLUX_DP = [1e-3, 5e-3, 2e-2, 1e-1, 1.0, 1e2, 1e4, 1e5, 2.0e5, -1e4, -5e-3]


@pytest.mark.parametrize("dp", FLUX_DP)
def test_orifice_flux_matches_the_isentropic_formula(suction, dp):
    """Within 1e-9, the issue's bound, and within 1e-14 (measured 3.3e-16 over these points;
    the bound allows a few tens of ulp for the platform's exp / expm1 / log1p). The former
    kernel failed at dp = 1e-3 and 5e-3 Pa by 1.8e-8 (a wrong second-order term of its
    low-Mach series)."""
    mdot, inp = _rig_flux(suction, dp)
    r, kappa = GASES[inp.gas]
    pa = inp.atmospheric_pressure_pa
    p = pa + dp  # the manifold pressure as the kernel forms it (the same double)
    t = inp.temperature_k
    if dp >= 0:
        ref = _isentropic_flux(2.0e-5, p, t, pa, r, kappa)
    else:
        ref = -_isentropic_flux(2.0e-5, pa, t, p, r, kappa)
    assert mdot == pytest.approx(ref, rel=1e-9, abs=0.0)
    assert mdot == pytest.approx(ref, rel=1e-14, abs=0.0)


def test_choked_flux_is_independent_of_the_back_pressure(suction):
    """Choked: mdot = A p0 sqrt(k/(R T0)) (2/(k+1))^((k+1)/(2(k-1))) (Anderson eq. 5.21 at
    M = 1) for any p0/p1 above the critical ratio; 1e-9 as above."""
    for dp in (2.0e5, 4.0e5):
        mdot, inp = _rig_flux(suction, dp)
        r, k = GASES[inp.gas]
        p0 = inp.atmospheric_pressure_pa + dp
        ref = 2.0e-5 * p0 * np.sqrt(k / (r * inp.temperature_k)) * (2 / (k + 1)) ** (
            (k + 1) / (2 * (k - 1)))
        assert mdot == pytest.approx(ref, rel=1e-9, abs=0.0)
    assert mdot == pytest.approx(ref, rel=1e-14, abs=0.0)


def test_low_mach_flux_tends_to_the_incompressible_orifice(suction):
    """docs/rom.md: mdot -> A sqrt(2 rho0 dp) at low Mach number; the next term of the
    expansion is the factor (1 - 3 dp / (4 kappa p0)) (series of the isentropic formula).
    Both within 1e-9 at dp / p0 = 5e-8 (the first alone is off by 2.7e-8 there)."""
    dp = 5e-3
    mdot, inp = _rig_flux(suction, dp)
    r, k = GASES[inp.gas]
    pa = inp.atmospheric_pressure_pa
    p0 = pa + dp
    eps = (p0 - pa) / p0
    rho0 = p0 / (r * inp.temperature_k)
    incompressible = 2.0e-5 * np.sqrt(2 * rho0 * (p0 - pa))
    assert mdot == pytest.approx(incompressible * (1 - 0.75 * eps / k), rel=1e-9, abs=0.0)
    assert abs(mdot / incompressible - 1) > 1e-8


# ---------------------------------------------------------------------------------------
# static lift


def test_static_lift_under_constant_pressure_is_dp_afe_over_k(suction):
    """A reed of eta = 1 (gamma = A_port phi) under a constant dp settles at
    x = dp A_fe(x) / k (INTERFACES.md valve model at rest; k = omega^2 / phi^2), solved with
    scipy's PCHIP of the same table. 0.1 % is the issue's bound; the measured error is the
    integration error once settled (60 time constants): 3e-10."""
    m = suction.modes[0]
    mode = ValveMode(m.frequency_hz, 0.7, m.phi_port, suction.port_area_m2 * m.phi_port)
    v = replace(suction, modes=(mode,))
    dp = 1.0e4  # about 0.7 mm: A_fe 6 % above its lift-0 value
    tau = 1 / (0.7 * mode.omega_rad_s)
    inputs = RigInputs(v, 0.0, ConstantOpening(1e-6), 1e-6, duration_s=60 * tau,
                       sample_rate_hz=2e4, relative_tolerance=1e-9,
                       pressure_trace=(np.array([0.0, 1.0]), np.full(2, dp)))
    res = simulate_rig(inputs)
    k = mode.omega_rad_s**2 / mode.phi_port**2
    afe = PchipInterpolator(v.flow.lift_m, v.flow.effective_force_area_m2)
    x = brentq(lambda x: x - dp * float(afe(x)) / k, 0.0, float(v.flow.lift_m[-1]))
    assert res.lift_m[-1] == pytest.approx(x, rel=1e-3, abs=0.0)
    assert res.lift_m[-1] == pytest.approx(x, rel=3e-9, abs=0.0)  # 10 x the measured 3e-10
    # and not the force of the lift-0 area alone
    assert abs(res.lift_m[-1] - dp * float(afe(0.0)) / k) > 1e-2 * x


# ---------------------------------------------------------------------------------------
# wall heat and leakage against hand calculations on the sampled history


def _ideal_gas_case(default_case, **changes):
    from reedsim import build

    # a fixed inlet state (the default case's shell balance would move it)
    case = default_case.replace({"cylinder.gas_model": "ideal",
                                 "suction_heating.model": "effectiveness", **changes})
    return build.cycle_inputs(case)


def _cycle_integral(result, values, split=None):
    """Time integral over the converged revolution of a sampled periodic quantity: the
    samples and the first sample again at 360 deg, Simpson's rule. ``split``: a second
    sampled quantity that replaces ``values`` from BDC on (the wall-heat velocity jumps at
    BDC; each half is integrated with its own one-sided values)."""
    th = np.radians(np.append(result.theta_deg, 360.0))
    v = np.append(values, values[0])
    w = 1.0 / (2 * np.pi * result.inputs.speed_hz)
    if split is None:
        return float(simpson(v, x=th)) * w
    b = np.append(split, split[0])
    i = int(np.searchsorted(th, np.pi))
    assert th[i] == pytest.approx(np.pi)
    return (float(simpson(v[:i + 1], x=th[:i + 1])) + float(simpson(b[i:], x=th[i:]))) * w


def _adair(result, rho, mu, kc, cp, wg_factor):
    """Adair et al. (1972) heat rate with ``w_g = wg_factor omega`` at every sample."""
    inp = result.inputs
    kin = inp.kinematics
    ap = np.pi * kin.bore_m**2 / 4
    vol = result.volume_m3
    area = 2 * ap + np.pi * kin.bore_m * vol / ap
    dh = 6 * vol / area
    re = rho * wg_factor * 2 * np.pi * inp.speed_hz * dh**2 / mu
    h = 0.053 * kc / dh * re**0.8 * (cp * mu / kc) ** 0.6
    return h * area * (inp.wall_temperature_k - result.temperature_k)


@pytest.fixture(scope="module")
def ideal_result(default_case):
    inputs = _ideal_gas_case(default_case)
    solver = replace(inputs.solver, relative_tolerance=1e-9, periodic_tolerance=1e-6,
                     output_points=5760, max_cycles=200)
    return simulate(replace(inputs, solver=solver))


def test_wall_heat_matches_a_hand_calculation(ideal_result):
    """Adair, Qvale & Pearson (1972) as docs/rom.md states it, by hand on the sampled gas
    temperature and pressure history: ``Nu = 0.053 Re^0.8 Pr^0.6``, ``Re = rho w_g D_h^2/mu``,
    ``D_h = 6V/A``, ``A = 2 A_p + pi D V / A_p``, ``w_g = 2 omega`` on the suction stroke,
    ``Q = h A (T_w - T)``; the ideal gas has constant mu, k, cp (the inlet values), so the
    hand calculation differs from the kernel only by the quadrature. Measured: 4.4e-4 of the
    net heat, 3.1e-5 of the gross heat; the kernel's fixed-step-cap integration over the
    jump of ``w_g`` at BDC (which it steps across) is what is left: with max_step_deg 0.02
    it falls to 1.9e-5 / 1.3e-6. Tolerances: 1e-3 of the net, 1e-4 of the gross heat."""
    r = ideal_result
    inp = r.inputs
    rat = inp.gas.rating
    mu, kc, cp = rat.inlet_viscosity_pa_s, rat.inlet_conductivity_w_m_k, rat.inlet_cp_j_kg_k
    rho = r.pressure_pa / (inp.gas.gas_constant * r.temperature_k)
    suction_stroke = _adair(r, rho, mu, kc, cp, 2.0)
    rest = _adair(r, rho, mu, kc, cp, 1.0)
    heat = _cycle_integral(r, suction_stroke, split=rest) * inp.speed_hz
    assert r.figures["wall_heat_w"] == pytest.approx(heat, rel=1e-3, abs=0.0)
    q = np.where(np.radians(r.theta_deg) < np.pi, suction_stroke, rest)
    gross = _cycle_integral(r, np.abs(q)) * inp.speed_hz
    assert abs(r.figures["wall_heat_w"] - heat) < 1e-4 * gross
    # a wrong gas velocity (w_g = omega throughout) is 10 % off: the check has teeth
    assert abs(_cycle_integral(r, rest) * inp.speed_hz / heat - 1) > 0.05


def test_leakage_matches_the_gap_flow_formula(ideal_result):
    """docs/rom.md: ``mdot = rho pi D g^3 (p - p_s) / (12 mu L_p)`` to the shell (rho of the
    upstream side: the cylinder, or the shell gas at the inlet state), on the sampled
    pressure history; constant mu (ideal gas): quadrature only, measured 1.6e-8, bound
    2e-7."""
    r = ideal_result
    inp = r.inputs
    rat = inp.gas.rating
    ps = rat.suction_pressure_pa
    rho = r.pressure_pa / (inp.gas.gas_constant * r.temperature_k)
    rho_shell = inp.gas.inlet_state()[0]
    cond = np.pi * inp.kinematics.bore_m * inp.piston_gap_m**3 / (
        12 * rat.inlet_viscosity_pa_s * inp.piston_length_m)
    mleak = np.where(r.pressure_pa > ps, rho, rho_shell) * cond * (r.pressure_pa - ps)
    per_cycle = _cycle_integral(r, mleak)
    assert inp.piston_gap_m > 0
    leak = r.figures["piston_leakage_kg_s"] / inp.speed_hz
    assert leak == pytest.approx(per_cycle, rel=2e-7, abs=0.0)


def test_real_gas_wall_heat_and_leakage_with_coolprop_transport(default_inputs):
    """The same hand calculations for the real gas with CoolProp's mu, k, cp at the sampled
    (p, T): the kernel interpolates them from its table, which the tolerance allows for:
    heat within 5e-4 of the gross heat (measured 5.5e-5), leakage within 1e-4 (measured
    1.1e-5)."""
    solver = replace(default_inputs.solver, output_points=5760, relative_tolerance=1e-8)
    r = simulate(replace(default_inputs, solver=solver))
    inp = r.inputs
    st = CP.AbstractState("HEOS", inp.gas.fluid)
    n = r.pressure_pa.size
    rho, mu, kc, cp = (np.empty(n) for _ in range(4))
    for i, (p, t) in enumerate(zip(r.pressure_pa, r.temperature_k, strict=True)):
        st.update(CP.PT_INPUTS, p, t)
        rho[i], mu[i], kc[i], cp[i] = st.rhomass(), st.viscosity(), st.conductivity(), st.cpmass()
    kin = inp.kinematics
    heat = _cycle_integral(r, _adair(r, rho, mu, kc, cp, 2.0),
                           split=_adair(r, rho, mu, kc, cp, 1.0)) * inp.speed_hz
    q = np.where(np.radians(r.theta_deg) < np.pi, _adair(r, rho, mu, kc, cp, 2.0),
                 _adair(r, rho, mu, kc, cp, 1.0))
    gross = _cycle_integral(r, np.abs(q)) * inp.speed_hz
    assert abs(r.figures["wall_heat_w"] - heat) < 5e-4 * gross
    ps = inp.gas.rating.suction_pressure_pa
    cond = np.pi * kin.bore_m * inp.piston_gap_m**3 / (12 * mu * inp.piston_length_m)
    mleak = np.where(r.pressure_pa > ps, rho, inp.gas.inlet_state()[0]) * cond * (
        r.pressure_pa - ps)
    leak = _cycle_integral(r, mleak) * inp.speed_hz
    assert r.figures["piston_leakage_kg_s"] == pytest.approx(leak, rel=1e-4, abs=0.0)


# ---------------------------------------------------------------------------------------
# real valves of huge flow area and negligible mass: the ideal-valve cycle


def _fast_valve(v, frequency_hz=5000.0, stiffness_n_m=3.0, a_max=1e-3, x_full=1e-5):
    """A reed of negligible mass (k / omega^2 = 3e-9 kg) and a flow area 30-60 port areas
    large once 10 um open: dp across the open valve ~1e-5 of the line pressure."""
    m = stiffness_n_m / (2 * np.pi * frequency_hz) ** 2
    phi = 1 / np.sqrt(m)
    ap = v.port_area_m2
    mode = ValveMode(frequency_hz, 1.0, phi, ap * phi)
    x = np.linspace(0, 4 * x_full, 41)
    flow = ValveFlow(x, a_max * np.minimum(x / x_full, 1.0), np.full_like(x, ap), ap)
    return replace(v, modes=(mode,), flow=flow, stop_lift_m=None, preload_n=0.0,
                   seat_restitution=0.0, stop_restitution=0.0)


@pytest.mark.slow
def test_huge_light_valves_give_the_ideal_valve_cycle(default_inputs, default_result):
    """Valves of negligible mass and a huge A_ef reproduce the ideal (lossless,
    instantaneous) valves: mass flow, indicated work and EER within the issue's 0.1 %
    (measured at the default case's inlet state, 322.5 K: -7.5e-5, -6.6e-5, -8.9e-6; the
    residual valve pressure drop and lag; bounds 5e-4, 5e-4, 1e-4).

    Both cycles run at relative_tolerance 1e-8, not the default 1e-6. The open fast valve
    passes the flow with a pressure drop of about 1 Pa (2e-5 of the suction pressure, which
    is what makes the valve ideal), and the 3e-9 kg reed is driven by that drop. At 1e-6 the
    integrator's error on the cylinder pressure is not small against it: the reed chatters
    on numerical noise (236-432 logged contacts per revolution, both valves; 12-14 at
    1e-8), and at 322.5 K the chatter holds the suction reed open until 191 deg, 11 deg
    past the flow reversal, while 0.8 % of the charge goes back out: -8.0e-3 in mass flow,
    the miss of issue 14
    (at 327.7 K the chatter happened to end at BDC: -6.3e-5). At 1e-7 the miss is 1.2e-4,
    at 1e-8 -7.5e-5 at 322.5 K, -9.3e-5 at 327.7 K and -6.4e-5 at 320 K: no dependence on
    the inlet state left. The default valves drop kilopascals and do not need
    the tighter tolerance (tests/rom/test_convergence.py)."""
    tight = replace(default_inputs,
                    solver=replace(default_inputs.solver, relative_tolerance=1e-8))
    ideal = simulate(replace(tight, ideal_valves=True))
    fast = simulate(replace(tight, suction=_fast_valve(tight.suction),
                            discharge=_fast_valve(tight.discharge)))
    for key, rel in (("mass_flow_kg_s", 5e-4), ("indicated_power_w", 5e-4),
                     ("eer_btu_per_wh", 1e-4)):
        assert fast.figures[key] == pytest.approx(ideal.figures[key], rel=rel), key
    # the fast suction reed closes at the flow reversal (measured 179.94 deg), not after it
    assert abs(fast.suction.close_angle_deg - 180.0) < 1.0
    # the default valves are 9 % off the ideal EER: the limit is not met trivially
    assert default_result.eer_btu_per_wh < 0.95 * ideal.eer_btu_per_wh
