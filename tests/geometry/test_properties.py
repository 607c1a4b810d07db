"""Property tests over parametric dimensions: every valid set meshes, every invalid set raises
GeometryError (never another exception). Few examples keep the suite fast."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from geometry import GeometryError, Port, mesh_reed, reed_geometry

#: what a GeometryError message starts with (docs/geometry.md: the field or entity first)
ENTITIES = ("reed ", "port ", "port", "outline", "planform", "ports", "mesh ", "clamp line",
            "hole ")
_SETTINGS = settings(max_examples=15, deadline=None, derandomize=True,
                     suppress_health_check=[HealthCheck.too_slow])


@st.composite
def valid_reeds(draw):
    shape = draw(st.sampled_from(["rectangle", "tongue", "necked_tongue"]))
    width = draw(st.floats(0.004, 0.012))
    length = draw(st.floats(1.6, 3.5)) * width
    d = draw(st.floats(0.3, 0.7)) * width
    # a land is resolved when at least refined / 4 wide (docs/geometry.md); it may overhang
    land = draw(st.just(0.0) | st.floats(0.016, 0.08)) * width
    extra = {}
    if shape == "necked_tongue":
        extra = {"neck_width_m": draw(st.floats(0.55, 0.9)) * width,
                 "neck_length_m": draw(st.floats(0.1, 0.25)) * length}
        extra["fillet_radius_m"] = draw(st.just(0.0) | st.floats(0.1, 0.8)) * min(
            extra["neck_length_m"], (width - extra["neck_width_m"]) / 2)
    tip = length - (0 if shape == "rectangle" else width / 2)
    # port centre: clear of the clamp and the tip by at least 1.6 refined sizes (a narrower
    # gap forces slivers below the 20 degree bound unless the refined size is smaller)
    gap = 0.1 * width
    lo, hi = d / 2 + gap, min(max(tip, d / 2 + gap), length - d / 2 - gap)
    xc = lo + draw(st.floats(0.3, 1.0)) * (hi - lo)
    return shape, length, width, d, land, xc, extra


@given(valid_reeds())
@_SETTINGS
def test_every_valid_reed_meshes(params):
    shape, length, width, d, land, xc, extra = params
    g = reed_geometry(shape, free_length_m=length, width_m=width, thickness_m=2e-4,
                      port=Port((xc, 0.0), d, land), **extra)
    m = mesh_reed(g, element_size_m=width / 8, refined_size_m=width / 16)
    assert m.min_angle_deg > 20 and m.triangle_areas_m2.min() > 0
    assert abs(m.area_m2 / g.area_m2 - 1) < 5e-3  # coarse mesh, O(h^2) arc loss
    assert len(m.clamp_edges) and len(m.port_triangles)
    assert math.dist(m.points_m[m.port_center_node], (xc, 0.0)) == 0


@given(st.sampled_from(["rectangle", "tongue", "necked_tongue", "disc", None]),
       st.floats(-0.02, 0.03) | st.just(math.nan), st.floats(-0.01, 0.012),
       st.floats(-1e-3, 1e-3), st.floats(-0.01, 0.03), st.floats(-0.002, 0.012),
       st.floats(-0.01, 0.015), st.floats(-0.01, 0.02))
@_SETTINGS
def test_every_set_meshes_or_raises_geometry_error(shape, length, width, thickness, xc, d,
                                                   neck_w, neck_l):
    # inputs that are invalid on their own must be refused, and the message must name them
    bad = set()
    if shape not in ("rectangle", "tongue", "necked_tongue"):
        bad.add("shape")
    if not length > 0:
        bad.add("free_length_m")
    if not width > 0:
        bad.add("width_m")
    if not thickness > 0:
        bad.add("thickness_m")
    if not d > 0:
        bad.add("diameter_m")
    try:
        g = reed_geometry(shape, free_length_m=length, width_m=width, thickness_m=thickness,
                          port=Port((xc, 0.0), d, 0.0), neck_width_m=neck_w,
                          neck_length_m=neck_l, fillet_radius_m=0.0)
        m = mesh_reed(g, element_size_m=max(g.width_m / 6, 1e-4),
                      refined_size_m=max(g.width_m / 12, 1e-4))
    except GeometryError as exc:
        text = str(exc)
        if bad:
            assert any(name in text for name in bad), (bad, text)
        else:  # a combination of valid numbers that does not fit: the entity is named
            assert text.startswith(ENTITIES), text
        return
    assert not bad, f"{bad} accepted"
    assert m.min_angle_deg > 20 and m.triangle_areas_m2.min() > 0
