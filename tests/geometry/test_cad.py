"""The same reed through STEP, DXF, STL and parameters; CAD frames; bad CAD input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry import GeometryError, mesh_reed, read_cad
from tests.geometry.conftest import CAD, PORT, SAMPLE_AREA_M2, T, W

# STL facet error (tests/data/cad/README.md): the tip is 256 inscribed chords of a half
# circle of radius W/2, the hole 128 chords of a circle of radius 1 mm
_TIP = (W / 2) ** 2 / 2 * (math.pi - 256 * math.sin(math.pi / 256))
_HOLE = 1e-3 ** 2 / 2 * (2 * math.pi - 128 * math.sin(2 * math.pi / 128))
STL_AREA_M2 = SAMPLE_AREA_M2 - _TIP + _HOLE
SOURCES = {
    "reed.step": {},
    "reed.dxf": {"thickness_m": T},
    "reed_rotated.dxf": {"thickness_m": T},
    "reed.stl": {"unit": "mm"},
}


@pytest.fixture(scope="module", params=list(SOURCES))
def cad_reed(request):
    return request.param, read_cad(CAD / request.param, port=PORT, **SOURCES[request.param])


def test_same_reed_from_every_source(cad_reed, sample_reed):
    name, g = cad_reed
    exact = STL_AREA_M2 if name.endswith(".stl") else sample_reed.area_m2
    # the issue's bound: 1e-6 relative (STL against its own facet polygon; float32 vertices
    # give ~1e-7); thickness and clamp line likewise
    assert g.area_m2 == pytest.approx(exact, rel=1e-6)
    assert g.thickness_m == pytest.approx(T, rel=1e-6)
    assert np.allclose(g.clamp_line_m, sample_reed.clamp_line_m, rtol=0, atol=1e-6 * W)
    assert g.free_length_m == pytest.approx(sample_reed.free_length_m, rel=1e-6)
    assert len(g.holes_m) == 1 and g.source_unit == "mm" and g.source_file.endswith(name)
    if name.endswith(".stl"):  # the stated facet error of the sample
        assert abs(g.area_m2 / sample_reed.area_m2 - 1) < 3e-6
    else:
        assert g.perimeter_m == pytest.approx(sample_reed.perimeter_m, rel=1e-6)


def test_cad_reed_meshes_like_the_parametric_one(sample_reed):
    g = read_cad(CAD / "reed.step", port=PORT)
    a = mesh_reed(g, element_size_m=1e-3, refined_size_m=5e-4)
    b = mesh_reed(sample_reed, element_size_m=1e-3, refined_size_m=5e-4)
    assert a.area_m2 == pytest.approx(b.area_m2, rel=1e-6)  # same exact curves, same mesher
    assert a.min_angle_deg > 20 and len(a.clamp_edges) == len(b.clamp_edges)


def test_clamp_line_from_the_case_overrides_the_file():
    # reed_rotated.dxf is turned 30 deg about the origin; the clamp edge was x = 10 mm
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    pts = [(c * 10 - s * y, s * 10 + c * y) for y in (0.0, 10.0)]
    g = read_cad(CAD / "reed_rotated.dxf", port=PORT, thickness_m=T, clamp_line=pts)
    assert g.area_m2 == pytest.approx(SAMPLE_AREA_M2, rel=1e-9)
    assert g.free_length_m == pytest.approx(0.020, rel=1e-9)


def test_default_clamp_is_the_edge_of_smallest_x():
    g = read_cad(CAD / "reed.dxf", port=PORT, thickness_m=T)  # CLAMP layer present
    dxf_clamp = g.clamp_line_m
    g2 = read_cad(CAD / "reed.step", port=PORT)  # no clamp information: smallest x
    assert np.allclose(dxf_clamp, g2.clamp_line_m, atol=1e-12)


@pytest.mark.parametrize("name, kwargs, words", [
    ("two_bodies.step", {}, "one solid body, found 2"),
    ("wedge.step", {}, "non-flat"),
    ("dome.step", {}, "non-flat"),
    ("two_bodies.stl", {"unit": "mm"}, "one solid body, found 2"),
    ("wedge.stl", {"unit": "mm"}, "non-flat"),
    ("reed.stl", {}, "missing units"),
    ("no_units.dxf", {"thickness_m": T}, "missing units"),
    ("open_outline.dxf", {"thickness_m": T}, "open outline"),
    ("self_intersecting.dxf", {"thickness_m": T}, "self-intersecting"),
    ("reed.dxf", {}, "no thickness"),
    ("missing.step", {}, "file not found"),
    ("reed.iges", {}, "unknown CAD file suffix"),
])
def test_bad_cad_input_names_the_file_and_the_problem(name, kwargs, words):
    with pytest.raises(GeometryError, match=words) as info:
        read_cad(CAD / name, port=PORT, **kwargs)
    assert name in str(info.value)


def test_clamp_line_not_on_the_outline():
    with pytest.raises(GeometryError, match="clamp line not on the outline"):
        read_cad(CAD / "reed.step", port=PORT, clamp_line=((12.0, 0.0), (12.0, 10.0)))


def test_no_units_dxf_with_a_unit_is_read():
    g = read_cad(CAD / "no_units.dxf", port=PORT, thickness_m=T, unit="mm")
    assert g.area_m2 == pytest.approx(0.020 * 0.009, rel=1e-12) and g.source_unit == "mm"
