"""``reedsim mesh``, in-process."""

from __future__ import annotations

import json

import meshio

from reedsim.cli import main
from reedsim.pipeline import geometry_stage
from tests.geometry.conftest import CAD, SAMPLE_AREA_M2


def test_mesh_default_case_writes_files_and_json(tmp_path, capsys):
    assert main(["mesh", "--valve", "discharge", "--out", str(tmp_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)["discharge_valve"]
    assert report["min_angle_deg"] > 20 and report["tags"]["clamp"] > 0
    assert report["port_area_m2"] > 0 and report["thickness_m"] == 0.0002
    back = meshio.read(tmp_path / "discharge_valve.msh")
    assert len(back.cells_dict["triangle"]) == report["triangles"]
    assert len(meshio.read(tmp_path / "discharge_valve.vtu").points) == report["nodes"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp files left


def test_mesh_text_output(capsys):
    assert main(["mesh", "--valve", "suction"]) == 0
    out = capsys.readouterr().out
    assert "suction_valve:" in out and "min angle" in out and "port centre node" in out


def test_mesh_cad_case(tmp_path, capsys):
    from reedsim.case import default_case_text

    text = default_case_text().replace(
        '[suction_valve.reed]\nshape = "tongue"',
        f'[suction_valve.reed]\nshape = "file"\nfile = "{CAD / "reed_rotated.dxf"}"\n'
        "clamp_point_1 = [8.660254037844387, 5.0]\nclamp_point_2 = [3.660254037844387, "
        "13.660254037844386]")
    case_file = tmp_path / "case.toml"
    case_file.write_text(text)
    from reedsim.case import load

    g = geometry_stage(load(case_file), valves=("suction",)).valves["suction"]
    assert abs(g.area_m2 / SAMPLE_AREA_M2 - 1) < 1e-9 and g.source_unit == "mm"
    assert main(["mesh", str(case_file), "--valve", "suction", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["suction_valve"]["source_unit"] == "mm"


def test_mesh_bad_cad_is_a_one_line_error(tmp_path, capsys):
    from reedsim.case import default_case_text

    text = default_case_text().replace(
        '[suction_valve.reed]\nshape = "tongue"',
        f'[suction_valve.reed]\nshape = "file"\nfile = "{CAD / "reed.stl"}"')
    case_file = tmp_path / "case.toml"
    case_file.write_text(text)
    assert main(["mesh", str(case_file), "--valve", "suction"]) == 2
    err = capsys.readouterr().err
    assert "reed.stl" in err and "missing units" in err and err.count("\n") == 1
