"""`reedsim cycle` in-process: JSON keys, traces, and bad input (exit 2, one line)."""

import json

import pytest

from reedsim.cli import main

KEYS = ["eer_btu_per_wh", "cop", "cooling_capacity_w", "mass_flow_kg_s", "indicated_power_w",
        "shaft_power_w", "volumetric_efficiency", "isentropic_efficiency", "cycles_to_converge",
        "periodic_tolerance", "mass_balance_error"]
VALVE_KEYS = ["openings_per_cycle", "flutter_oscillations", "open_angle_deg", "close_angle_deg",
              "peak_lift_m", "seat_impact_velocity_m_s", "stop_impact_velocity_m_s",
              "valve_loss_w", "backflow_kg"]


def test_cycle_json_and_traces(tmp_path, capsys):
    assert main(["cycle", "--json", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in KEYS:
        assert key in out
    for valve in ("suction", "discharge"):
        for key in VALVE_KEYS:
            assert key in out[valve]
    assert len(out["entitlement"]) == 8
    assert out["suction"]["stop_impact_velocity_m_s"] is None   # no stop on the suction reed
    lines = (tmp_path / "cycle_traces.csv").read_text().splitlines()
    assert lines[0].startswith("crank_angle_deg,volume_m3,pressure_pa")
    assert len(lines) == 1 + 1440
    assert not list(tmp_path.glob("*.tmp"))


def test_cycle_bad_case_exits_2(tmp_path, capsys):
    from reedsim.case import default_case_text

    bad = tmp_path / "bad.toml"
    bad.write_text(default_case_text().replace("stop_lift_m = 0.0010", "stop_lift_m = -0.001"))
    assert main(["cycle", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "discharge_valve.stop_lift_m" in err and "Traceback" not in err


def test_cycle_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["cycle", "--out", str(blocker / "sub"), "--no-entitlement"]) == 2
    assert "not writable" in capsys.readouterr().err


BAD_FILES = [
    ("bore_m = 0.0240", "bore_m = \"wide\"", "compressor.bore_m: expected a number > 0"),
    ("bore_m = 0.0240", "", "compressor.bore_m: missing key"),
    ("stroke_m = 0.0150", "stroke_m = -0.015", "compressor.stroke_m: expected a number > 0"),
    ('refrigerant = "R600a"', 'refrigerant = "R600x"', "unknown refrigerant 'R600x'"),
    ("stop_lift_m = 0.0010", "stop_lift_m = 0.0", "discharge_valve.stop_lift_m: expected a stop"),
    ("speed_hz = 50.0", "speed_hz = 50.0\nspeed_rpm = 3000",
     "operating_point.speed_rpm: unknown key"),
]


def test_cycle_cli_bad_inputs_exit_2_with_one_line(tmp_path, capsys):
    from reedsim.case import default_case_text

    text = default_case_text()
    for i, (old, new, message) in enumerate(BAD_FILES):
        assert old in text
        path = tmp_path / f"bad{i}.toml"
        path.write_text(text.replace(old, new, 1))
        assert main(["cycle", str(path), "--no-entitlement"]) == 2
        err = capsys.readouterr().err
        assert message in err, err
        assert str(path) in err and err.count("\n") == 1 and "Traceback" not in err


def test_identified_structure_reproduces_the_beam_valve(default_case):
    """A valve given by its measured frequency and modal mass (the rig's output) is the same
    valve as the beam model with those values: same cycle."""
    from reedsim.pipeline import build
    from rom.cycle import simulate

    beam = build.valve_from_case(default_case, "suction")
    case = default_case.replace({
        "suction_valve.structure": "identified",
        "suction_valve.identified_natural_frequency_hz": beam.modes[0].frequency_hz,
        "suction_valve.identified_modal_mass_kg": beam.modal_mass_kg})
    ident = build.valve_from_case(case, "suction")
    assert ident.modes[0].gamma_port == pytest.approx(beam.modes[0].gamma_port, rel=1e-12)
    a = simulate(build.cycle_inputs(default_case)).eer_btu_per_wh
    b = simulate(build.cycle_inputs(case)).eer_btu_per_wh
    assert a == pytest.approx(b, rel=1e-4)  # round-off in omega, within the periodic tolerance
    with pytest.raises(ValueError, match="identified_modal_mass_kg"):
        default_case.replace({"suction_valve.structure": "identified",
                              "suction_valve.identified_natural_frequency_hz": 300.0})


def test_cycle_with_plate_structure_and_potential_flow(tmp_path, capsys, default_result):
    """`structure = "plate"` and `flow = "potential"` run the FEM and flow stages (cached)
    and the cycle uses their mode and flow tables (coarse mesh, few lifts). The plate reed is
    the beam reed to a few per cent (docs/fem.md: k_1 439.7 against 421.0 N/m, 348.7 against
    342.6 Hz) and the potential table is close to the analytic one, so the cycle is the
    default (beam, analytic) cycle to within those differences: measured EER -0.15 %, peak
    suction lift -5 %, same flutter count (4); bounds 1 % and 10 %."""
    from reedsim.case import default_case_text

    text = default_case_text().replace(
        'structure = "beam"\nflow = "analytic"\n\n[suction_valve.reed]',
        'structure = "plate"\n\n[suction_valve.reed]')
    text += ("\n[suction_valve.mesh]\nelement_size_m = 0.001\nrefined_size_m = 0.0005\n"
             '\n[suction_valve.flow]\nbackend = "potential"\nlifts = 5\n')
    path = tmp_path / "plate.toml"
    path.write_text(text)
    args = ["cycle", str(path), "--json", "--no-entitlement", "--cache", str(tmp_path / "c")]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    base = default_result
    assert out["suction"]["flutter_oscillations"] == base.suction.flutter_oscillations
    assert out["eer_btu_per_wh"] == pytest.approx(base.eer_btu_per_wh, rel=1e-2)
    assert out["suction"]["peak_lift_m"] == pytest.approx(base.suction.peak_lift_m, rel=0.1)
    assert any((tmp_path / "c").rglob("*.npz"))      # stages were cached
