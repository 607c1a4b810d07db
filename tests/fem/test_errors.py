"""Bad input gives FEMError (a ReedsimError and ValueError) naming the field or entity."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fem import FEMError, PlateMaterial, solve_modes, solve_plate
from reedcore.errors import ReedsimError
from tests.fem.conftest import STEEL, material, square_mesh


def _square_inputs(**changes):
    mesh = square_mesh(2, 0.05)
    kw = dict(clamp_facets=mesh.facets_satisfying(lambda x: x[0] < 1e-12),
              port_center_m=(0.04, 0.025), port_elements=[0, 1], material=material(),
              n_modes=3, element="argyris")
    kw.update(changes)
    return mesh, kw


def test_error_hierarchy():
    assert issubclass(FEMError, ReedsimError) and issubclass(FEMError, ValueError)


def test_no_clamp_tag(suction_reed_mesh):
    bare = dataclasses.replace(suction_reed_mesh, clamp_edges=np.empty((0, 2), dtype=int))
    with pytest.raises(FEMError, match="no clamp tag"):
        solve_modes(bare, **STEEL)
    mesh, kw = _square_inputs(clamp_facets=[])
    with pytest.raises(FEMError, match="clamp"):
        solve_plate(mesh, **kw)


def test_port_outside_the_mesh():
    mesh, kw = _square_inputs(port_center_m=(0.07, 0.025))
    with pytest.raises(FEMError, match=r"port centre \(0.07, 0.025\) m is outside"):
        solve_plate(mesh, **kw)


def test_no_port_elements():
    mesh, kw = _square_inputs(port_elements=[])
    with pytest.raises(FEMError, match="no port elements"):
        solve_plate(mesh, **kw)


@pytest.mark.parametrize("field, value", [("youngs_modulus_pa", -2e11), ("density_kg_m3", 0.0),
                                          ("thickness_m", float("nan"))])
def test_bad_material(field, value):
    kw = dict(thickness_m=1e-3, youngs_modulus_pa=2e11, poisson_ratio=0.3, density_kg_m3=7800.0)
    kw[field] = value
    with pytest.raises(FEMError, match=field):
        PlateMaterial(**kw)


def test_negative_modulus_through_the_reed_entry(suction_reed_mesh):
    with pytest.raises(FEMError, match="youngs_modulus_pa"):
        solve_modes(suction_reed_mesh, **{**STEEL, "youngs_modulus_pa": -1.0})


def test_poisson_ratio_out_of_range():
    with pytest.raises(FEMError, match="poisson_ratio"):
        PlateMaterial(1e-3, 2e11, 0.5, 7800.0)


@pytest.mark.parametrize("n", [0, -1, 2.5, True])
def test_bad_mode_count(n):
    mesh, kw = _square_inputs(n_modes=n)
    with pytest.raises(FEMError, match="n_modes"):
        solve_plate(mesh, **kw)


def test_too_many_modes_for_the_mesh():
    mesh, kw = _square_inputs(n_modes=500)
    with pytest.raises(FEMError, match="finer mesh"):
        solve_plate(mesh, **kw)


def test_unknown_element():
    mesh, kw = _square_inputs(element="hermite")
    with pytest.raises(FEMError, match="'hermite'.*argyris.*morley"):
        solve_plate(mesh, **kw)


def test_gauge_outside_and_bad_options(suction_reed_model):
    with pytest.raises(FEMError, match="gauge point"):
        suction_reed_model.surface_strain((0.03, 0.0))
    with pytest.raises(FEMError, match="surface"):
        suction_reed_model.surface_strain((0.005, 0.0), surface="top")
    with pytest.raises(FEMError, match="load"):
        suction_reed_model.static_stress(1e-3, load="pressure")
    with pytest.raises(FEMError, match="modal coordinates"):
        suction_reed_model.modal_stress(np.zeros((2, 3)), mode_indices=[0, 9, 1])
