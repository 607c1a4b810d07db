"""``reedsim modal`` in-process (STYLE.md): JSON keys of the issue, text table, --out, errors."""

from __future__ import annotations

import json

import meshio
import numpy as np
import pytest

from reedsim.cli import main

JSON_LISTS = ("frequencies_hz", "mode_types", "phi_port", "gamma_port", "eta_port",
              "modal_mass_kg", "modal_stiffness_n_per_m")


def test_modal_json_has_the_mode_table(capsys):
    assert main(["modal", "--valve", "discharge", "--modes", "4", "--element", "argyris",
                 "--json"]) == 0
    report = json.loads(capsys.readouterr().out)["discharge_valve"]
    for key in JSON_LISTS:
        assert len(report[key]) == 4, key
    for key in ("static_stiffness_point_n_per_m", "static_stiffness_port_n_per_m", "ndofs",
                "element"):
        assert key in report
    assert report["element"] == "argyris"
    torsion = [i for i, t in enumerate(report["mode_types"]) if t == "torsion"]
    assert torsion and all(report["modal_mass_kg"][i] is None for i in torsion)
    # first mode of the default discharge tongue against Euler-Bernoulli theory for the
    # equal-area rectangle (rom's "beam" structure): the plate is a few per cent stiffer
    # (plate action, the true tip shape), so 5 % is the bound
    from reedsim.case import load
    from reedsim.pipeline import build

    beam = build.valve_from_case(load(), "discharge").modes[0].frequency_hz
    assert report["frequencies_hz"][0] == pytest.approx(beam, rel=0.05)


def test_modal_text_and_vtu(capsys, tmp_path):
    assert main(["modal", "--valve", "suction", "--modes", "2", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "suction_valve: plate FEM (morley" in text and "k_1/eta_1" in text  # case default
    vtu = meshio.read(tmp_path / "suction_valve_modes.vtu")
    w = vtu.point_data["mode_1"]
    assert w.shape == (len(vtu.points),) and np.abs(w).max() > 0
    assert vtu.point_data["static_port"].max() >= 1.0 - 1e-9  # per metre of lift at the port


def test_modal_bad_mode_count_is_a_clean_error(capsys):
    assert main(["modal", "--modes", "0"]) == 2
    assert "n_modes" in capsys.readouterr().err
