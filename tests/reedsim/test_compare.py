"""``reedsim compare``: metrics on the model's own output, on a shifted copy, strain-gauge
conversion, and bad measured files.

The comparison metrics are defined in reedsim.measured (RMS error over the measured peak,
event angles of INTERFACES.md "Events", flutter counts); a model compared with itself must
give zeros, a copy shifted by d degrees must give angle differences of d (to the 0.25 deg
grid) and the RMS of x(theta - d) - x(theta) computed here independently.
"""

import json

import numpy as np
import pytest

from reedsim import case as casemod
from reedsim.cli import main
from reedsim.measured import DataFileError, beam_strain_per_lift, compare_lift, read_measured
from reedsim.pipeline import build


@pytest.fixture(scope="module")
def model():
    from rom.cycle import simulate

    return simulate(build.cycle_inputs(casemod.load()))


def _write(path, header, columns, rows):
    lines = [f"# {h}" for h in header] + [",".join(columns)]
    lines += [",".join(f"{v:.10g}" for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_model_against_itself_is_zero(model):
    for name in ("suction", "discharge"):
        x = getattr(model, f"{name}_lift_m")
        m = compare_lift(model.theta_deg, x, model.theta_deg, x)
        assert m["rms_lift_error_fraction"] == 0.0
        assert m["open_angle_difference_deg"] == 0.0
        assert m["close_angle_difference_deg"] == 0.0
        assert m["flutter_difference"] == 0


def test_shifted_trace(model):
    th, x = model.theta_deg, model.suction_lift_m
    shift = 5.0
    m = compare_lift(th, x, th + shift, x)  # measured = model delayed by 5 deg
    assert m["open_angle_difference_deg"] == pytest.approx(shift, abs=0.25)  # grid step
    assert m["close_angle_difference_deg"] == pytest.approx(shift, abs=0.25)
    assert m["flutter_difference"] == 0
    # independent RMS: model at theta - shift minus model at theta, on the measured angles
    grid = np.mod(th + shift, 360.0)
    model_at = np.interp(grid, th, x, period=360.0)
    expected = np.sqrt(np.mean((x - model_at) ** 2)) / x.max()
    assert m["rms_lift_error_fraction"] == pytest.approx(expected, rel=1e-9)
    assert m["rms_lift_error_fraction"] > 0.05


def test_beam_strain_per_lift_against_the_deflection_curve():
    # cantilever, point force at a: w(x) = F x^2 (3a - x) / (6 E I); eps = (h/2) w''
    a, h, s = 0.0155, 1.5e-4, 0.004
    xs = np.linspace(0, a, 20001)
    w = xs**2 * (3 * a - xs) / 6.0  # F / (E I) = 1
    w2 = np.gradient(np.gradient(w, xs), xs)
    eps = 0.5 * h * np.interp(s, xs, w2)
    expected = eps / w[-1]
    # second differences of a cubic on a fine grid: 1e-6 relative
    assert beam_strain_per_lift(gauge_from_clamp_m=s, port_center_m=a, thickness_m=h) == \
        pytest.approx(expected, rel=1e-6)
    with pytest.raises(DataFileError, match="between the clamp and the port"):
        beam_strain_per_lift(gauge_from_clamp_m=0.02, port_center_m=a, thickness_m=h)


def test_cli_self_compare_strain_and_operating_points(model, tmp_path, capsys):
    th = model.theta_deg
    lift = _write(tmp_path / "lift.csv", ["measured in-compressor lifts"],
                  ["crank_angle_deg", "suction_lift_mm", "discharge_lift_mm"],
                  np.column_stack([th, model.suction_lift_m * 1e3,
                                   model.discharge_lift_m * 1e3]))
    case = casemod.load()
    per = beam_strain_per_lift(gauge_from_clamp_m=0.003,
                               port_center_m=case.suction_valve.port.center_from_clamp_m,
                               thickness_m=case.suction_valve.reed.thickness_m)
    strain = _write(tmp_path / "gauge.csv",
                    ["valve = suction", "gauge_position_m = [0.003, 0.0]"],
                    ["crank_angle_deg", "strain_ue"],
                    np.column_stack([th, model.suction_lift_m * per * 1e6]))
    other = _write(tmp_path / "slow.csv", ["operating_point.speed_hz = 45.0"],
                   ["crank_angle_deg", "suction_lift_m"],
                   np.column_stack([th, model.suction_lift_m]))
    out = tmp_path / "report"
    code = main(["compare", str(lift), str(strain), str(other), "--json", "--out", str(out)])
    assert code == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["valve"] for r in rows] == ["suction", "discharge", "suction", "suction"]
    for r in rows[:3]:
        assert r["rms_lift_error_fraction"] == pytest.approx(0.0, abs=1e-8)  # CSV rounding
        assert r["open_angle_difference_deg"] == 0.0
        assert r["flutter_difference"] == 0
    assert rows[2]["source"].startswith("strain (beam")
    # another operating point: another model, so the same trace no longer matches
    assert rows[3]["case_hash"] != rows[0]["case_hash"]
    assert rows[3]["rms_lift_error_fraction"] > 1e-3
    assert (out / "compare_table.csv").read_text().count("\n") == 5
    pngs = sorted(out.glob("compare_*.png"))
    assert len(pngs) == 4 and all(p.stat().st_size > 10000 for p in pngs)
    assert "![overlay]" in (out / "compare_report.md").read_text()


@pytest.mark.parametrize(("text", "message"), [
    ("crank_angle_deg,volts\n0,1\n", "no lift or strain column"),
    ("volts,suction_lift_mm\n0,1\n", "missing column.*crank_angle_deg"),
    ("crank_angle,suction_lift_mm\n0,1\n", "no unit in the name"),
    ("crank_angle_deg,suction_lift_furlong\n0,1\n", "unknown unit"),
    ("crank_angle_deg,suction_lift_mm\n0,1\n2,nan\n", "row 3"),
    ("crank_angle_deg,suction_lift_mm\n0,1\n2,x\n", "row 3.*not a number"),
    ("crank_angle_deg,suction_lift_mm\n0,1\n2,1\n1,1\n", "row 4.*not increasing"),
    ("crank_angle_deg,suction_lift_mm\n0,1\n2,1\n", "at least 16 rows"),
])
def test_bad_csv_is_named(tmp_path, capsys, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    assert main(["compare", str(path)]) == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err
    import re

    assert re.search(message, err), err


def test_reader_converts_units(tmp_path):
    path = _write(tmp_path / "u.csv", ["label = run 7"], ["time_ms", "lift_um", "dp_kpa"],
                  [[0, 100, 1.5], [1, 200, 2.5]])
    d = read_measured(path)
    assert d["time_s"] == pytest.approx([0, 1e-3], abs=1e-15)
    assert d["lift_m"] == pytest.approx([1e-4, 2e-4], rel=1e-12)
    assert d["dp_pa"] == pytest.approx([1500, 2500], rel=1e-12)
    assert d.metadata["label"] == "run 7"
