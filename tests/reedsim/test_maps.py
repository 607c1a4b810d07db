"""Measured-map files and ``reedsim map`` (reedsim/studies/maps.py, reedsim/cli/map.py)."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from reedsim.cli import main
from reedsim.studies.maps import MapFileError, grid, read_map

DATA = Path(__file__).resolve().parents[1] / "data" / "secop_xv72kx"


def test_the_secop_map_reads_with_its_metadata():
    """tests/data/secop_xv72kx/map.csv: Secop datasheet XV7.2KX (2013-05-08), 72 points."""
    m = read_map(DATA / "map.csv")
    assert len(m.points) == 72
    assert m.convention == "cecomaf"
    assert m.displacement_m3 == pytest.approx(7.48e-6, rel=1e-12)
    p = m.points[0]
    assert (p.evaporating_temperature_k, p.condensing_temperature_k) == (
        pytest.approx(238.15), pytest.approx(308.15))
    assert p.speed_hz == pytest.approx(1000 / 60)
    assert p.measured == {"cooling_capacity_w": 24.0, "electrical_power_w": 14.0}
    assert p.line == 11


@pytest.mark.parametrize("body, match", [
    ("evaporating_temperature_c,condensing_temperature_c,cooling_capacity_w\n-25,55,x\n",
     r"bad\.csv:2: column cooling_capacity_w: 'x' is not a number"),
    ("evaporating_temperature_c,cooling_capacity_w\n-25,40\n", "missing column"),
    ("evaporating_temperature_c,condensing_temperature_c,colour\n-25,55,red\n",
     "unknown column"),
    ("evaporating_temperature_c,condensing_temperature_c\n-25,55\n30,20\n",
     r"bad\.csv:3: condensing_temperature_c 20 is not above"),
    ("evaporating_temperature_c,condensing_temperature_c,electrical_power_w\n-25,55,-3\n",
     r"bad\.csv:2: column electrical_power_w.*expected a number > 0"),
    ("# convention = iso\nevaporating_temperature_c,condensing_temperature_c\n-25,55\n",
     r"bad\.csv:1: convention = 'iso'"),
])
def test_bad_rows_name_the_line(tmp_path, body, match):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(MapFileError, match=match):
        read_map(path)


def test_grid_points_and_a_bad_grid():
    pts = grid([-30, -20], [45], [1000, 2000])
    assert len(pts) == 4 and pts[0].speed_hz == pytest.approx(1000 / 60)
    with pytest.raises(MapFileError.__mro__[1], match="not above"):
        grid([50], [45])


def test_grid_text_takes_ranges_lists_and_one_value_and_names_its_own_errors():
    from reedsim.cli.map import parse_grid
    from reedsim.studies.parameters import StudyError

    assert parse_grid("te=-23.3;tc=45,55;rpm=1800:3000:3") == (
        [-23.3], [45.0, 55.0], [1800.0, 2400.0, 3000.0])
    for text, words in (("te=-23.3;tc=abc", "--grid 'te=-23.3;tc=abc', tc: 'abc' is not"),
                        ("te=1:2;tc=3", "te: expected START:STOP:N"),
                        ("te=1:1:3;tc=2", "te: empty range")):
        with pytest.raises(StudyError) as err:
            parse_grid(text)
        assert words in str(err.value) and "--vary" not in str(err.value)


def test_map_command_shows_measured_values_beside_predictions(tmp_path):
    """Two speeds at the default case's point (one property table): the table has the
    prediction, the measured value and (model - measured) / measured."""
    csv = tmp_path / "m.csv"
    csv.write_text("# convention = ashrae_lbp\n"
                   "speed_rpm,evaporating_temperature_c,condensing_temperature_c,"
                   "cooling_capacity_w,electrical_power_w\n"
                   "3000,-23.3,54.4,110,65\n2400,-23.3,54.4,90,52\n")
    out = tmp_path / "out"
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["map", "--points", str(csv), "--workers", "1", "--no-progress",
                     "--json", "--out", str(out)])
    assert code == 0
    data = json.loads(buf.getvalue())
    rows = data["rows"]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    r = rows[0]
    assert r["rating_convention"] == "ashrae_lbp"
    assert r["cooling_capacity_w_error_percent"] == pytest.approx(
        100 * (r["cooling_capacity_w"] - 110) / 110, rel=1e-12)
    assert r["measured_cop"] == pytest.approx(110 / 65)
    # less speed, less capacity: the map runs each point at its own speed
    assert rows[1]["cooling_capacity_w"] < rows[0]["cooling_capacity_w"]
    assert {p.name for p in out.iterdir()} >= {"map.csv", "map.json", "map.png"}
    assert (out / "map.png").stat().st_size > 10_000


class _ReversedExecutor:
    """Another executor shape: claims many workers, not in-process, and runs the chains
    in reverse order (as a cluster may finish them in any order)."""

    workers = 5
    in_process = False

    def run(self, chains, on_done, *, start=None, chained=True):
        from reedsim.studies.execute import SerialExecutor

        if isinstance(start, list):   # one warm start per chain: reversed with the chains
            start = start[::-1]
        SerialExecutor().run(list(chains)[::-1], on_done, start=start, chained=chained)


def test_map_numbers_do_not_depend_on_the_executor_or_its_workers():
    """Fixed chains from the reference point's solution (reedsim/studies/maps.py): the same
    map on one in-process worker and on a 5-worker executor that runs the chains in
    reverse order gives the same numbers to the last bit (same revolutions from the same
    warm starts), although the warm starts matter at the periodic tolerance."""
    from reedsim.case import load
    from reedsim.studies.execute import SerialExecutor
    from reedsim.studies.maps import CHAIN_POINTS, chains, reference_index, run_map
    from reedsim.studies.study import Study

    points = grid([-23.3], [54.4], [1800, 2100, 2400, 2700, 3000, 3300])
    assert chains(points, 1) == chains(points, 7, in_process=True)
    assert all(len(c) <= CHAIN_POINTS for c in chains(points))
    assert reference_index(points) == 2            # 2400 rpm: nearest the middle speed
    case = load(None)
    a = run_map(Study(case, executor=SerialExecutor()), points).rows()
    b = run_map(Study(case, executor=_ReversedExecutor()), points).rows()
    for q in ("cooling_capacity_w", "electrical_power_w", "cycles_to_converge"):
        assert [r[q] for r in a] == [r[q] for r in b], q
