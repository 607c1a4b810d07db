"""Regression meshes (tests/data/meshes/<case>/): invariants of the stored file, and of a fresh
mesh of the same parameters, compared with case.json. Never the file bytes. Both comparisons
are regression pins (marked ``pin``): the meshes' physics is tested in test_mesh.py and
test_shapes.py."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

from tests.geometry.conftest import MESHES

_spec = importlib.util.spec_from_file_location("make_meshes", MESHES / "make_meshes.py")
make_meshes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_meshes)
CASES = sorted(p.name for p in MESHES.iterdir() if (p / "case.json").is_file())


def _record(name):
    return json.loads((MESHES / name / "case.json").read_text())


def test_every_case_has_readme_and_mesh():
    assert set(CASES) == set(make_meshes.CASES)
    for name in CASES:
        assert (MESHES / name / "README.md").is_file() and (MESHES / name / "reed.msh").is_file()


@pytest.mark.pin
@pytest.mark.parametrize("name", CASES)
def test_stored_mesh_matches_its_record(name):
    record = _record(name)
    got = make_meshes.invariants(MESHES / name / "reed.msh")
    want = record["invariants"]
    assert got.keys() == want.keys()
    for key, value in want.items():
        # same file, same arithmetic: exact up to the %.16g text round trip of meshio
        assert got[key] == pytest.approx(value, rel=1e-12, abs=1e-20), key


@pytest.mark.pin
@pytest.mark.parametrize("name", CASES)
def test_fresh_mesh_matches_the_reference(name):
    record = _record(name)
    want, params = record["invariants"], record["parameters"]
    mesh = make_meshes.build(MESHES / name, params)
    geometric = record["geometry_area_m2"]
    assert mesh.geometry.area_m2 == pytest.approx(geometric, rel=1e-12)  # exact geometry
    # mesh measures: the geometry is the same, gmsh versions may move nodes: areas to 1e-4
    # (well below the O(h^2) arc loss of ~1e-3 at these sizes), counts to 10 %
    assert mesh.area_m2 == pytest.approx(want["area_m2"], rel=1e-4)
    assert mesh.port_area_m2 == pytest.approx(want["port_area_m2"], rel=1e-4)
    assert mesh.land_area_m2 == pytest.approx(want["land_area_m2"], rel=1e-3)
    assert mesh.clamp_length_m == pytest.approx(want["clamp_length_m"], rel=1e-12)
    assert len(mesh.triangles) == pytest.approx(want["triangles"], rel=0.1)
    assert len(mesh.points_m) == pytest.approx(want["nodes"], rel=0.1)
    assert mesh.min_angle_deg > 20 and want["min_angle_deg"] > 20
    assert want["min_signed_area_m2"] > 0
    assert np.array_equal(mesh.points_m[mesh.port_center_node], record["port_center_m"])
    for tag in ("port", "land", "plate"):
        assert want[f"{tag}_triangles"] > 0
