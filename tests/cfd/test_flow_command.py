"""``reedsim flow`` in process (docs/cli.md)."""

import json

import pytest

from reedsim.cli import main


def test_flow_json_and_files(tmp_path, capsys):
    code = main(["flow", "--section", "planar", "--lifts", "0.0005,0.001", "--json",
                 "--out", str(tmp_path)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("lifts_m", "effective_flow_area_m2", "effective_force_area_m2", "cd", "cf",
                "backend", "section", "reynolds_number"):
        assert key in data
    assert data["lifts_m"] == [0.0, 0.0005, 0.001]
    assert data["backend"] == "potential" and data["reynolds_number"] is None
    assert (tmp_path / "flow_suction_potential_planar.csv").exists()
    assert (tmp_path / "flow_suction_potential_planar.json").exists()
    assert any(f.endswith(".vtu") for f in data["files"])


def test_flow_text_and_stop_error(capsys):
    assert main(["flow", "--valve", "discharge", "--lifts", "0.0005"]) == 0
    out = capsys.readouterr().out
    assert "discharge valve, backend potential" in out and "2D -> 3D" in out
    assert main(["flow", "--valve", "discharge", "--lifts", "0.0015"]) == 2
    assert "above the stop" in capsys.readouterr().err


@pytest.mark.parametrize("bad", ["0.001,abc", "-0.001"])
def test_flow_bad_lifts(bad, capsys):
    assert main(["flow", "--lifts", bad]) == 2
    assert "lift" in capsys.readouterr().err
