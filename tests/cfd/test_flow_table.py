"""Flow table (docs/interfaces.md "Flow table"): range, lift-0 limits, 2D -> 3D rule, I/O,
errors; and the flow sections of geometry.sections."""

import math

import numpy as np
import pytest

from cfd import FlowError, FlowTable, flow_table, register_backend
from cfd.registry import BACKENDS, SectionFlow
from geometry.errors import GeometryError
from geometry.sections import FlowSection, flow_section

D, W, S = 6.5e-3, 9e-3, 5e-4


@pytest.fixture(scope="module")
def table():
    return flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                      section="planar", lift_count=5)


def test_default_range_and_lift_zero_limits(table):
    assert table.lift_m[0] == 0.0
    assert table.lift_m[-1] == pytest.approx(0.4 * D, rel=1e-15)  # no stop: 0.4 d
    assert len(table.lift_m) == 5
    assert table.effective_flow_area_m2[0] == 0.0
    # potential flow: A_fe(0) = A_port (the land is in dead water)
    assert table.effective_force_area_m2[0] == pytest.approx(math.pi * D**2 / 4, rel=1e-15)
    assert np.all(np.diff(table.effective_flow_area_m2) > 0.0)
    assert table.reynolds_number is None and table.backend == "potential"


def test_two_d_to_three_d_rule(table):
    # A_ef,3D = Cd_curtain,2D pi d h and A_fe,3D = Cf,2D pi d^2 / 4 (docs/interfaces.md)
    for row, info in zip(range(1, 5), table.info, strict=True):
        h = table.lift_m[row]
        assert table.effective_flow_area_m2[row] == pytest.approx(
            info["cd_curtain_2d"] * math.pi * D * h, rel=1e-12)
        assert table.effective_force_area_m2[row] == pytest.approx(
            info["cf_2d"] * math.pi * D**2 / 4, rel=1e-12)
        assert table.cd_curtain[row] == pytest.approx(info["cd_curtain_2d"], rel=1e-12)


def test_axisymmetric_request_falls_back_to_planar_and_says_so():
    t = flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   section="axisymmetric", lifts_m=[1e-3])
    assert t.section == "planar"
    assert any("2D -> 3D" in n for n in t.notes)


def test_stop_range_and_bad_lifts():
    with pytest.raises(FlowError, match="above the stop"):
        flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   section="planar", lifts_m=[5e-4, 1.2e-3], stop_lift_m=1e-3)
    with pytest.raises(FlowError, match=">= 0"):
        flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   section="planar", lifts_m=[-1e-4])
    with pytest.raises(FlowError, match="increasing"):
        flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   section="planar", lifts_m=[1e-3, 5e-4])
    with pytest.raises(FlowError, match="not registered"):
        flow_table("no_such_backend", port_diameter_m=D, reed_width_m=W,
                   seat_land_width_m=S, lifts_m=[1e-3])
    with pytest.raises(FlowError, match="reed_width_m"):  # reed narrower than the port
        flow_table("potential", port_diameter_m=D, reed_width_m=0.5 * D,
                   seat_land_width_m=S, section="planar", lifts_m=[1e-3])


def test_stop_sets_the_top_of_the_range():
    t = flow_table("potential", port_diameter_m=4e-3, reed_width_m=6.5e-3,
                   seat_land_width_m=S, section="planar", stop_lift_m=1e-3, lift_count=3)
    assert t.lift_m[-1] == pytest.approx(1e-3, rel=1e-15)


def test_viscous_backend_needs_reynolds_number_and_gets_it():
    seen = {}

    def fake(section, *, reynolds_number=None):
        seen["re"] = reynolds_number
        return SectionFlow(1e-4, 2e-3, reynolds_number)

    register_backend("test_viscous", fake, sections=("planar",), viscous=True,
                     zero_lift_force_area=lambda kind, d, s: 7.0)
    try:
        with pytest.raises(FlowError, match="reynolds_number"):
            flow_table("test_viscous", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                       section="planar", lifts_m=[1e-3])
        t = flow_table("test_viscous", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                       section="planar", lifts_m=[1e-3], reynolds_number=250.0)
        assert seen["re"] == 250.0 and t.reynolds_number == 250.0
        assert t.effective_force_area_m2[0] == 7.0
        assert t.effective_flow_area_m2[1] == pytest.approx(1e-4 * math.pi * D / 2, rel=1e-15)
    finally:
        BACKENDS.pop("test_viscous")


def test_json_round_trip_and_csv(table, tmp_path):
    again = FlowTable.from_json(table.to_json(tmp_path / "t.json"))
    np.testing.assert_array_equal(again.effective_flow_area_m2, table.effective_flow_area_m2)
    assert again.geometry_hash == table.geometry_hash and again.section == "planar"
    text = table.to_csv(tmp_path / "t.csv").read_text()
    assert "lift_m,effective_flow_area_m2,effective_force_area_m2,cd,cf" in text
    assert len([ln for ln in text.splitlines() if not ln.startswith("#")]) == 6
    with pytest.raises(FlowError, match="not a flow table"):
        FlowTable.from_json(tmp_path / "t.csv")


def test_geometry_hash_follows_the_geometry():
    kw = dict(port_diameter_m=D, seat_land_width_m=S, section="planar", lifts_m=[1e-3])
    a = flow_table("potential", reed_width_m=W, **kw)
    b = flow_table("potential", reed_width_m=1.1 * W, **kw)
    assert a.geometry_hash != b.geometry_hash


# --- flow sections ------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["planar", "axisymmetric"])
def test_section_layout(kind):
    sec = flow_section(kind, lift_m=1e-3, port_diameter_m=D, reed_width_m=W,
                       seat_land_width_m=S)
    v = sec.vertices_m
    a = D / 4 if kind == "planar" else D / 2
    b = (W - D / 2) / 2 if kind == "planar" else W / 2
    assert sec.area > 0.0
    assert tuple(v[2]) == pytest.approx((a, 0.0))          # port edge on the seat plane
    reed = sec.edges_tagged("reed")
    assert len(reed) == 1
    face = v[[reed[0], (reed[0] + 1) % len(v)]]
    assert np.all(face[:, 1] == 1e-3) and face[:, 0].max() == pytest.approx(b)
    assert sec.edge_tags.count("inlet") == 1
    assert [tuple(v[i]) for i in sec.sharp_corners] == [
        pytest.approx((a, 0.0)), pytest.approx((a + S, 0.0)), pytest.approx((b, 1e-3))]
    port_area = D / 2 if kind == "planar" else math.pi * D**2 / 4
    assert sec.port_area == pytest.approx(port_area)


def test_section_errors():
    with pytest.raises(GeometryError, match="lift_m"):
        flow_section("planar", lift_m=0.0, port_diameter_m=D, reed_width_m=W,
                     seat_land_width_m=S)
    with pytest.raises(GeometryError, match="kind"):
        flow_section("conical", lift_m=1e-3, port_diameter_m=D, reed_width_m=W,
                     seat_land_width_m=S)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    tags = ("inlet", "wall", "outlet", "symmetry")
    FlowSection("planar", 1.0, 1.0, 1.0, 0.0, square, tags, (1,))  # valid
    with pytest.raises(GeometryError, match="does not close"):  # a bow tie
        FlowSection("planar", 1.0, 1.0, 1.0, 0.0, square[[0, 2, 1, 3]], tags, (1,))
    with pytest.raises(GeometryError, match="counter-clockwise"):
        FlowSection("planar", 1.0, 1.0, 1.0, 0.0, square[::-1], tags, (1,))
    with pytest.raises(GeometryError, match="edge tags"):
        FlowSection("planar", 1.0, 1.0, 1.0, 0.0, square, tags[:3], (1,))
    with pytest.raises(GeometryError, match="coincide"):
        FlowSection("planar", 1.0, 1.0, 1.0, 0.0, square[[0, 1, 1, 2, 3]],
                    tags + ("wall",), (1,))


def test_explicit_top_of_the_lift_range():
    # issue 11 item 5: a table reaching past 0.4 d (softer reeds lift further), evenly spaced
    t = flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   section="planar", lift_max_m=3.72e-3, lift_count=4)
    assert np.array_equal(t.lift_m, np.linspace(0.0, 3.72e-3, 4))
    assert t.lift_m[-1] > 0.4 * D
    # the default is unchanged: without lift_max_m, 0.4 d
    assert np.array_equal(flow_table("potential", port_diameter_m=D, reed_width_m=W,
                                     seat_land_width_m=S, section="planar",
                                     lift_count=4).lift_m, np.linspace(0.0, 0.4 * D, 4))
    with pytest.raises(FlowError, match="above the stop"):
        flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   section="planar", stop_lift_m=1e-3, lift_max_m=1.5e-3)
    with pytest.raises(FlowError, match="lift_max_m"):
        flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   section="planar", lift_max_m=-1.0)
    with pytest.raises(FlowError, match="not both"):
        flow_table("potential", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                   section="planar", lift_max_m=1e-3, lifts_m=[5e-4])
