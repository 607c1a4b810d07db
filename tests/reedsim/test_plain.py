"""Plain data (issue 17 item 1): exact round trips of every cached result type, and readers
that refuse anything of the wrong type, shape or range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reedcore import plain
from reedsim import case as casemod
from reedsim.pipeline import codecs
from tests.integration.cases import case_text


def test_pack_unpack_is_exact_and_keeps_dtypes():
    tree = {"floats": [0.1, -0.0, 1e-310, math.inf, -math.inf, 2.0**-1074, 1 / 3],
            "nan": math.nan, "ints": [0, -7, 2**62], "text": "µ\"\n", "none": None,
            "flag": True, "blob": b"\x00\x89PNG",
            "a": np.arange(6, dtype=np.int32).reshape(2, 3),
            "b": np.array([0.1, np.nextafter(1.0, 2.0)]), "c": np.array([True, False])}
    back = plain.unpack(plain.pack(tree))
    assert back["floats"][:3] == [0.1, -0.0, 1e-310] and math.copysign(1, back["floats"][1]) < 0
    assert back["floats"][3:] == tree["floats"][3:] and math.isnan(back["nan"])
    assert back["ints"] == tree["ints"] and back["text"] == tree["text"]
    assert back["none"] is None and back["flag"] is True and back["blob"] == tree["blob"]
    for k in "abc":
        assert back[k].dtype == tree[k].dtype and np.array_equal(back[k], tree[k])
    assert back["b"].tobytes() == tree["b"].tobytes()              # bit for bit


@pytest.mark.parametrize("bad", [np.array([object()], dtype=object), {1: 2}, {"x": object()},
                                 {"__array__": "a0"}])
def test_pack_refuses_what_is_not_plain(bad):
    with pytest.raises(plain.PlainDataError):
        plain.pack({"value": bad})


@pytest.fixture(scope="module")
def results():
    from reedsim.case.settings import flow_settings
    from reedsim.pipeline import Context, flow_stage, geometry_stage, mesh_stage, modes_stage

    case = casemod.from_text(case_text())
    ctx = Context()
    geometries = geometry_stage(case, ctx=ctx, valves=("suction",))
    meshes = mesh_stage(case, geometries, ctx=ctx)
    modes = modes_stage(case, meshes, ctx=ctx)
    settings = {"suction": flow_settings(case, "suction", reed_width_m=0.009,
                                         backend="potential", lifts_m=(0.0, 2e-4, 1e-3))}
    flows = flow_stage(case, geometries, ctx=ctx, settings=settings)
    return {"geometry": geometries.valves["suction"], "mesh": meshes.valves["suction"],
            "modes": modes.valves["suction"], "flow": flows.valves["suction"]}


CODECS = {"geometry": codecs.GEOMETRY, "mesh": codecs.MESH, "modes": codecs.MODES,
          "flow": codecs.FLOW}


def _roundtrip(name, value):
    codec = CODECS[name]
    return codec.from_plain(plain.unpack(plain.pack(codec.to_plain(value))))


def test_geometry_and_mesh_round_trip_exactly(results):
    g = _roundtrip("geometry", results["geometry"])
    assert g.digest == results["geometry"].digest                   # every number, exactly
    m0, m = results["mesh"], _roundtrip("mesh", results["mesh"])
    for name in ("points_m", "triangles", "clamp_edges", "port_triangles", "land_triangles",
                 "regions"):
        assert np.array_equal(getattr(m, name), getattr(m0, name)), name
    assert m.summary() == m0.summary() and m.geometry.digest == m0.geometry.digest


def test_structural_model_round_trips_exactly(results):
    s0, s = results["modes"], _roundtrip("modes", results["modes"])
    assert s.to_dict() == s0.to_dict()
    for name in ("mode_dofs", "static_dofs", "modal_curvature", "static_curvature"):
        assert getattr(s.fields, name).tobytes() == getattr(s0.fields, name).tobytes()
    assert s.static_stress(1e-3) == s0.static_stress(1e-3)        # the fields work again


def test_flow_result_round_trips_exactly(results):
    f0, f = results["flow"], _roundtrip("flow", results["flow"])
    assert f.table.to_dict() == f0.table.to_dict() and f.table.info == f0.table.info
    assert f.notes == f0.notes and len(f.fields) == len(f0.fields) > 0
    for (l0, m0), (l1, m1) in zip(f0.fields, f.fields, strict=True):
        assert l0 == l1 and np.array_equal(m0.points, m1.points)
        assert set(m0.point_data) == set(m1.point_data)
    # the free streamlines the report draws (issue 16): kept bit for bit
    assert len(f.curves) == len(f0.curves) == 2
    for (l0, c0), (l1, c1) in zip(f0.curves, f.curves, strict=True):
        assert l0 == l1 and set(c0) == set(c1) == {"free_streamline_a", "free_streamline_b"}
        assert all(c0[k].tobytes() == c1[k].tobytes() for k in c0)


def test_flow_entry_written_before_the_curves_reads_without_them(results):
    """An entry of an earlier version (no ``curves``) is still a hit, with no curves: the
    report solves what it draws (tests/reedsim/test_report_figures.py)."""
    tree = plain.unpack(plain.pack(codecs.FLOW.to_plain(results["flow"])))
    del tree["curves"]
    f = codecs.FLOW.from_plain(tree)
    assert f.curves == () and f.table.to_dict() == results["flow"].table.to_dict()


@pytest.mark.parametrize("name, path, bad", [
    ("mesh", ("triangles",), "index"),                    # a triangle pointing outside
    ("mesh", ("points_m",), "shape"),
    ("mesh", ("order",), 3),
    ("geometry", ("thickness_m",), -1.0),
    ("geometry", ("outline_m",), "nan"),
    ("modes", ("fields", "mode_dofs"), "shape"),
    ("modes", ("element",), "os.system"),
    ("modes", ("modes", 0, "mode_type"), "evil"),
    ("flow", ("table", "lift_m"), "shape"),
    ("flow", ("fields", 0, "mesh", "cells", 0, "type"), "polyhedron"),
    ("flow", ("curves", 0, "curves", "free_streamline_a"), "shape"),
    ("flow", ("curves", 0, "lift_m"), "nan"),
])
def test_readers_refuse_a_wrong_field(results, name, path, bad):
    from reedcore.errors import ReedsimError

    tree = plain.unpack(plain.pack(CODECS[name].to_plain(results[name])))
    node = tree
    for k in path[:-1]:
        node = node[k]
    old = node[path[-1]]
    if bad == "index":
        bad = old.copy()
        bad[0, 0] = 10**9
    elif bad == "shape":
        bad = old.reshape(-1)[:-1] if old.ndim == 1 else old[:, :1]
    elif bad == "nan" and not isinstance(old, np.ndarray):
        bad = math.nan
    elif bad == "nan":
        bad = old.copy()
        bad[0, 0] = math.nan
    node[path[-1]] = bad
    with pytest.raises((ReedsimError, ValueError)):
        CODECS[name].from_plain(tree)


def test_render_readers_refuse_non_png_and_path_names():
    from reedsim.report import FLOW_PLOTS, RENDERS
    from reedsim.report.files import MESH_FILES

    with pytest.raises(plain.PlainDataError, match="not a PNG"):
        RENDERS.from_plain({"mesh": b"<script>", "modes": b"\x89PNG\r\n\x1a\n"})
    with pytest.raises(plain.PlainDataError):
        FLOW_PLOTS.from_plain([[b"\x89PNG\r\n\x1a\n", "alt"]])
    for name in ("../../.bashrc", "/etc/passwd", ".hidden", "a/b.vtu", ""):
        with pytest.raises(plain.PlainDataError):
            MESH_FILES.from_plain({name: b"x"})
    assert MESH_FILES.from_plain({"suction.msh": b"x"}) == {"suction.msh": b"x"}
