"""First-law and mass balances that can fail (issue 12, item 2).

The kernel's own ``energy_balance_error`` adds up the same integrator steps that produced the
state, so it closes whatever the equations are. Here the balance is recomputed outside the
kernel (tests/rom/balances.py): stream enthalpies from CoolProp at the sampled upstream
states, wall heat and leakage from their formulas at the sampled states, the integrands
resampled and integrated by Simpson's rule, against Delta U and Delta m from the end states.
Reference: the first law for an open control volume (e.g. Moran & Shapiro, *Fundamentals of
Engineering Thermodynamics*, eq. 4.15), as written in docs/rom.md "Equations".
"""

from dataclasses import replace

import pytest

from reedsim import build
from rom.cycle import simulate
from rom.rig import RigInputs, SlottedDisc, simulate_rig
from tests.rom.balances import RIG_STREAMS, STREAMS, cylinder_balance, rig_balance

#: Solver settings of the sensitive checks: the default rtol (1e-6) leaves the kernel's state
#: 1e-4 of the throughput off its exact solution, which hides a 2 % error in the smallest
#: stream (the suction backflow, 3 % of the work); at 1e-8 and 0.0625 deg samples the
#: recomputed balance closes to 4e-5 (measured).
TIGHT = dict(relative_tolerance=1e-8, periodic_tolerance=1e-6, output_points=5760,
             max_cycles=200)
#: energy: measured residual 4.3e-5 of the work at TIGHT; a 2 % error in the smallest stream
#: moves it by 6.0e-4
ENERGY_TOL = 2e-4
#: mass: measured 3.2e-6 of the mass per revolution; a 2 % error in the smallest stream
#: (suction backflow) moves it by 1.2e-4
MASS_TOL = 3e-5


@pytest.fixture(scope="module")
def tight_result(default_inputs):
    return simulate(replace(default_inputs, solver=replace(default_inputs.solver, **TIGHT)))


def test_first_law_closes_on_the_default_case_at_default_settings(default_result):
    """The issue's acceptance: within 1e-3 of the indicated work with the default solver
    (measured 5.9e-4: the default rtol 1e-6 and the 0.25 deg samples; 1e-3 is the bound the
    issue sets, 1.7 x the measured value). Mass within 2e-4 (measured 1.2e-4)."""
    b = cylinder_balance(default_result)
    assert abs(b["energy_residual"]) < 1e-3
    assert abs(b["mass_residual"]) < 2e-4


def test_first_law_and_mass_close_tightly(tight_result):
    b = cylinder_balance(tight_result)
    assert abs(b["energy_residual"]) < ENERGY_TOL
    assert abs(b["mass_residual"]) < MASS_TOL
    # the recomputed work is the kernel's (quadrature of the same p-V samples): 1e-6
    # (measured 1e-8)
    w_kernel = tight_result.figures["indicated_power_w"] / tight_result.inputs.speed_hz
    assert b["work_j"] == pytest.approx(w_kernel, rel=1e-6)


@pytest.mark.parametrize("stream", STREAMS)
def test_a_two_percent_stream_enthalpy_error_breaks_the_first_law(tight_result, stream):
    """Each stream's enthalpy 2 % off in the recomputation: the balance fails (every stream
    moves the residual by >= 6e-4, 3 x the tolerance)."""
    b = cylinder_balance(tight_result, factors={stream: 1.02})
    assert abs(b["energy_residual"]) > ENERGY_TOL, stream


@pytest.mark.parametrize("stream", ("suction_in", "suction_back", "discharge_out",
                                    "discharge_back", "leak"))
def test_a_two_percent_stream_mass_error_breaks_the_mass_balance(tight_result, stream):
    """Each stream's mass flow 2 % off: the mass balance fails (smallest shift 1.2e-4)."""
    b = cylinder_balance(tight_result, mass_factors={stream: 1.02})
    assert abs(b["mass_residual"]) > MASS_TOL, stream


def test_a_model_with_a_wrong_inflow_enthalpy_fails_the_balance(default_inputs):
    """The model itself perturbed: the kernel's suction-gas enthalpy (the rating's inlet
    enthalpy, which the kernel reads) 2 % high while CoolProp's is unchanged. The kernel's
    own balance still closes (it integrates what it is given); the recomputed one fails."""
    gas = default_inputs.gas
    wrong = replace(gas, rating=replace(gas.rating,
                                        inlet_enthalpy_j_kg=1.02 * gas.rating.inlet_enthalpy_j_kg))
    inputs = replace(default_inputs, gas=wrong,
                     solver=replace(default_inputs.solver, **TIGHT))
    result = simulate(inputs)
    assert result.figures["energy_balance_error"] < 1e-6  # blind to the error
    b = cylinder_balance(result)
    assert abs(b["energy_residual"]) > 100 * ENERGY_TOL  # measured 0.095


# ---------------------------------------------------------------------------------------
# the rig manifold

DISC = SlottedDisc(4, 8.0, 0.010, 0.05, 0.006)
#: measured 1.8e-6 (rtol 1e-7, 20 kHz samples) of the mass / energy brought in
RIG_TOL = 2e-5


@pytest.fixture(scope="module")
def rig_result(default_case):
    valve = build.valve_from_case(default_case, "suction")
    return simulate_rig(RigInputs(valve, 10e3, DISC, 20e-6, duration_s=0.25))


def test_rig_manifold_balances_close(rig_result):
    b = rig_balance(rig_result)
    assert abs(b["mass_residual"]) < RIG_TOL
    assert abs(b["energy_residual"]) < RIG_TOL


@pytest.mark.parametrize("stream", RIG_STREAMS)
def test_rig_balance_fails_for_a_two_percent_stream_error(rig_result, stream):
    """In this run the manifold stays between room and supply pressure, so the two back
    streams are identically zero (and a 2 % error in them is no error); the two that flow
    move the residuals by 2 % when perturbed."""
    base = rig_balance(rig_result)
    if base["mass"][stream] == 0.0:
        assert rig_balance(rig_result, factors={stream: 1.02})["energy_residual"] == \
            base["energy_residual"]
        return
    assert abs(rig_balance(rig_result, factors={stream: 1.02})["energy_residual"]) > 100 * RIG_TOL
    assert abs(rig_balance(rig_result, mass_factors={stream: 1.02})["mass_residual"]) > \
        100 * RIG_TOL
