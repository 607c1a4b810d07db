"""``reedsim mesh``, ``modal`` and ``flow`` on a CAD-defined reed (STEP and DXF).

Before the one-translation change, ``reedsim flow`` read the reed width from the case, which
has none for ``shape = "file"``, and crashed with a TypeError. Every command now runs the
pipeline's own stages, so each must agree with the pipeline on the same case.

Reference: the sample reed of tests/data/cad/README.md, a tongue 9 mm wide, planform area
15.5 x 9 + pi 4.5^2 / 2 - pi 1^2 = 168.1670 mm^2 (rivet hole included).
"""

from __future__ import annotations

import json

import pytest

from reedsim.case import load
from reedsim.cli import main
from reedsim.pipeline import flow_stage, geometry_stage, plate_models
from tests.integration.cases import DATA, write_case

CAD_REEDS = {"step": DATA / "cad" / "reed.step", "dxf": DATA / "cad" / "reed.dxf"}
AREA_MM2 = 15.5 * 9 + 3.141592653589793 * 4.5**2 / 2 - 3.141592653589793 * 1.0**2


@pytest.fixture(params=sorted(CAD_REEDS))
def cad_case(request, tmp_path):
    return write_case(tmp_path / f"{request.param}.toml", suction_file=CAD_REEDS[request.param])


def _json(capsys, argv) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_mesh_command_reads_the_cad_reed(cad_case, capsys):
    out = _json(capsys, ["mesh", str(cad_case), "--valve", "suction", "--json"])
    s = out["suction_valve"]
    # the exact planform, to the polygon sampling of the tip arc (geometry tolerance 1e-4)
    assert s["geometry_area_m2"] * 1e6 == pytest.approx(AREA_MM2, rel=1e-4)
    assert s["width_m"] == pytest.approx(9e-3, rel=1e-12)


def test_flow_command_takes_the_width_from_the_geometry(cad_case, capsys):
    lifts = "0.0005,0.001"
    out = _json(capsys, ["flow", str(cad_case), "--valve", "suction", "--backend", "potential",
                         "--lifts", lifts, "--json"])
    assert out["reed_width_m"] == pytest.approx(9e-3, rel=1e-12)
    # the command and the pipeline's flow stage are one function: identical tables
    case = load(cad_case)
    from reedsim.case.settings import flow_settings

    geometries = geometry_stage(case, valves=("suction",))
    settings = flow_settings(case, "suction", reed_width_m=geometries.valves["suction"].width_m,
                             backend="potential", lifts_m=(5e-4, 1e-3))
    table = flow_stage(case, geometries, settings={"suction": settings}).valves["suction"].table
    assert out["effective_flow_area_m2"] == table.to_dict()["effective_flow_area_m2"]


def test_modal_command_matches_the_pipeline(cad_case, capsys):
    out = _json(capsys, ["modal", str(cad_case), "--valve", "suction", "--json"])
    model = plate_models(load(cad_case), ("suction",))["suction"]
    assert out["suction_valve"]["frequencies_hz"] == pytest.approx(
        [m.frequency_hz for m in model.modes], rel=1e-12)
