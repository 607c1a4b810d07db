"""Parametric planforms against their closed-form areas and perimeters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry import Port, mesh_reed, reed_geometry
from tests.geometry.conftest import PORT, L, T, W

# closed forms (elementary geometry): rectangle L W; tongue (L - W/2) W + pi W^2 / 8;
# necked tongue adds the neck and the two concave fillets, each r^2 (1 - pi/4)
CASES = {
    "rectangle": ({}, L * W, 2 * (L + W)),
    "tongue": ({}, (L - W / 2) * W + math.pi * W ** 2 / 8, 2 * (L - W / 2) + W + math.pi * W / 2),
    "necked_tongue": (
        {"neck_width_m": 0.006, "neck_length_m": 0.005, "fillet_radius_m": 0.0005},
        0.006 * 0.005 + (L - W / 2 - 0.005) * W + math.pi * W ** 2 / 8
        + 2 * 0.0005 ** 2 * (1 - math.pi / 4),
        # clamp 6 + two necks (5 - r) + two arcs pi r/2 + two steps (1.5 - r) + two sides
        # (L - W/2 - 5) + tip pi W/2 (all mm)
        0.006 + 2 * (0.005 - 0.0005) + math.pi * 0.0005 + 2 * (0.0015 - 0.0005)
        + 2 * (L - W / 2 - 0.005) + math.pi * W / 2,
    ),
}


@pytest.mark.parametrize("shape", CASES)
def test_geometric_area_and_perimeter_are_exact(shape):
    extra, area, perimeter = CASES[shape]
    g = reed_geometry(shape, free_length_m=L, width_m=W, thickness_m=T, port=PORT, **extra)
    # exact arcs: only round-off remains (rtol 1e-12)
    assert g.area_m2 == pytest.approx(area, rel=1e-12)
    assert g.perimeter_m == pytest.approx(perimeter, rel=1e-12)
    assert g.free_length_m == pytest.approx(L, rel=1e-12)
    assert g.width_m == pytest.approx(W, rel=1e-12)
    half = 0.003 if shape == "necked_tongue" else W / 2  # the clamped edge: the neck's width
    assert np.allclose(g.clamp_line_m, ((0, -half), (0, half)), rtol=0, atol=1e-15)
    # the sampled polygon is inscribed: its area is below the exact one, by < 1e-4 (2 deg chords)
    from shapely.geometry import Polygon

    poly = Polygon(g.outline_m).area
    assert 0 <= (area - poly) / area < 1e-4


@pytest.mark.parametrize("shape", CASES)
def test_meshed_area_within_one_per_mille_at_default_size(shape):
    extra, area, _ = CASES[shape]
    g = reed_geometry(shape, free_length_m=L, width_m=W, thickness_m=T, port=PORT, **extra)
    m = mesh_reed(g, element_size_m=5e-4, refined_size_m=2.5e-4)  # the case defaults
    # the check: relative error below 1e-3 at the default size
    assert abs(m.area_m2 / area - 1) < 1e-3


def test_meshed_areas_converge_at_second_order(tongue):
    """Polygonal boundaries of curved arcs lose O(h^2) area (chord sagitta h^2 / 8r)."""
    sizes = np.array([5e-4, 2.5e-4, 1.25e-4])  # all at most the land width (0.5 mm)
    plate, port = [], []
    for h in sizes:
        m = mesh_reed(tongue, element_size_m=h, refined_size_m=h)  # uniform size: pure scaling
        plate.append(abs(m.area_m2 / tongue.area_m2 - 1))
        port.append(abs(m.port_area_m2 / PORT.area_m2 - 1))
    for errors in (plate, port):
        assert np.all(np.diff(errors) < 0)
        order = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
        assert 1.7 < order < 2.3  # expected 2; the range allows the pre-asymptotic first size


def test_holes_are_subtracted():
    g = reed_geometry("rectangle", free_length_m=L, width_m=W, thickness_m=T, port=PORT,
                      holes=[(0.003, 0.0, 0.001), [(0.008, -0.001), (0.009, -0.001),
                                                    (0.0085, 0.001)]])
    assert g.area_m2 == pytest.approx(L * W - math.pi * 1e-6 - 1e-6, rel=1e-12)
    m = mesh_reed(g, element_size_m=5e-4, refined_size_m=2.5e-4)
    assert m.area_m2 == pytest.approx(g.area_m2, rel=1e-3)


def test_stop_and_source_metadata():
    g = reed_geometry("tongue", free_length_m=L, width_m=W, thickness_m=T,
                      port=Port((0.0155, 0), 0.0065, 0.0005), stop_lift_m=0.001)
    assert g.stop_lift_m == 0.001 and g.source_file is None and g.port.diameter_m == 0.0065
    assert len(g.digest) == 64
