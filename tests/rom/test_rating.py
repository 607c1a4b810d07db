"""Rating conventions, the electrical-power loss model and the shell heat balance (rom/rating.py).

References: the saturated-liquid enthalpy is checked against CoolProp's high-level
``PropsSI(T, Q=0)`` call (a different code path from the low-level AbstractState flash the
model uses); the convention ratio, the power model and the balance are exact identities of
the model's own equations (docs/calibration.md), so their tolerances are round-off.
"""

from __future__ import annotations

import math

import pytest

from reedsim.case import load
from reedsim.pipeline import build
from rom.cycle import simulate
from rom.errors import ModelError
from rom.properties import gas_model, rating_properties, with_inlet_temperature
from rom.rating import rating_convention

TE, TC = 249.85, 327.55   # the default case's ASHRAE LBP point


def test_saturated_liquid_is_evaluated_on_the_saturation_line():
    """CECOMAF: liquid at the condensing temperature (failed before: CoolProp's (T, p) flash
    is undefined on the saturation line)."""
    from CoolProp.CoolProp import PropsSI

    for tl in (None, TC):
        r = rating_properties("R600a", evaporating_temperature_k=TE,
                              condensing_temperature_k=TC, suction_temperature_k=305.15,
                              liquid_temperature_k=tl, inlet_temperature_k=320.0)
        h_ref = PropsSI("H", "T", TC, "Q", 0, "R600a")
        # same equation of state, different solver path: agree to ~1e-9 relative
        assert r.liquid_enthalpy_j_kg == pytest.approx(h_ref, rel=1e-8)
        assert r.liquid_saturated == 1.0
        assert r.liquid_temperature_k == pytest.approx(TC, abs=1e-6)


def test_a_liquid_above_the_condensing_temperature_is_refused():
    with pytest.raises(ModelError, match="above the bubble temperature"):
        rating_properties("R600a", evaporating_temperature_k=TE, condensing_temperature_k=TC,
                          suction_temperature_k=305.15, liquid_temperature_k=TC + 2.0,
                          inlet_temperature_k=320.0)


def test_named_conventions():
    c = rating_convention("cecomaf")
    assert (c.suction_temperature_k, c.liquid_saturated) == (305.15, True)
    a = rating_convention("ashrae_lbp")
    assert (a.suction_temperature_k, a.liquid_temperature_k) == (305.35, 305.35)
    with pytest.raises(ModelError, match="expected one of"):
        rating_convention("iso_917")


def test_cecomaf_and_ashrae_differ_by_the_enthalpy_ratio_of_the_liquid_states():
    """Same compressor state (suction gas 32.2 C, same cylinder inlet): the liquid states
    change the rated capacity by (h1 - h_sat liquid) / (h1 - h_32.2 C liquid) and nothing
    else (mass flow and power identical)."""
    ashrae = load(None)  # convention = "ashrae_lbp"
    sat = ashrae.replace({"rating.convention": "custom",
                          "operating_point.liquid_temperature_k": None})
    ra, rs = (simulate(build.cycle_inputs(c)) for c in (ashrae, sat))
    assert ra.summary()["rating"]["convention"] == "ashrae_lbp"
    assert rs.summary()["rating"]["liquid_saturated"] is True
    ga, gs = ra.inputs.gas.rating, rs.inputs.gas.rating
    assert gs.suction_enthalpy_j_kg == ga.suction_enthalpy_j_kg
    ratio = ((gs.suction_enthalpy_j_kg - gs.liquid_enthalpy_j_kg)
             / (ga.suction_enthalpy_j_kg - ga.liquid_enthalpy_j_kg))
    assert ratio < 1.0  # a saturated liquid gives less refrigerating effect
    for q in ("mass_flow_kg_s", "electrical_power_w"):
        assert rs.figures[q] == pytest.approx(ra.figures[q], rel=1e-12)
    assert rs.figures["cooling_capacity_w"] / ra.figures["cooling_capacity_w"] == (
        pytest.approx(ratio, rel=1e-12))


def test_a_named_convention_rejects_contradicting_temperatures():
    from reedsim.case import CaseError
    from reedsim.case.settings import gas_settings

    case = load(None).replace({"rating.convention": "cecomaf"})
    with pytest.raises(CaseError, match="operating_point.suction_temperature_k"):
        gas_settings(case)


def test_inlet_temperature_update_matches_a_fresh_gas_model():
    kw = dict(evaporating_temperature_k=TE, condensing_temperature_k=TC,
              suction_temperature_k=305.35, liquid_temperature_k=305.35)
    g = gas_model("real", "R600a", inlet_temperature_k=327.675, **kw)
    moved = with_inlet_temperature(g, 335.0)
    ref = rating_properties("R600a", inlet_temperature_k=335.0, **kw)
    for k in ("inlet_density_kg_m3", "inlet_internal_energy_j_kg", "inlet_cp_j_kg_k"):
        assert getattr(moved.rating, k) == pytest.approx(getattr(ref, k), rel=1e-12)
    assert moved.tables is g.tables


def test_electrical_power_model():
    """P_el = (P_ind / eta_mech + (T_c + c_v omega) omega) / eta_motor + P_0, exactly."""
    case = load(None).replace({"compressor.friction_torque_n_m": 0.03,
                               "compressor.viscous_friction_n_m_s": 1e-4,
                               "compressor.motor_constant_loss_w": 5.0})
    r = simulate(build.cycle_inputs(case))
    f, omega = r.figures, 2 * math.pi * 50.0
    shaft = f["indicated_power_w"] / 0.88 + (0.03 + 1e-4 * omega) * omega
    assert f["shaft_power_w"] == pytest.approx(shaft, rel=1e-12)
    assert f["electrical_power_w"] == pytest.approx(shaft / 0.82 + 5.0, rel=1e-12)


def test_shell_balance_closes():
    """At the converged inlet temperature, mdot cp (T_in - T_suc) equals the heat taken up
    (within the balance's tolerance of 0.005 K on T_in)."""
    case = load(None).replace({"suction_heating.model": "shell_balance",
                               "suction_heating.loss_fraction": 0.4,
                               "suction_heating.conductance_w_k": 0.2,
                               "suction_heating.shell_temperature_k": 350.0})
    r = simulate(build.cycle_inputs(case))
    f, g = r.figures, r.inputs.gas.rating
    heat = 0.4 * (f["electrical_power_w"] - f["indicated_power_w"]) + 0.2 * (350.0 - 305.35)
    mdot = f["mass_flow_kg_s"] + f["piston_leakage_kg_s"]
    t_in = 305.35 + heat / (mdot * g.inlet_cp_j_kg_k)
    assert f["cylinder_inlet_temperature_k"] == pytest.approx(t_in, abs=0.01)
    assert r.summary()["rating"]["suction_heating"] == "shell_balance"


def test_default_case_heats_its_suction_gas_by_the_shell_balance(default_balance_inputs,
                                                                 default_balance_result,
                                                                 default_result):
    """The default case runs the shell heat balance (issue 14) with the Secop XV72KX fit
    (loss fraction 0.2, 0.205 W/K, shell 340 K; its closure is checked in
    tests/reedsim/test_calibrate.py): the gas reaches the cylinder 17.2 K above the rating
    suction temperature (the default case's comment: measured inlets are 15-30 K above), and
    the cycle frozen at that inlet state (the fixture the other cycle tests use) gives the
    same EER to the periodic tolerance 1e-4."""
    bal = default_balance_inputs.shell_balance
    assert (bal.loss_fraction, bal.conductance_w_k, bal.shell_temperature_k) == \
        (0.2, 0.205, 340.0)
    r = default_balance_result
    p = r.performance
    t_suc = default_balance_inputs.gas.rating.suction_temperature_k
    assert 15.0 < p.cylinder_inlet_temperature_k - t_suc < 30.0
    assert default_result.eer_btu_per_wh == pytest.approx(r.eer_btu_per_wh, rel=1e-4)
    # the documented catalogue band of household LBP compressors (docs/rom.md): COP 1.5-1.9
    assert 1.5 < p.cop < 1.9


def test_a_compressor_that_does_not_pump_holds_the_balance_and_ends_periodic():
    """A 2 m suction reed never lets gas in (the not-pumping case of issue 17): the balance
    has no solution (its target, T_suc + Q / (mdot cp), is 1805 K after the first revolution
    and grows without bound), so the inlet is held at the balance's first guess (the
    effectiveness value, 305.35 + 0.5 (340 - 305.35) K) and the cycle ends periodic, for
    reedsim.pipeline.status to call not pumping, as it calls the fixed-effectiveness cycle.
    Before, the inlet ran to the 540 K cap and the run ended in the balance's
    ConvergenceError (exit 2, not 3)."""
    from reedsim.pipeline.status import cycle_status

    case = load(None).replace({"suction_valve.reed.free_length_m": 2.0})
    r = simulate(build.cycle_inputs(case))
    assert r.inputs.shell_balance is not None
    assert r.performance.cylinder_inlet_temperature_k == pytest.approx(
        305.35 + 0.5 * (340.0 - 305.35), abs=1e-9)
    assert r.performance.volumetric_efficiency < 1e-3
    assert cycle_status(r.summary()).status == "not_pumping"
    fixed = simulate(build.cycle_inputs(case.replace({"suction_heating.model": "effectiveness"})))
    assert cycle_status(fixed.summary()).status == "not_pumping"


def test_a_balance_beyond_its_temperature_cap_says_so():
    """A conductance of 50 W/K heats the default's 3.4e-4 kg/s of gas by some 3000 K: the
    iteration stops at its cap (shell + 200 K) and the error names the cap and the keys."""
    from rom.errors import ConvergenceError

    case = load(None).replace({"suction_heating.conductance_w_k": 50.0,
                               "solver.max_cycles": 12})
    with pytest.raises(ConvergenceError, match=r"above 540\.0 K .*conductance_w_k"):
        simulate(build.cycle_inputs(case))


def test_inlet_fields_are_what_the_inlet_temperature_moves():
    """rom.properties.INLET_FIELDS (what a stored shell-balance cycle may differ in from its
    inputs, reedsim.pipeline.codecs) names exactly the fields with_inlet_temperature
    re-evaluates: the cylinder-inlet temperature and the CoolProp values at it."""
    from CoolProp import CoolProp as CP

    from rom.properties import INLET_FIELDS, _inlet_values

    st = CP.AbstractState("HEOS", "R600a")
    st.update(CP.QT_INPUTS, 1.0, TE)
    values = _inlet_values(st, CP, st.p(), 320.0)
    assert set(INLET_FIELDS) == {"inlet_temperature_k", *values}
