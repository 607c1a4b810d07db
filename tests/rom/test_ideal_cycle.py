"""Ideal-valve limits of the cycle against closed-form thermodynamics.

References: the polytropic reciprocating-compressor cycle with clearance, e.g. Stoecker &
Jones, *Refrigeration and Air Conditioning* (1982), ch. 11; Soedel, *Sound and Vibrations of
Positive Displacement Compressors* (2007): volumetric efficiency
``eta_v = 1 - c [(pd/ps)^(1/n) - 1]`` and indicated work per cycle
``W = n/(n-1) ps Vs eta_v [(pd/ps)^((n-1)/n) - 1]``.
"""

from dataclasses import replace

import numpy as np
import pytest

from reedsim.pipeline import build
from rom.cycle import SolverOptions, simulate


def _ideal(case, gas_kind, n=None):
    changes = {"cylinder.heat_transfer": "none", "cylinder.piston_gap_m": 0.0,
               "cylinder.gas_model": gas_kind,
               "suction_heating.model": "effectiveness"}   # a fixed inlet state
    if n is not None:
        changes["cylinder.polytropic_exponent"] = n
    case = case.replace(changes)
    inputs = build.cycle_inputs(case)
    return replace(inputs, ideal_valves=True,
                   solver=SolverOptions(periodic_tolerance=1e-7, relative_tolerance=1e-8,
                                        max_step_deg=0.5, max_cycles=40))


def _closed_form(inputs, n):
    kin, r = inputs.kinematics, inputs.gas.rating
    ratio = r.discharge_pressure_pa / r.suction_pressure_pa
    c = kin.clearance_ratio
    eta_v = 1 - c * (ratio ** (1 / n) - 1)
    work = n / (n - 1) * r.suction_pressure_pa * kin.swept_volume_m3 * eta_v * (
        ratio ** ((n - 1) / n) - 1)
    return eta_v, work


@pytest.mark.parametrize(("gas_kind", "n"), [("polytropic", 1.1), ("polytropic", 1.05),
                                             ("ideal", None)])
def test_ideal_valves_match_closed_form(default_case, gas_kind, n):
    inputs = _ideal(default_case, gas_kind, n)
    if n is None:
        n = inputs.gas.params[12]  # ideal gas, adiabatic: n = kappa
    result = simulate(inputs)
    eta_v, work = _closed_form(inputs, n)
    r = inputs.gas.rating
    # volumetric efficiency relative to the cylinder-inlet density (no heating in the cylinder)
    rho_in = r.suction_pressure_pa / (inputs.gas.gas_constant * r.inlet_temperature_k)
    if gas_kind == "ideal":
        rho_in = inputs.gas.inlet_state()[0]
    m_cycle = result.figures["mass_flow_kg_s"] / inputs.speed_hz
    eta_sim = m_cycle / (rho_in * inputs.kinematics.swept_volume_m3)
    w_sim = result.figures["indicated_power_w"] / inputs.speed_hz
    # measured 8.5e-13..1.0e-12 (eta_v) and 1.3e-12..1.6e-12 (work): the integrator at rtol
    # 1e-8 on a smooth polytropic cycle; bound 1e-11 (the acceptance was 0.1 %)
    assert eta_sim == pytest.approx(eta_v, rel=1e-11)
    assert w_sim == pytest.approx(work, rel=1e-11)


def test_real_gas_isentropic_compression_reaches_coolprop_enthalpy(default_case):
    """Adiabatic, lossless, leak-free real-gas compression to discharge pressure gives the
    CoolProp isentropic enthalpy h(p_d, s(p_s, T_in)) within 0.1 % (issue 2)."""
    from CoolProp import CoolProp as CP

    inputs = _ideal(default_case, "real")
    result = simulate(inputs)
    h_sim = result.counters["discharge_back_enthalpy_j_kg"]  # mean discharged enthalpy
    r = inputs.gas.rating
    fluid = default_case.operating_point.refrigerant
    s_in = CP.PropsSI("S", "P", r.suction_pressure_pa, "T", r.inlet_temperature_k, fluid)
    h_ref = CP.PropsSI("H", "P", r.discharge_pressure_pa, "S", s_in, fluid)
    h_in = r.inlet_enthalpy_j_kg
    # measured 1.8e-6 (enthalpy) and 1.1e-5 (enthalpy rise, what the work depends on): the
    # bilinear property table; bounds 2e-5 and 1e-4
    assert h_sim == pytest.approx(h_ref, rel=2e-5)
    assert (h_sim - h_in) == pytest.approx(h_ref - h_in, rel=1e-4)


def test_r600a_saturation_pressures(default_inputs):
    """R600a at -23.3 C and 54.4 C: 62.9 kPa and 762 kPa (CoolProp HEOS; ASHRAE
    Handbook - Fundamentals (2017) ch. 30 tables give 62.9 kPa and 761.6 kPa)."""
    r = default_inputs.gas.rating
    assert r.suction_pressure_pa == pytest.approx(62.9e3, rel=2e-3)  # table rounding
    assert r.discharge_pressure_pa == pytest.approx(762e3, rel=2e-3)


def test_real_gas_table_matches_coolprop(default_inputs):
    """The bilinear (ln rho, u) table reproduces CoolProp's p and T within 2e-4 over the
    states of a cycle (a bound that keeps the 0.1 % checks above meaningful)."""
    from CoolProp import CoolProp as CP

    gas = default_inputs.gas
    st = CP.AbstractState("HEOS", gas.fluid)
    rng = np.random.default_rng(0)
    checked = 0
    for p, t in zip(rng.uniform(4e4, 1.2e6, 60), rng.uniform(300, 440, 60), strict=True):
        st.update(CP.PQ_INPUTS, p, 1.0)
        if t < st.T() + 5.0:  # superheated vapour only: the cylinder never holds liquid
            continue
        st.update(CP.PT_INPUTS, p, t)
        checked += 1
        pp, tt = gas.pressure_temperature(st.rhomass(), st.umass())
        assert pp == pytest.approx(p, rel=2e-4)
        assert tt == pytest.approx(t, rel=2e-4)
    assert checked > 20


def test_mass_and_energy_balance_of_default_cycle(default_result):
    """Over the converged cycle, from the kernel's own quadratures: mass in = mass out to
    1.7e-6 (the cylinder mass drifts within the periodic tolerance between revolutions; bound
    2e-5); energy to 1.3e-14 (bound 1e-13: round-off, as this balance closes by construction
    of the kernel's equations, so it cannot see a wrong energy term: the independent checks
    are in test_cycle_physics.py)."""
    f = default_result.figures
    assert f["mass_balance_error"] < 2e-5
    assert f["energy_balance_error"] < 1e-13
    # the indicated work against the trapezoid of the p-V samples (0.25 deg grid): measured
    # 4.1e-6, bound 4e-5
    assert f["indicated_work_quadrature_error"] < 4e-5


def test_eer_converges_with_integrator_tolerance(default_inputs):
    """Self-convergence: EER at relative_tolerance 1e-6 and 1e-8 agree within 1e-4 relative
    (the periodic tolerance), so the default tolerance does not bias the design figures."""
    results = []
    for rtol in (1e-6, 1e-8):
        solver = replace(default_inputs.solver, relative_tolerance=rtol, periodic_tolerance=1e-6,
                         max_cycles=200)
        results.append(simulate(replace(default_inputs, solver=solver)).eer_btu_per_wh)
    assert results[0] == pytest.approx(results[1], rel=1e-4)
