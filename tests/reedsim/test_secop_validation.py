"""Validation on a measured map: the Secop XV7.2KX case calibrated on 8 of its 72 points
predicts the others (docs/calibration.md, "Validation").

Reference: tests/data/secop_xv72kx/map.csv, Secop datasheet XV7.2KX (2013-05-08) as
transcribed in the public repository sagarkhushalraozade/AirEnergy (xv72.m); CECOMAF rating.
tests/data/secop_xv72kx/calibrated.toml is the output of the command in
tests/data/secop_xv72kx/README.md (fit rows 1,22,31,35,40,52,57,71). Here a spread of
points the fit did not use is predicted again with the calibrated case; the tolerances are
the issue's targets for the mean (5 % capacity, 7 % power) and 1.5x the largest error the
full validation measured for single points (docs/calibration.md).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from reedsim.case import load
from reedsim.studies import maps
from reedsim.studies.study import Study

DATA = Path(__file__).resolve().parents[1] / "data" / "secop_xv72kx"
FIT_ROWS = (1, 22, 31, 35, 40, 52, 57, 71)
#: not fitted: lowest and highest evaporating temperature at each speed and a middle one
CHECK_ROWS = (0, 7, 20, 26, 44, 48, 63, 66)
MAX_POINT_ERROR = {"cooling_capacity_w": 9.0, "electrical_power_w": 8.5}
MEAN_TARGET = {"cooling_capacity_w": 5.0, "electrical_power_w": 7.0}


@pytest.mark.slow
def test_calibrated_secop_case_predicts_points_it_was_not_fitted_to():
    measured = maps.read_map(DATA / "map.csv")
    assert not set(CHECK_ROWS) & set(FIT_ROWS)
    case = load(DATA / "calibrated.toml")
    assert case.get("rating.convention") == "cecomaf"
    points = [measured.points[i] for i in CHECK_ROWS]
    table = maps.run_map(Study(case), points)
    assert table.failed == 0
    for q, limit in MAX_POINT_ERROR.items():
        e = table.errors(q)
        assert e["points"] == len(CHECK_ROWS)
        assert e["mean_abs_percent"] <= MEAN_TARGET[q], (q, e)
        assert e["max_abs_percent"] <= limit, (q, e)
