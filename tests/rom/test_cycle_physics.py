"""Physics of the cycle that the balances computed inside the kernel cannot vouch for.

Each test compares the cycle with something it does not compute itself: a closed form, a
conservation statement between two different outputs, the documented correlation evaluated
at the sampled states, or CoolProp called directly. They were written for the mutation check
(``python -m tests.mutations``, docs/verification.md): each catches at least one deliberate
error that every other fast test let through.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reedsim.pipeline import build
from rom import _dynamics as D
from rom import _kernels as K
from rom.cycle import SolverOptions, initial_state, revolution, simulate, state_layout
from rom.errors import ConvergenceError
from rom.flow import ValveFlow
from rom.kinematics import Kinematics

#: 1 Btu (International Table) = 1055.05585262 J, so 1 W = 3600 / 1055.05585262 Btu/h
#: (NIST SP 811, appendix B.8).
BTU_PER_WH = 3600.0 / 1055.05585262


def _sealed(valve, force_area=0.0):
    """The valve with no flow area (and a constant force area)."""
    x = np.linspace(0.0, 3e-3, 4)
    return replace(valve, flow=ValveFlow(x, np.zeros(4), np.full(4, force_area),
                                         valve.port_area_m2))


def test_eer_is_capacity_over_electric_power_from_coolprop(default_case, default_result):
    """EER from its definition with everything recomputed outside the cycle: capacity
    ``mdot (h(p_e, T_suc) - h(p_c, T_liq))`` with CoolProp called directly at the case's
    rating point, indicated power from the trapezoid of the sampled p-V loop, the case's
    efficiencies, and the Btu of NIST SP 811. Measured agreement 4.1e-6 (the p-V quadrature
    error on 1440 samples); tolerance 4e-5."""
    from CoolProp import CoolProp as CP

    op = default_case.operating_point
    fluid = op.refrigerant
    pe = CP.PropsSI("P", "T", op.evaporating_temperature_k, "Q", 1, fluid)
    pc = CP.PropsSI("P", "T", op.condensing_temperature_k, "Q", 1, fluid)
    h1 = CP.PropsSI("H", "P", pe, "T", op.suction_temperature_k, fluid)
    h4 = CP.PropsSI("H", "P", pc, "T", op.liquid_temperature_k, fluid)
    r = default_result
    f = r.inputs.speed_hz
    p, v = r.pressure_pa, r.volume_m3
    work = -np.sum(0.5 * (p + np.roll(p, -1)) * (np.roll(v, -1) - v))
    comp = default_case.compressor
    electric = work * f / (comp.mechanical_efficiency * comp.motor_efficiency)
    capacity = r.figures["mass_flow_kg_s"] * (h1 - h4)
    assert r.figures["cooling_capacity_w"] == pytest.approx(capacity, rel=1e-9)
    assert r.figures["electrical_power_w"] == pytest.approx(electric, rel=4e-5)
    assert r.eer_btu_per_wh == pytest.approx(BTU_PER_WH * capacity / electric, rel=4e-5)


def test_delivered_mass_equals_net_suction_mass_minus_leakage(default_result):
    """Mass conservation between different outputs of the converged revolution: the
    delivered mass (net through the discharge valve) equals the net mass through the suction
    valve (forward minus backflow, from the suction summary) minus the piston leakage. Both
    valves have backflow in the default case. Measured 1.7e-6 (the cylinder mass drifts
    from one revolution to the next within the periodic tolerance); tolerance 1e-5."""
    r = default_result
    f = r.inputs.speed_hz
    delivered = r.figures["mass_flow_kg_s"] / f
    net_suction = r.suction.forward_mass_kg - r.suction.backflow_kg
    assert r.suction.backflow_kg > 0 and r.discharge.backflow_kg > 0
    leak = r.figures["piston_leakage_kg_s"] / f
    assert delivered == pytest.approx(net_suction - leak, rel=1e-5)
    # and the discharge summary on its own: forward minus backflow is the delivered mass
    assert r.discharge.forward_mass_kg - r.discharge.backflow_kg == pytest.approx(delivered,
                                                                                 rel=1e-12)


def test_max_cycles_is_the_number_of_revolutions_allowed(default_inputs, default_result):
    """``solver.max_cycles = n`` allows n revolutions: the default case converges in n, so
    it converges with max_cycles = n and fails with n - 1 (a ConvergenceError that says so)."""
    n = default_result.cycles_to_converge
    r = simulate(replace(default_inputs, solver=replace(default_inputs.solver, max_cycles=n)))
    assert r.cycles_to_converge == n
    assert r.eer_btu_per_wh == default_result.eer_btu_per_wh
    with pytest.raises(ConvergenceError, match=f"after {n - 1} revolutions"):
        simulate(replace(default_inputs, solver=replace(default_inputs.solver,
                                                        max_cycles=n - 1)))


def _ideal_gas_inputs(default_case, **changes):
    # a fixed inlet state (the default case's shell balance would move it)
    case = default_case.replace({"cylinder.gas_model": "ideal",
                                 "suction_heating.model": "effectiveness", **changes})
    return build.cycle_inputs(case)


def test_static_lift_under_constant_pressure_difference(default_case):
    """A reed under a constant pressure difference settles at the static lift
    ``x = dp A_fe gamma phi / (A_port omega^2)`` (= dp A_fe eta / k in port coordinates).

    The cylinder is held at constant pressure: stroke 1 nm (volume constant to 1e-9), both
    valves sealed, no wall heat or leakage; the suction reed sees ``dp = p_s - p`` on a
    constant force area, starts free on the seat and is damped (zeta 0.5: the transient
    decays by e^-21 = 5e-10 in the revolution). Measured: lift 2.6e-8 relative (the
    integrator at rtol 1e-9), tolerance 1e-7; cylinder pressure held to 2e-11, tolerance
    1e-10."""
    inputs = _ideal_gas_inputs(default_case, **{"cylinder.heat_transfer": "none",
                                                "cylinder.piston_gap_m": 0.0})
    kin = inputs.kinematics
    still = Kinematics(kin.bore_m, 1e-9, kin.connecting_rod_m, kin.clearance_volume_m3)
    s = inputs.suction
    mode = replace(s.modes[0], damping_ratio=0.5)
    a_fe = 1.3 * s.port_area_m2
    valve = replace(_sealed(s, a_fe), modes=(mode,), stop_lift_m=None)
    inputs = replace(inputs, kinematics=still, suction=valve, discharge=_sealed(inputs.discharge),
                     solver=SolverOptions(relative_tolerance=1e-9, max_step_deg=0.5))
    gas = inputs.gas
    ps = inputs.suction_pressure_pa
    dp = 2.0e3
    rho, u = gas.state_ph(ps - dp, gas.inlet_state()[2])
    y, flags = initial_state(inputs)
    y[0] = rho * kin.clearance_volume_m3
    y[1] = y[0] * u
    flags[0] = K.FREE
    y_end, _f, samples, _i = revolution(inputs, y, flags)
    p_cyl = samples[-1, 1 + K.A_P]
    assert p_cyl == pytest.approx(ps - dp, rel=1e-10)
    x_ref = (ps - p_cyl) * a_fe * mode.gamma_port * mode.phi_port / (
        s.port_area_m2 * mode.omega_rad_s**2)
    x_end = mode.phi_port * y_end[state_layout(inputs)["suction"]]
    assert x_end == pytest.approx(x_ref, rel=1e-7)
    # the same in port coordinates: dp A_fe eta / k
    assert x_ref == pytest.approx(dp * a_fe * valve.eta / valve.modal_stiffness_n_per_m,
                                  rel=5e-9)  # measured 5e-10 (dp of the state_ph solve)


def test_breathing_cylinder_keeps_the_inlet_temperature(default_case):
    """The cylinder breathes through a wide-open suction valve (lift prescribed, flow area
    twice the port), the discharge valve sealed, ideal gas, adiabatic, no leakage. The gas
    throttled into the cylinder keeps its stagnation enthalpy (ideal gas: its temperature)
    and the gas pushed back leaves with the cylinder's, so the cylinder stays at the inlet
    state: T within about (kappa-1)/kappa dp/p of T_in, dp the velocity head through the
    valve. Measured max |T - T_in| = 0.12 K and |p / p_s - 1| = 2.9e-3 (at peak piston
    speed), mass at BDC 1.5e-4 below rho_in V; tolerances 0.25 K (a 2 % error in a stream
    enthalpy moves T by 7 K), 5e-3 and 1e-3."""
    inputs = _ideal_gas_inputs(default_case, **{"cylinder.heat_transfer": "none",
                                                "cylinder.piston_gap_m": 0.0})
    s = inputs.suction
    x = np.array([0.0, 1e-3, 2e-3])
    a = 2 * s.port_area_m2
    wide = replace(s, flow=ValveFlow(x, np.array([0.0, a, a]), np.full(3, s.port_area_m2),
                                     s.port_area_m2))
    inputs = replace(inputs, suction=wide, discharge=_sealed(inputs.discharge),
                     suction_prescribed_lift_m=np.full(360, 1.5e-3),
                     solver=SolverOptions(relative_tolerance=1e-8, max_step_deg=0.5))
    gas = inputs.gas
    rho_in, u_in, _h = gas.inlet_state()
    y, flags = initial_state(inputs)
    y[0] = rho_in * inputs.kinematics.clearance_volume_m3
    y[1] = y[0] * u_in
    flags[0] = K.PRESCRIBED
    _y, _f, samples, _i = revolution(inputs, y, flags)
    t_in = gas.rating.inlet_temperature_k
    temp = samples[:, 1 + K.A_T]
    p = samples[:, 1 + K.A_P]
    assert np.max(np.abs(temp - t_in)) < 0.25
    assert np.max(np.abs(p / inputs.suction_pressure_pa - 1)) < 5e-3
    # the cylinder filled: at BDC it holds the inlet density in the full volume
    i_bdc = samples.shape[0] // 2
    v_bdc = inputs.kinematics.volume_m3(np.pi)
    assert samples[i_bdc, K.N_SAMPLE] == pytest.approx(rho_in * v_bdc, rel=1e-3)


def _heated_ideal_run(default_case):
    inputs = _ideal_gas_inputs(default_case)
    assert inputs.heat_transfer and inputs.piston_gap_m > 0
    return inputs, simulate(inputs)


@pytest.fixture(scope="module")
def heated(default_case):
    return _heated_ideal_run(default_case)


def _adair_heat_rate(inputs, theta, volume, rho, temperature):
    """docs/rom.md: Nu = 0.053 Re^0.8 Pr^0.6 with Re = rho w D_h^2 / mu, D_h = 6 V / A_wall,
    A_wall = two bore disks (head, piston) + the liner over the gas height V / A_p,
    w = 2 omega in the suction stroke and omega otherwise; Q = h A_wall (T_w - T)."""
    rating, kin = inputs.gas.rating, inputs.kinematics
    mu, k, cp = (rating.inlet_viscosity_pa_s, rating.inlet_conductivity_w_m_k,
                 rating.inlet_cp_j_kg_k)
    omega = 2 * np.pi * inputs.speed_hz
    area = 2 * np.pi * kin.bore_m**2 / 4 + np.pi * kin.bore_m * volume / kin.piston_area_m2
    d_h = 6 * volume / area
    w = np.where(np.mod(theta, 2 * np.pi) < np.pi, 2 * omega, omega)
    re = rho * w * d_h**2 / mu
    h = 0.053 * k / d_h * re**0.8 * (cp * mu / k) ** 0.6
    return h * area * (inputs.wall_temperature_k - temperature)


def test_wall_heat_is_the_adair_correlation_at_the_sampled_states(heated):
    """Wall heat (Adair, Qvale & Pearson 1972, as docs/rom.md states it) recomputed from the
    gas states; ideal gas, so mu, k, cp are the inlet values. (1) At the kernel's samples of a
    revolution: measured 1e-15 relative (same formula, other code), tolerance 1e-12. (2) The
    heat per revolution (the kernel's quadrature) against the mean over the result's 1440
    uniform samples, p and T -> rho = p / (R T): measured 3.8e-4 of the gross heat
    (mean |Q|; the net is a small difference of in- and outflow), a first-order quadrature
    error (w jumps at BDC); tolerance 2e-3 of the gross."""
    inputs, r = heated
    kin = inputs.kinematics
    samples = _converged_samples(r)
    theta = 2 * np.pi * inputs.speed_hz * samples[:, 0]
    v = kin.volume_m3(theta)
    assert np.allclose(samples[:, 1 + K.A_V], v, rtol=1e-12)
    q = _adair_heat_rate(inputs, theta, v, samples[:, K.N_SAMPLE] / v, samples[:, 1 + K.A_T])
    assert np.allclose(samples[:, 1 + K.A_QDOT], q, rtol=1e-12, atol=0)
    theta, t = np.radians(r.theta_deg), r.temperature_k
    rho = r.pressure_pa / (inputs.gas.gas_constant * t)
    q = _adair_heat_rate(inputs, theta, kin.volume_m3(theta), rho, t)
    assert abs(r.figures["wall_heat_w"] - np.mean(q)) < 2e-3 * np.mean(np.abs(q))


def test_piston_leakage_is_the_gap_flow_formula(heated):
    """Leakage against the laminar gap flow of docs/rom.md over the result's sampled
    pressures: ``mdot = rho pi D g^3 (p - p_s) / (12 mu L_p)`` (cylinder density when
    p > p_s, inlet density otherwise; ideal gas: rho = p / (R T), mu the inlet value), mean
    over the 1440 uniform samples. Measured 3.8e-7 relative (quadrature of a smooth,
    positive rate); tolerance 4e-6."""
    inputs, r = heated
    kin = inputs.kinematics
    ps = inputs.suction_pressure_pa
    cond = np.pi * kin.bore_m * inputs.piston_gap_m**3 / (
        12 * inputs.gas.rating.inlet_viscosity_pa_s * inputs.piston_length_m)
    p = r.pressure_pa
    rho = np.where(p > ps, p / (inputs.gas.gas_constant * r.temperature_k),
                   inputs.gas.inlet_state()[0])
    mdot = np.mean(rho * cond * (p - ps))
    assert mdot > 0
    assert r.figures["piston_leakage_kg_s"] == pytest.approx(mdot, rel=4e-6)


def _converged_samples(result):
    """Kernel samples (all aux columns) of one revolution from the converged state. Not the
    converged revolution itself: ``revolution`` starts from the initial guess of the
    discharge back-flow enthalpy, not the converged one, so use it for pointwise checks."""
    _y, _f, samples, _i = revolution(result.inputs, result.final_state.copy(),
                                     result.final_flags.copy())
    return samples


def test_nozzle_against_the_isentropic_orifice_formulas():
    """Saint-Venant-Wantzel: subsonic ``mdot = A sqrt(2 kappa/(kappa-1) p0 rho0
    (pr^(2/kappa) - pr^((kappa+1)/kappa)))``; choked below
    ``pr* = (2/(kappa+1))^(kappa/(kappa-1))``: ``mdot = A sqrt(kappa p0 rho0
    (2/(kappa+1))^((kappa+1)/(kappa-1)))`` (e.g. Anderson, Modern Compressible Flow, eq.
    5.21); low Mach: ``A sqrt(2 rho0 dp)``. Exact formulas: tolerance 1e-12 (round-off)."""
    area, p0, rho0 = 3e-5, 7.6e5, 20.0
    for kappa in (1.1, 1.4):
        crit = (2 / (kappa + 1)) ** (kappa / (kappa - 1))
        choked = area * np.sqrt(kappa * p0 * rho0 * (2 / (kappa + 1)) ** (
            (kappa + 1) / (kappa - 1)))
        for pr in (0.05, 0.5 * crit, 0.999 * crit):
            assert D.nozzle(area, p0, rho0, pr * p0, kappa) == pytest.approx(choked, rel=1e-12)
        for pr in (1.001 * crit, 0.8, 0.95):
            ref = area * np.sqrt(2 * kappa / (kappa - 1) * p0 * rho0 * (
                pr ** (2 / kappa) - pr ** ((kappa + 1) / kappa)))
            assert D.nozzle(area, p0, rho0, pr * p0, kappa) == pytest.approx(ref, rel=1e-12)
        dp = 1e-6 * p0
        assert D.nozzle(area, p0, rho0, p0 - dp, kappa) == pytest.approx(
            area * np.sqrt(2 * rho0 * dp), rel=1e-5)  # next term: (1 + 1/kappa) dp/(4 p0)
        assert D.nozzle(area, p0, rho0, p0 * 1.01, kappa) == 0.0


def test_r600a_gas_constant_and_ideal_gas_heat_capacities(default_inputs):
    """R = R_u / M for isobutane, M = 58.1222 g/mol (NIST Chemistry WebBook), R_u =
    8.314462618 J/(mol K) (CODATA 2018): 143.05 J/(kg K); tolerance 1e-5 (digits of M).
    The ideal-gas model keeps Mayer's relation cv = cp - R at the inlet state, exactly."""
    gas = default_inputs.gas
    assert gas.gas_constant == pytest.approx(8.314462618 / 0.0581222, rel=1e-5)
    rating = gas.rating
    cv = gas.params[8]
    assert cv == pytest.approx(rating.inlet_cp_j_kg_k - gas.gas_constant, rel=1e-15)
    assert 1.0 < rating.inlet_cp_j_kg_k / cv < 1.2   # R600a: kappa about 1.1 (docs/rom.md)
