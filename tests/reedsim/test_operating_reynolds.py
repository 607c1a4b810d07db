"""``[<valve>.flow] reynolds_number = "operating"`` (issue 11 item 3): the rating-point
estimate of the port Reynolds number, how the flow settings use it, and the laminar warning.

References: the ideal clearance volumetric efficiency ``eta_v = 1 - c ((p_d/p_s)^(1/k) - 1)``
(isentropic re-expansion; e.g. Stoecker & Jones, *Refrigeration and Air Conditioning*, 2nd
ed., 1982, sec. 13-3, written here with the real-gas density ratio ``rho_2 / rho_1``), the
crank-slider displacement ``s = r (1 - cos theta)`` for an infinitely long rod, and
``Re = U d / nu = 4 mdot / (pi d mu)`` (docs/interfaces.md).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from reedsim.case import CaseError, default_case_text, from_text
from reedsim.case import settings as cs
from reedsim.case.operating import operating_flow
from reedsim.pipeline.detail import laminar_reynolds


@pytest.fixture(scope="module")
def case():
    return from_text(default_case_text())


def _states(case):
    from CoolProp import CoolProp as CP

    op = case.operating_point
    st = CP.AbstractState("HEOS", op.refrigerant)
    st.update(CP.QT_INPUTS, 1.0, op.evaporating_temperature_k)
    ps = st.p()
    st.update(CP.QT_INPUTS, 1.0, op.condensing_temperature_k)
    pd = st.p()
    st.update(CP.PT_INPUTS, ps, cs.inlet_temperature_k(case))
    rho1, s1, mu1 = st.rhomass(), st.smass(), st.viscosity()
    st.update(CP.PSmass_INPUTS, pd, s1)
    return rho1, st.rhomass(), mu1, st.viscosity()


def test_mass_per_revolution_is_the_ideal_clearance_volumetric_efficiency(case):
    """m = rho_1 V_s (1 - c (rho_2/rho_1 - 1)) on both sides (the same gas passes both
    valves); rtol 1e-9: the same CoolProp states, summed in another order."""
    comp, f = case.compressor, case.operating_point.speed_hz
    rho1, rho2, _, _ = _states(case)
    vs = math.pi * comp.bore_m**2 / 4 * comp.stroke_m
    c = comp.clearance_volume_m3 / vs
    mass = rho1 * vs * (1.0 - c * (rho2 / rho1 - 1.0))
    for valve in cs.VALVE_NAMES:
        o = operating_flow(case, valve)
        assert o.mass_flow_kg_s * o.open_fraction / f == pytest.approx(mass, rel=1e-9)


def test_reynolds_number_is_four_mdot_over_pi_d_mu(case):
    """Re = 4 mdot / (pi d mu) with mu of the valve's upstream state (CoolProp at the
    inlet state, and at p_d on the inlet isentrope); rtol 1e-12: the same formula."""
    _, _, mu1, mu2 = _states(case)
    for valve, mu in (("suction", mu1), ("discharge", mu2)):
        o = operating_flow(case, valve)
        d = getattr(case, f"{valve}_valve").port.diameter_m
        assert o.viscosity_pa_s == pytest.approx(mu, rel=1e-12)
        assert o.reynolds_number == pytest.approx(4 * o.mass_flow_kg_s / (math.pi * d * mu),
                                                  rel=1e-12)
        assert o.port_velocity_m_s * d * o.density_kg_m3 / mu == pytest.approx(
            o.reynolds_number, rel=1e-12)


def test_open_intervals_for_a_long_rod_follow_the_cosine_law(case):
    """Rod 1e5 strokes long: s = r (1 - cos theta); the suction valve opens where the
    clearance gas has re-expanded to V_c rho_2/rho_1, the discharge valve where the charge is
    compressed to V_max rho_1/rho_2. Tolerance 1e-6 of a revolution: the rod's residual
    term l (1 - sqrt(1 - lam^2 sin^2)) ~ r lam sin^2 / 2 (lam = 5e-6) moves the angles by
    about 4e-7 of a revolution (3.5e-5 with a rod 1000 strokes long, measured)."""
    long_rod = case.replace({"compressor.connecting_rod_m": 1e5 * case.compressor.stroke_m})
    comp = long_rod.compressor
    rho1, rho2, _, _ = _states(long_rod)
    vs = math.pi * comp.bore_m**2 / 4 * comp.stroke_m
    vc = comp.clearance_volume_m3

    def theta(volume):
        return math.acos(1.0 - 2.0 * (volume - vc) / vs)

    suction = (math.pi - theta(vc * rho2 / rho1)) / (2 * math.pi)
    discharge = theta((vc + vs) * rho1 / rho2) / (2 * math.pi)
    assert operating_flow(long_rod, "suction").open_fraction == pytest.approx(suction, abs=1e-6)
    assert operating_flow(long_rod, "discharge").open_fraction == pytest.approx(discharge,
                                                                                abs=1e-6)


def test_default_case_is_turbulent_on_both_valves(case):
    """Issue 11 quotes suction Re about 2e4-6e4 and discharge 1.5e5-4e5 for the default
    compressor (peak values; this is the mean while open): the estimate must be of that
    order (a factor 1.5 below the quoted ranges at most) and the discharge higher."""
    re_s = operating_flow(case, "suction").reynolds_number
    re_d = operating_flow(case, "discharge").reynolds_number
    assert 2e4 / 1.5 < re_s < 6e4
    assert 1.5e5 / 1.5 < re_d < 4e5
    assert re_d > re_s


def test_flow_settings_take_the_operating_number_for_viscous_backends(case):
    width = 9e-3
    ns = cs.flow_settings(case, "suction", reed_width_m=width, backend="navier_stokes")
    assert ns.reynolds_number == cs.LAMINAR_REYNOLDS_CAP["navier_stokes"]["axisymmetric"]
    assert ns.reynolds_number == 500.0
    planar = cs.flow_settings(case, "suction", reed_width_m=width, backend="navier_stokes",
                              section="planar")
    assert planar.reynolds_number == 500.0
    assert ns.reynolds_number_source == "operating, capped"
    assert ns.operating_reynolds_number == pytest.approx(
        operating_flow(case, "suction").reynolds_number, rel=1e-12)
    of = cs.flow_settings(case, "suction", reed_width_m=width, backend="openfoam")
    assert of.reynolds_number == pytest.approx(ns.operating_reynolds_number, rel=1e-12)
    pot = cs.flow_settings(case, "suction", reed_width_m=width, backend="potential")
    assert pot.reynolds_number is None  # an inviscid table does not depend on the point
    # the operating point moves the estimate but not the capped laminar key
    faster = case.replace({"operating_point.speed_hz": 60.0})
    ns2 = cs.flow_settings(faster, "suction", reed_width_m=width, backend="navier_stokes")
    assert ns2.key_parts() == ns.key_parts()
    assert ns2.operating_reynolds_number == pytest.approx(1.2 * ns.operating_reynolds_number,
                                                          rel=1e-9)  # mdot ~ speed


def test_a_number_overrides_the_operating_estimate(case):
    c = case.replace({"suction_valve.flow.reynolds_number": 300.0})
    s = cs.flow_settings(c, "suction", reed_width_m=9e-3, backend="navier_stokes")
    assert (s.reynolds_number, s.reynolds_number_source) == (300.0, "case")
    assert s.operating_reynolds_number is None
    assert laminar_reynolds("suction", s) == []


@pytest.mark.parametrize("value", ["turbulent", -5.0, 0.0, True])
def test_bad_reynolds_number_names_the_key(case, value):
    with pytest.raises(CaseError, match=r"suction_valve\.flow\.reynolds_number.*operating"):
        case.replace({"suction_valve.flow.reynolds_number": value})


def test_laminar_backend_warns_above_2000(case):
    capped = cs.flow_settings(case, "suction", reed_width_m=9e-3, backend="navier_stokes")
    (message,) = laminar_reynolds("suction", capped)
    assert "laminar" in message and "suction_valve.flow" in message and "Re 500" in message
    asked = SimpleNamespace(backend="navier_stokes", reynolds_number=2500.0,
                            reynolds_number_source="case", operating_reynolds_number=None)
    (message,) = laminar_reynolds("discharge", asked)
    assert "2.5e+03" in message and "not the physics" in message
    below = SimpleNamespace(backend="navier_stokes", reynolds_number=2000.0,
                            reynolds_number_source="case", operating_reynolds_number=None)
    assert laminar_reynolds("discharge", below) == []
    turbulent = cs.flow_settings(case, "suction", reed_width_m=9e-3, backend="openfoam")
    assert laminar_reynolds("suction", turbulent) == []


def test_viscous_backend_lists_agree_with_the_registry():
    from cfd.navier_stokes import REYNOLDS_RANGE
    from cfd.registry import BACKENDS, get_backend

    get_backend("potential")  # loads the built-in backends
    assert {n for n, b in BACKENDS.items() if b.viscous} == set(cs.VISCOUS_BACKENDS) & set(
        BACKENDS)
    for cap in cs.LAMINAR_REYNOLDS_CAP["navier_stokes"].values():
        assert REYNOLDS_RANGE[0] <= cap <= REYNOLDS_RANGE[1]


@pytest.mark.slow
def test_capped_operating_number_converges_at_the_smallest_discharge_lift():
    """The axisymmetric cap (Re 500) is where the laminar backend converges at every lift
    from h/Rp 0.05 of both default valves (docs/cfd.md "Operating Reynolds number"). Checks
    the smallest default discharge lift (1 mm stop / 9, h/Rp 0.049; with the far-field
    grad-div coefficient 1 it stalls near Re 390, the solver's retry with 3 converges)
    converges at the cap on the default mesh, with Cd_port between 0 and 0.2 and Cf near the
    port area (0.85-1.1: NS physics is checked in tests/cfd)."""
    from cfd.navier_stokes import solve_section
    from geometry.sections import flow_section

    sec = flow_section("axisymmetric", lift_m=1e-3 / 9, port_diameter_m=4.5e-3,
                       reed_width_m=6.5e-3, seat_land_width_m=5e-4)
    res = solve_section(sec, reynolds_number=cs.LAMINAR_REYNOLDS_CAP["navier_stokes"][
        "axisymmetric"], retry_factor=1.0)
    assert 0.0 < res.cd_port < 0.2
    assert 0.85 < res.cf < 1.1
