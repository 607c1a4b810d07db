"""Free-streamline flow of the plenum-fed set-up (issue 11 item 2): limits with references.

Set-up: upstream plenum -> port as long as the valve plate is thick (sharp entrance edge,
optional 45-degree chamfer) -> land -> gap -> downstream plenum. The jet leaves the entrance
edge when its free streamline clears every wall (large lift: the vena contracta is in the port);
otherwise the flow stays attached around it and leaves the port edge (small lift).

References:
* port only / very large lift: the reed no longer matters and the section is a slot in the
  bottom of a channel (the plenum, half-width ``a + P``): Cc = von Mises' slot-in-a-channel
  value (von Mises, Z. VDI 61 (1917) 447; ``cfd.canonical.von_mises_slot_cc``), which tends to
  Kirchhoff's Cc = pi/(pi+2) for an infinite plenum (Kirchhoff, J. reine angew. Math. 70 (1869);
  tests/data via /work/shared/reference-data/free_streamline.csv);
* a long 45-degree entrance chamfer: von Mises' 2D value for a jet from walls converging at 45
  degrees to the axis, Cc = 0.746 (von Mises 1917; three digits as tabulated);
* small lift: the gap entrance is Kirchhoff's half-slot, Cd_curtain -> pi/(pi+2), as in the
  developed set-up (the port flow is slow, the loss is in the gap).
"""

import math

import pytest

from cfd.canonical import von_mises_slot_cc
from cfd.potential import solve
from geometry.errors import GeometryError
from geometry.sections import flow_section

D = 6.5e-3
KIRCHHOFF = math.pi / (math.pi + 2.0)


def _plenum(h_over_d, **kw):
    args = dict(lift_m=h_over_d * D, port_diameter_m=D, reed_width_m=9e-3,
                seat_land_width_m=5e-4, inlet="plenum", plate_thickness_m=0.3 * D)
    return flow_section("planar", **{**args, **kw})


def _cc(sec):
    r = solve(sec, fields=False)
    return r.effective_flow_area / sec.port_width_m, r


def test_large_lift_is_the_slot_in_a_channel_of_von_mises():
    sec = _plenum(2.0)  # plenum extent 3 d: n = a / (a + P) = 1/13
    cc, r = _cc(sec)
    assert r.info["separation"] == "entrance edge"
    n = (D / 4.0) / (D / 4.0 + 3.0 * D)
    # measured 5e-10 at h = 2 d (the reed's influence decays exponentially: 1.5e-5 at 1 d)
    assert cc == pytest.approx(von_mises_slot_cc(n), rel=1e-8)


def test_wide_plenum_tends_to_kirchhoff_orifice():
    cc, _ = _cc(_plenum(2.0, plenum_extent_m=30.0 * D))
    # measured 1.3e-5: von Mises' finite-channel correction at n = 1/121
    assert cc == pytest.approx(KIRCHHOFF, rel=1e-4)


def test_long_45_degree_chamfer_gives_von_mises_wedge_value():
    a = D / 4.0
    c = 2.0 * a
    sec = _plenum(2.0 + c / D, plate_thickness_m=c + a, entrance_chamfer_m=c,
                  plenum_extent_m=c + 10.0 * D, recess_depth_m=0.0)
    cc, r = _cc(sec)
    assert r.info["separation"] == "entrance edge"  # the chamfer's downstream corner
    assert cc == pytest.approx(0.746, abs=2e-3)  # measured 0.7462 (table: three digits)


def test_small_lift_separates_at_the_port_edge_like_the_developed_set_up():
    cc, r = _cc(_plenum(0.025))
    assert r.info["separation"] == "port edge"
    assert r.info["rejected"]  # the entrance jet was tried and runs into a wall
    dev = solve(flow_section("planar", lift_m=0.025 * D, port_diameter_m=D, reed_width_m=9e-3,
                             seat_land_width_m=5e-4), fields=False)
    assert r.info["cd_curtain_2d"] == pytest.approx(KIRCHHOFF, rel=5e-3)
    assert r.info["cd_curtain_2d"] == pytest.approx(dev.info["cd_curtain_2d"], rel=2e-3)


def test_plenum_section_layout_and_errors():
    sec = _plenum(0.1, entrance_chamfer_m=0.05 * D)
    assert sec.inlet == "plenum" and sec.plate_thickness_m == pytest.approx(0.3 * D)
    v = sec.vertices_m
    assert sec.edge_tags[0] == "inlet" and v[0, 1] == pytest.approx(-0.3 * D - 3.0 * D)
    # two chamfer corners, the port edge, the land edge, the reed edge
    assert len(sec.sharp_corners) == 5
    dev = flow_section("planar", lift_m=0.1 * D, port_diameter_m=D, reed_width_m=9e-3,
                       seat_land_width_m=5e-4)
    assert dev.inlet == "developed" and dev.plate_thickness_m is None
    with pytest.raises(GeometryError, match="recess_depth_m"):
        _plenum(0.1, recess_depth_m=0.5 * D)
    with pytest.raises(GeometryError, match="entrance_chamfer_m"):
        _plenum(0.1, entrance_chamfer_m=0.3 * D)
    with pytest.raises(GeometryError, match="plate_thickness_m"):
        _plenum(0.1, plate_thickness_m=-1.0)
    with pytest.raises(GeometryError, match="inlet = 'plenum' only"):
        flow_section("planar", lift_m=1e-4, port_diameter_m=D, reed_width_m=9e-3,
                     seat_land_width_m=5e-4, plate_thickness_m=1e-3)
    with pytest.raises(GeometryError, match="passage_length_m"):
        _plenum(0.1, passage_length_m=D)
    with pytest.raises(GeometryError, match="inlet"):
        _plenum(0.1, inlet="tube")
