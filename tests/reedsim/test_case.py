"""Case file: defaults, freezing, hashing and one clear error per bad input."""

import dataclasses

import pytest

from reedsim import case as casemod
from reedsim.case import CaseError
from reedsim.cli import main


def test_default_case_loads_and_is_frozen():
    case = casemod.load()
    assert case.operating_point.refrigerant == "R600a"
    assert case.suction_valve.stop_lift_m is None  # optional key absent: no stop
    assert case.discharge_valve.stop_lift_m == pytest.approx(1e-3, rel=0, abs=0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.compressor.bore_m = 1.0
    with pytest.raises(TypeError):
        case.data["compressor"]["bore_m"] = 1.0


def test_flow_shorthand_and_table_are_the_same_case():
    a = casemod.load().replace({"suction_valve.flow.backend": "potential"})
    assert a.suction_valve.flow.backend == "potential"
    raw = casemod.load().to_dict()
    raw["suction_valve"]["flow"] = "potential"
    b = casemod.from_dict(raw)
    assert a.hash() == b.hash()


def test_hash_ignores_comments_and_order_but_not_values():
    case = casemod.load()
    same = casemod.from_text("# a comment\n" + casemod.default_case_text())
    assert case.hash() == same.hash()
    assert case.replace({"operating_point.speed_hz": 60.0}).hash() != case.hash()
    assert (case.replace({"operating_point.speed_hz": 60.0}).hash(("suction_valve",))
            == case.hash(("suction_valve",)))


BAD = [
    ({"compressor.bore_m": "big"}, "compressor.bore_m", "expected a number > 0"),
    ({"compressor.bore_m": -0.02}, "compressor.bore_m", "expected a number > 0"),
    ({"compressor.stroke_m": None}, "compressor.stroke_m", "missing key"),
    ({"operating_point.refrigerant": "R9999"}, "operating_point.refrigerant",
     "unknown refrigerant"),
    ({"discharge_valve.stop_lift_m": 0.0}, "discharge_valve.stop_lift_m", "stop above the seat"),
    ({"discharge_valve.stop_lift_m": -1e-3}, "discharge_valve.stop_lift_m", "stop above the seat"),
    ({"suction_valve.reed.shape": "oval"}, "suction_valve.reed.shape", "expected one of"),
    ({"suction_valve.damping_ratio": -0.1}, "suction_valve.damping_ratio", ">= 0"),
    ({"suction_valve.seat_restitution": 1.5}, "suction_valve.seat_restitution", "[0, 1]"),
    ({"suction_valve.port.diameter_m": 0.02}, "suction_valve.port.diameter_m", "narrower"),
    ({"suction_valve.port.center_from_clamp_m": 0.0199}, "center_from_clamp_m", "under the reed"),
    ({"operating_point.condensing_temperature_k": 240.0}, "condensing_temperature_k", "above"),
    ({"suction_valve.reed.shape": "file"}, "suction_valve.reed.file", "missing key"),
    ({"suction_valve.reed.shape": "file", "suction_valve.reed.file": "nope.step"},
     "suction_valve.reed.file", "file not found"),
    ({"solver.max_cycles": 2.5}, "solver.max_cycles", "integer"),
    ({"compressor.bore_m": float("nan")}, "compressor.bore_m", "finite"),
]


@pytest.mark.parametrize(("changes", "where", "what"), BAD)
def test_bad_values_name_the_key(changes, where, what):
    with pytest.raises(CaseError) as info:
        casemod.load().replace(changes)
    assert where in str(info.value) and what in str(info.value)


def test_unknown_key_and_section():
    raw = casemod.load().to_dict()
    raw["suction_valve"]["reed"]["widht_m"] = 0.01
    with pytest.raises(CaseError, match=r"suction_valve\.reed\.widht_m: unknown key"):
        casemod.from_dict(raw)
    raw = casemod.load().to_dict()
    raw["compresor"] = {}
    with pytest.raises(CaseError, match="compresor: unknown section"):
        casemod.from_dict(raw)


def test_missing_section_and_broken_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[operating_point\nrefrigerant = 'R600a'\n")
    with pytest.raises(CaseError, match="not valid TOML"):
        casemod.load(bad)
    bad.write_text("[operating_point]\nrefrigerant = 'R600a'\n")
    with pytest.raises(CaseError, match="missing"):
        casemod.load(bad)


def test_cli_case_show_and_check(tmp_path, capsys):
    assert main(["case", "show"]) == 0
    shown = capsys.readouterr().out
    assert "[operating_point]" in shown and "#" in shown
    path = tmp_path / "c.toml"
    path.write_text(shown)
    assert main(["case", "check", str(path)]) == 0
    path.write_text(shown.replace("bore_m = 0.0240", "bore_m = -1.0"))
    assert main(["case", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "compressor.bore_m" in err and "Traceback" not in err and err.count("\n") == 1


def test_cli_missing_file_exits_2(capsys):
    assert main(["case", "check", "/no/such/case.toml"]) == 2
    assert "case file not found" in capsys.readouterr().err
