"""``reedsim calibrate`` (reedsim/studies/calibrate.py): recovery of known parameters from a
synthetic map made by the model itself, and the calibrated case reproducing its residuals.

The synthetic map is the model's own capacity and power at known loss parameters, so the
exact answer is known; the fit must recover it within 1 % (the issue's target; the
remaining error is the cycle's periodic tolerance 2e-5 seen through the Jacobian).
"""

from __future__ import annotations

import io
import json
from contextlib import redirect_stdout

import pytest

from reedsim.case import load
from reedsim.cli import main
from reedsim.pipeline import build
from reedsim.studies import calibrate as cal
from reedsim.studies import maps
from reedsim.studies.parameters import StudyError
from reedsim.studies.study import Study
from rom.cycle import simulate

TRUE = {"compressor.motor_efficiency": 0.86, "compressor.motor_constant_loss_w": 4.0,
        "compressor.clearance_volume_m3": 2.0e-7}
SPEEDS_RPM = (1800.0, 2400.0, 3000.0)   # at the default case's ASHRAE point: one table


def _synthetic_map(tmp_path):
    base = load(None).replace({"solver.periodic_tolerance": cal.FIT_PERIODIC_TOLERANCE})
    points = maps.grid([-23.3], [54.4], list(SPEEDS_RPM))
    table = maps.run_map(Study(base.replace(TRUE)), points)
    assert table.failed == 0
    lines = ["# convention = ashrae_lbp",
             "speed_rpm,evaporating_temperature_c,condensing_temperature_c,"
             "cooling_capacity_w,electrical_power_w"]
    for r in table.rows():
        lines.append(f"{r['speed_rpm']},{r['evaporating_temperature_c']},"
                     f"{r['condensing_temperature_c']},{float(r['cooling_capacity_w'])!r},"
                     f"{float(r['electrical_power_w'])!r}")
    path = tmp_path / "synthetic.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_more_parameters_than_points_is_refused(tmp_path):
    path = tmp_path / "two.csv"
    path.write_text("evaporating_temperature_c,condensing_temperature_c,cooling_capacity_w,"
                    "electrical_power_w\n-23.3,54.4,110,65\n-20,54.4,130,70\n")
    with pytest.raises(StudyError, match="3 parameters but only 2 measured points"):
        cal.check_fit_data(maps.read_map(path), list(maps.read_map(path).points), 3)
    assert main(["calibrate", str(path), "--out", str(tmp_path / "c.toml"), "--parameters",
                 "motor_efficiency,motor_constant_loss,clearance_volume", "--workers", "1",
                 "--no-progress"]) == 2
    assert not (tmp_path / "c.toml").exists()


def test_unknown_parameter_names_the_known_ones():
    with pytest.raises(StudyError, match="known: motor_efficiency"):
        cal.parse_parameters("motor_magic", load(None))


@pytest.mark.slow
def test_calibration_recovers_known_parameters_and_reproduces_its_residuals(tmp_path):
    path = _synthetic_map(tmp_path)
    out = tmp_path / "calibrated.toml"
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["calibrate", str(path), "--out", str(out), "--parameters",
                     "motor_efficiency,motor_constant_loss,clearance_volume",
                     "--workers", "1", "--no-progress", "--json"])
    assert code == 0
    rep = json.loads(buf.getvalue())
    fitted = {p["key"]: p for p in rep["parameters"]}
    for key, value in TRUE.items():
        assert fitted[key]["value"] == pytest.approx(value, rel=0.01), key
        assert fitted[key]["at_bound"] is None
    assert rep["rms_percent"] < 0.05

    # the calibrated case file reads back and reproduces the reported residuals
    case = load(out)
    text = out.read_text()
    assert "residuals (model - measured) / measured" in text
    for key in TRUE:
        section, name = key.split(".")
        assert case.get(key) == pytest.approx(fitted[key]["value"], rel=1e-12)
        assert f"{name} = " in text and "calibrated (+-" in text
    for pt in rep["points"]:
        c = case.replace({"operating_point.speed_hz": pt["speed_rpm"] / 60})
        f = simulate(build.cycle_inputs(c)).figures
        for q, res in (("cooling_capacity_w", "cooling_capacity_residual_percent"),
                       ("electrical_power_w", "electrical_power_residual_percent")):
            measured = pt[f"measured_{q}"]
            # warm (fit) and cold (here) starts converge to the same cycle within the
            # periodic tolerance 2e-5: 0.002 percentage points; 5x margin
            assert 100 * (f[q] - measured) / measured == pytest.approx(pt[res], abs=0.01)


def test_uncertainty_is_the_linear_least_squares_covariance_in_physical_units():
    """cov = s^2 (J^T J)^-1 with J in the parameters' units (Bard, Nonlinear Parameter
    Estimation, 1974, ch. 7): computed in unit coordinates and rescaled, it must equal the
    direct formula even when the columns differ by ten orders of magnitude (clearance in
    m3 beside a loss in W), where an SVD pseudo-inverse of the physical J^T J would cut
    the small direction."""
    import numpy as np

    params = [cal.CalibrationParameter("a", "x.a", 0.0, 1.0, ""),
              cal.CalibrationParameter("b", "x.b", 0.0, 40.0, ""),
              cal.CalibrationParameter("c", "x.c", 0.0, 4e-7, "")]
    rng = np.random.default_rng(1)
    jac_u = rng.normal(size=(16, 3))
    r = 0.01 * rng.normal(size=16)
    _cov, std, corr = cal._covariance(params, jac_u, r)
    jac = jac_u / np.array([1.0, 40.0, 4e-7])
    ref = (r @ r / 13) * np.linalg.inv(jac.T @ jac)
    np.testing.assert_allclose(std, np.sqrt(np.diag(ref)), rtol=1e-9)  # round-off only
    np.testing.assert_allclose(np.diag(corr), 1.0, rtol=1e-12)
