"""The default case's suction reed (gmsh tongue): symmetry of the modes, port referral
(INTERFACES.md, mode table), flexibility sums, stress fields, pickling."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from tests.fem.conftest import STEEL


@pytest.fixture(scope="module")
def many_modes(suction_reed_mesh):
    from fem import solve_modes

    return solve_modes(suction_reed_mesh, n_modes=30, element="argyris", **STEEL)


def test_symmetric_reed_has_symmetric_or_antisymmetric_modes(suction_reed_mesh):
    """The tongue is symmetric about its axis: every mode is symmetric or antisymmetric. The
    gmsh mesh is mirror-symmetric to round-off, so the minor part is below 1e-4 of the mode
    (observed < 1e-6)."""
    import fem.classify as classify
    from fem import solve_modes

    seen = {}
    original = classify.classify

    def spy(x, values, mirrored, weights):
        seen["parts"] = classify.symmetry_parts(values, mirrored, weights)
        return original(x, values, mirrored, weights)

    mp = pytest.MonkeyPatch()
    mp.setattr("fem.solver.classify", spy)
    try:
        model = solve_modes(suction_reed_mesh, n_modes=6, element="argyris", **STEEL)
    finally:
        mp.undo()
    sym, anti = seen["parts"]
    assert np.all(np.minimum(sym, anti) < 1e-4 * np.hypot(sym, anti))
    assert [m.mode_type for m in model.modes] == ["bending", "torsion"] * 3


def test_mode_table_follows_interfaces(suction_reed_mesh, suction_reed_model):
    model = suction_reed_model
    m1 = model.modes[0]
    assert all(m.phi_port >= 0 for m in model.modes)
    assert m1.modal_mass_kg == pytest.approx(1 / m1.phi_port**2, rel=1e-15)
    assert m1.modal_stiffness_n_per_m == pytest.approx(
        (2 * np.pi * m1.frequency_hz) ** 2 * m1.modal_mass_kg, rel=1e-15)
    # eta_1 = port mean / centre value of mode 1: about 1 (INTERFACES), within 1 %
    assert m1.eta_port == pytest.approx(1.0, abs=0.01)
    for m in model.modes:
        if m.mode_type == "torsion":
            assert m.phi_port == 0.0 and m.modal_mass_kg is None and m.eta_port is None
            # antisymmetric over the (symmetric) port disk: zero up to the mesh's asymmetry
            # (the unstructured mesh is not mirror-symmetric; seen up to 3e-6 of mode 1)
            assert abs(m.gamma_port) < 1e-4 * model.modes[0].gamma_port
    # port area: that of the meshed (polygonal) disk, just below pi d^2 / 4
    assert model.port_area_m2 == pytest.approx(suction_reed_mesh.port_area_m2, rel=1e-12)
    assert 0.99 * np.pi * 0.0065**2 / 4 < model.port_area_m2 < np.pi * 0.0065**2 / 4
    assert model.port_modes(1) == (m1,)


def test_static_flexibility_is_the_sum_over_modes(many_modes):
    """1/k_point = sum phi_i^2 / omega_i^2 (modal expansion of the static Green's function):
    partial sums rise monotonically to it; 30 modes capture it within 0.1 %. The port-pressure
    lift per unit force, 1/k_port = sum phi_i gamma_i / (A omega_i^2), likewise."""
    m = many_modes
    omega2 = (2 * np.pi * m.frequencies_hz) ** 2
    phi = np.array([x.phi_port for x in m.modes])
    gamma = np.array([x.gamma_port for x in m.modes])
    point = np.cumsum(phi**2 / omega2) * m.static_stiffness_point_n_per_m
    assert np.all(np.diff(point) >= 0) and point[-1] <= 1 + 1e-9
    assert point[-1] == pytest.approx(1.0, abs=1e-3)
    port = np.cumsum(phi * gamma / omega2) * m.static_stiffness_port_n_per_m / m.port_area_m2
    assert port[-1] == pytest.approx(1.0, abs=1e-3)
    # INTERFACES: k_1 beside the point stiffness, k_1/eta_1 beside the port stiffness, within
    # a fraction of a percent for a port near the tip
    k1, eta1 = m.modes[0].modal_stiffness_n_per_m, m.modes[0].eta_port
    assert m.static_stiffness_point_n_per_m < k1 < 1.01 * m.static_stiffness_point_n_per_m
    assert k1 / eta1 == pytest.approx(m.static_stiffness_port_n_per_m, rel=1e-2)
    # only mode 1 drives the port above 1 % of the largest static contribution
    assert m.port_mode_indices() == (0,)


def test_static_stress_at_the_clamp_matches_beam_estimate(suction_reed_model):
    """Peak von Mises stress for 1 mm lift under port pressure: at the clamp, near the axis.
    Beam estimate sigma = 6 k x a / (b h^2), a = 15.5 mm (the load acts at the port): the plate
    clamp raises the centreline moment and the von Mises factor sqrt(1 - nu + nu^2) lowers it;
    within 5 %."""
    m = suction_reed_model
    peak = m.static_stress(1e-3)
    assert peak.location_m[0] == pytest.approx(0.0, abs=1e-4)
    assert abs(peak.location_m[1]) < 0.0045 / 2
    beam = 6 * m.static_stiffness_port_n_per_m * 1e-3 * 0.0155 / (0.009 * 0.15e-3**2)
    assert peak.von_mises_pa == pytest.approx(beam, rel=0.05)
    assert m.static_stress(-2e-3).von_mises_pa == pytest.approx(2 * peak.von_mises_pa, rel=1e-12)


def test_modal_stress_is_linear_and_close_to_static_for_mode_one(suction_reed_model):
    m = suction_reed_model
    phi1 = m.modes[0].phi_port
    q = np.zeros((3, 2))
    q[:, 0] = np.array([0.5, -1.0, 0.25]) * 1e-3 / phi1  # lifts 0.5, -1, 0.25 mm via mode 1
    peak = m.modal_stress(q, mode_indices=[0, 1])
    assert peak.time_index == 1
    single = m.modal_stress([1e-3 / phi1])
    assert peak.von_mises_pa == pytest.approx(single.von_mises_pa, rel=1e-12)
    # the static port shape is mode 1 plus 0.2 % of higher modes: stresses agree within 5 %
    assert single.von_mises_pa == pytest.approx(m.static_stress(1e-3).von_mises_pa, rel=0.05)


def test_strain_gauge_converts_to_lift(suction_reed_model):
    """A seat-side gauge along the axis at 5 mm: strain per unit modal coordinate of mode 1
    times q_1 equals the strain per lift times the lift phi_1 q_1 for a mode-1 deflection
    (to the mode-1 / static shape difference, 2 %)."""
    m = suction_reed_model
    per_mode, per_lift_port, _ = m.surface_strain((0.005, 0.0), 0.0)
    assert per_lift_port > 0  # the seat side is stretched when the reed lifts
    lift_from_gauge = per_mode[0] * 1.0 / per_lift_port  # q_1 = 1
    assert lift_from_gauge == pytest.approx(m.modes[0].phi_port, rel=0.02)


def test_model_pickles(suction_reed_model):
    m = suction_reed_model
    back = pickle.loads(pickle.dumps(m))
    assert back.modes == m.modes
    np.testing.assert_array_equal(back.fields.modal_curvature, m.fields.modal_curvature)
    assert back.surface_strain((0.005, 0.001), 0.3)[1] == pytest.approx(
        m.surface_strain((0.005, 0.001), 0.3)[1], rel=1e-14)


def test_morley_and_argyris_agree_on_the_reed(suction_reed_mesh, suction_reed_model):
    """Same mesh (1 mm / 0.5 mm): Morley's O(h^2) error (docs/fem.md) leaves it below Argyris
    (which converges from above), by less than 0.3 % on mode 1, 0.5 % on the static stiffness
    and 2 % on modes 1-6 (observed 0.17 %, 0.36 % and 1.4 %)."""
    from fem import solve_modes

    morley = solve_modes(suction_reed_mesh, n_modes=6, element="morley", **STEEL)
    ratio = morley.frequencies_hz / suction_reed_model.frequencies_hz
    assert np.all(ratio < 1) and np.all(ratio > 0.98) and ratio[0] > 0.997
    assert morley.static_stiffness_point_n_per_m == pytest.approx(
        suction_reed_model.static_stiffness_point_n_per_m, rel=5e-3)
