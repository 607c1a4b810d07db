"""One compressible steady RANS run (rhoSimpleFoam) of the default discharge valve against the
incompressible backend (issue 11 item 4, :mod:`cfd.openfoam_compressible`).

Reference: at a pressure ratio near 1 the compressible mass flow must be the isentropic
nozzle formula (the cycle's, ``docs/interfaces.md``) with the incompressible A_ef: the nozzle
formula carries the density change, and the coefficient itself changes by less than the
convergence criterion there (for a sharp orifice by ``epsilon / Y - 1`` = 0.45 % at jet Mach
0.15, ISO 5167-2:2003 expansibility over the isentropic nozzle's; measured for the reed:
0.014 %). The quick tests (bad input, the gas and its dictionary) run everywhere; the
validation run is marked ``openfoam`` (about 45 s of solver CPU for both runs).
"""

from __future__ import annotations

import math

import pytest

from cfd.errors import FlowError
from geometry.sections import flow_section
from tests.cfd.openfoam_support import require_openfoam

#: the default discharge valve (d 4.5 mm, reed 6.5 mm, land 0.5 mm) at its 1 mm stop
DISCHARGE = dict(port_diameter_m=4.5e-3, reed_width_m=6.5e-3, seat_land_width_m=5e-4)


def _section(**kw):
    return flow_section(kw.pop("kind", "axisymmetric"), lift_m=1e-3, **DISCHARGE,
                        **{"inlet": "plenum", **kw})


@pytest.fixture(scope="module")
def gas():
    from cfd.openfoam_compressible import coolprop_gas

    return coolprop_gas("R600a", 7.62e5, 397.7)


def test_gas_from_coolprop(gas):
    # R600a (isobutane): M = 58.12 g/mol, Tc = 407.81 K, pc = 3.629 MPa, omega = 0.184
    # (CoolProp's reference equation, Buecker & Wagner 2006); 1e-3: their rounding
    assert gas.molar_mass_kg_mol == pytest.approx(0.05812, rel=1e-3)
    assert gas.critical_temperature_k == pytest.approx(407.81, rel=1e-3)
    assert gas.critical_pressure_pa == pytest.approx(3.629e6, rel=1e-3)
    assert gas.acentric_factor == pytest.approx(0.184, rel=1e-2)
    assert 1.0 < gas.kappa < 1.2 and gas.cp_ideal_j_kg_k < gas.kappa * gas.cp_ideal_j_kg_k


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"pressure_ratio": 1.0}, "pressure_ratio"),
    ({"pressure_ratio": -0.1}, "pressure_ratio"),
    ({"pressure_ratio": 0.9, "equation_of_state": "vanDerWaals"}, "equation_of_state"),
])
def test_bad_options_name_the_field(gas, kwargs, field):
    from cfd.openfoam_compressible import solve_compressible

    with pytest.raises(FlowError, match=field):
        solve_compressible(_section(), gas, **kwargs)


def test_needs_an_axisymmetric_plenum_section(gas):
    from cfd.openfoam_compressible import solve_compressible

    for section in (_section(kind="planar"),
                    flow_section("axisymmetric", lift_m=1e-3, **DISCHARGE)):
        with pytest.raises(FlowError, match="axisymmetric plenum-fed"):
            solve_compressible(section, gas, pressure_ratio=0.9)


def test_thermo_dictionary_carries_the_gas(gas):
    from cfd.openfoam_compressible import _thermo

    text = _thermo(gas, "PengRobinsonGas")
    for value in (gas.critical_temperature_k, gas.critical_pressure_pa, gas.acentric_factor,
                  gas.viscosity_pa_s, gas.cp_ideal_j_kg_k):
        assert repr(value) in text
    assert f"Vc {gas.critical_molar_volume_m3_mol * 1e3!r}" in text  # m^3/kmol
    assert "PengRobinsonGas" in text and "heRhoThermo" in text
    assert "perfectGas" in _thermo(gas, "perfectGas")


@pytest.mark.slow
@pytest.mark.openfoam
def test_operating_ratio_mass_flow_is_the_nozzle_formula_with_the_incompressible_area(gas):
    """Discharge valve at its stop, the operating row's pressure ratio (jet Mach 0.146 for the
    default case's rating-point flow): mdot(rhoSimpleFoam) / nozzle(A_ef(simpleFoam)) = 1
    within 3e-3 (each run stops when its inlet flux is steady to 2e-3 over 200 iterations;
    measured 1.4e-4), A_fe within 1e-2 (reed-force criterion 5e-3 each; measured 1.7e-3)."""
    require_openfoam()
    from cfd.compressible import GasState, nozzle_mass_flow
    from cfd.openfoam import solve
    from cfd.openfoam_compressible import solve_compressible

    section = _section()
    ratio = 0.98836  # the default case's operating row (benchmarks/bench_cfd_compressible.py)
    dp = (1.0 - ratio) * gas.stagnation_pressure_pa
    reynolds = math.sqrt(2.0 * dp * gas.density_kg_m3) * 4.5e-3 / gas.viscosity_pa_s
    inc = solve(section, reynolds_number=reynolds, inlet="plenum", mesher="gmsh")  # same mesh
    res = solve_compressible(section, gas, pressure_ratio=ratio)
    info = res["info"]
    rho0 = info["stagnation_density_kg_m3"]
    # the solved Peng-Robinson gas vs CoolProp's reference equation: within 2 % (measured
    # +0.9 %); A_ef is measured against the solved gas
    assert rho0 == pytest.approx(gas.density_kg_m3, rel=2e-2)
    assert abs(info["mass_balance"]) < 2e-3  # the inlet-flux criterion
    nozzle = nozzle_mass_flow(inc.effective_flow_area,
                              GasState(1.0, gas.stagnation_pressure_pa, rho0, gas.kappa),
                              ratio * gas.stagnation_pressure_pa)
    assert res["mass_flow_kg_s"] / nozzle == pytest.approx(1.0, abs=3e-3)
    assert res["a_fe_m2"] / inc.effective_force_area == pytest.approx(1.0, abs=1e-2)
    assert info["solver_cpu_time_s"] > 0.0 and info["iterations"] < 2000
