"""The registry of valve structure kinds (rom.structures): closed-form checks of the
builders and agreement with the case translation that reedsim uses today."""

import numpy as np
import pytest

from rom.errors import ModelError
from rom.structures import (
    BeamReed,
    StructureModes,
    get_structure,
    register_structure,
    structure_names,
)

# a steel reed (SI)
REED = BeamReed(free_length_m=0.02, width_m=0.006, thickness_m=2e-4, youngs_modulus_pa=2.1e11,
                density_kg_m3=7850.0, port_center_m=0.015, port_diameter_m=0.004,
                damping_ratio=0.02)


def test_builtin_kinds():
    assert {"beam", "plate", "identified"} <= set(structure_names())


def test_beam_builder_against_cantilever_theory():
    """omega_1 = 1.87510407^2 sqrt(EI / (rho A L^4)) and the point stiffness 3 E I / a^3
    (Blevins, Formulas for natural frequency and mode shape, Table 8-1; Roark, Table 8.1).
    Both are closed forms of the same inputs: agreement to rounding (1e-12)."""
    out = get_structure("beam")(**REED.__dict__)
    area, inertia = REED.width_m * REED.thickness_m, REED.width_m * REED.thickness_m**3 / 12
    omega = 1.87510407**2 * np.sqrt(REED.youngs_modulus_pa * inertia
                                    / (REED.density_kg_m3 * area * REED.free_length_m**4))
    assert isinstance(out, StructureModes) and len(out.modes) == 1
    assert out.modes[0].omega_rad_s == pytest.approx(omega, rel=1e-12)
    assert out.static_stiffness_n_per_m == pytest.approx(
        3 * REED.youngs_modulus_pa * inertia / REED.port_center_m**3, rel=1e-12)
    assert out.modes[0].damping_ratio == REED.damping_ratio


def test_identified_builder_is_the_measured_oscillator():
    """phi_port = 1 / sqrt(m) and k = omega^2 m by definition of the port-referred record;
    with the beam, the port-mean factor eta = gamma / (A_port phi) is that of the beam mode
    (within 0.2 % of 1 for a reed over its port, docs/rom.md)."""
    f, m = 400.0, 2e-4
    bare = get_structure("identified")(natural_frequency_hz=f, modal_mass_kg=m,
                                       port_diameter_m=REED.port_diameter_m, damping_ratio=0.03)
    mode = bare.modes[0]
    assert mode.phi_port == pytest.approx(1 / np.sqrt(m), rel=1e-14)
    assert bare.static_stiffness_n_per_m == pytest.approx((2 * np.pi * f) ** 2 * m, rel=1e-14)
    assert bare.stress_per_modal_coordinate_pa is None
    with_beam = get_structure("identified")(natural_frequency_hz=f, modal_mass_kg=m,
                                            port_diameter_m=REED.port_diameter_m,
                                            damping_ratio=0.03, beam=REED)
    area = np.pi * REED.port_diameter_m**2 / 4
    eta = with_beam.modes[0].gamma_port / (area * with_beam.modes[0].phi_port)
    assert eta == pytest.approx(1.0, abs=2e-3)
    assert with_beam.stress_per_modal_coordinate_pa[0] > 0


def test_registry_matches_the_case_translation(default_case):
    """The beam builder gives the modes reedsim.build.valve_from_case gives today (the lead
    moves build.py onto the registry; this pins the equivalence)."""
    from reedsim import build

    sec = default_case.suction_valve
    reed, mat, port = sec.reed, sec.material, sec.port
    out = get_structure("beam")(
        free_length_m=reed.free_length_m, width_m=reed.width_m, thickness_m=reed.thickness_m,
        youngs_modulus_pa=mat.youngs_modulus_pa, density_kg_m3=mat.density_kg_m3,
        port_center_m=port.center_from_clamp_m, port_diameter_m=port.diameter_m,
        damping_ratio=sec.damping_ratio, shape=reed.shape)
    valve = build.valve_from_case(default_case, "suction")
    assert out.modes == valve.modes
    assert out.static_stiffness_n_per_m == valve.static_stiffness_n_per_m
    assert out.stress_per_modal_coordinate_pa == valve.stress_per_modal_coordinate_pa


def test_unknown_kind_names_the_known_ones_and_new_kinds_register():
    with pytest.raises(ModelError, match="beam"):
        get_structure("shell")
    with pytest.raises(ModelError):
        get_structure("plate")(structural_model=None, n_modes=2, damping_ratio=0.02)

    def rigid(**_kw):
        return StructureModes((), None, None)

    register_structure("test-rigid", rigid)
    try:
        assert get_structure("test-rigid") is rigid
    finally:
        from rom import structures

        structures._REGISTRY.pop("test-rigid")
