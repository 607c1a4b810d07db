"""benchmarks/pdsim/recip_case.toml is PDSim's recip example (benchmarks/bench_pdsim.py): it
loads, and its dew-point temperatures give PDSim's pressures.

Reference: PDSim examples/recip_compressor.py (github.com/ibell/pdsim, commit 54d593b): inlet
R410A at T = 289.15 K, rho = 33.1 kg/m3; outlet pressure 2.5 x the inlet's.
"""

from pathlib import Path

import pytest

from reedsim import case as casemod

CASE = Path(__file__).resolve().parents[2] / "benchmarks" / "pdsim" / "recip_case.toml"


def test_the_pdsim_case_has_pdsims_pressures():
    import CoolProp.CoolProp as CP

    case = casemod.load(CASE)
    op = case.to_dict()["operating_point"]
    p_in = CP.PropsSI("P", "T", 289.15, "D", 33.1, "R410A")
    p_evap = CP.PropsSI("P", "T", op["evaporating_temperature_k"], "Q", 1, "R410A")
    p_cond = CP.PropsSI("P", "T", op["condensing_temperature_k"], "Q", 1, "R410A")
    # the temperatures are CoolProp's dew points of those pressures, printed to 17 digits:
    # measured 6.7e-16 and 5.6e-16 (round-off of the saturation solve): 15x that
    assert p_evap == pytest.approx(p_in, rel=1e-14)
    assert p_cond == pytest.approx(2.5 * p_in, rel=1e-14)
    assert op["speed_hz"] == pytest.approx(377 / (2 * 3.141592653589793), rel=1e-15)
