"""End to end with the suction reed read from a STEP file (tests/data/cad/reed.step)."""

from __future__ import annotations

import json
import math

import pytest

from tests.integration.cases import EXPECTED, STEP_REED, write_case
from tests.integration.conftest import run_cli
from tests.integration.test_end_to_end import EXPECTED_FILES, PIN_RTOL

#: tests/data/cad/README.md: 15.5 x 9 + pi 4.5^2 / 2 - pi 1^2 mm^2 (tongue with a rivet hole)
STEP_AREA_M2 = (15.5 * 9 + math.pi * 4.5**2 / 2 - math.pi * 1.0**2) * 1e-6


@pytest.fixture(scope="module")
def step_run(work, stage_cache, cold_run):
    case = write_case(work / "step.toml", suction_file=STEP_REED)
    run = run_cli(case, work / "step", stage_cache)
    assert run.code == 0, run.stderr
    return run


@pytest.mark.slow
def test_step_reed_end_to_end(step_run, cold_run):
    written = {str(p.relative_to(step_run.out)) for p in step_run.out.rglob("*") if p.is_file()}
    assert EXPECTED_FILES <= written
    res = step_run.results
    geo = res["valves"]["suction"]["geometry"]
    assert geo["source_file"].endswith("reed.step") and geo["source_unit"] == "mm"
    # exact lines and arcs in the file: the area to the polygon sampling of the arcs (1e-4)
    assert geo["area_m2"] == pytest.approx(STEP_AREA_M2, rel=1e-4)
    # a CAD reed has no beam model: both routes use the plate FEM for it
    assert res["routes"]["analytic"]["valves"]["suction"].startswith("plate FEM")
    # the discharge valve did not change: its stages came from the cache
    for stage in ("geometry", "mesh", "modes", "flow"):
        assert step_run.stage(stage)["items"]["discharge"] == "hit"


@pytest.mark.slow
@pytest.mark.pin
def test_step_reed_pins(step_run):
    res = step_run.results
    pins = json.loads(EXPECTED.read_text())["coarse_step"]
    for route in ("computed", "analytic"):
        for key in ("eer_btu_per_wh", "mass_flow_kg_s"):
            assert res["routes"][route]["summary"][key] == pytest.approx(
                pins[route][key], rel=PIN_RTOL), (route, key)


@pytest.mark.slow
def test_rivet_hole_changes_the_first_mode_little(step_run, cold_run):
    """The STEP reed is the default tongue plus a 1 mm rivet hole 3 mm from the clamp. It takes
    1.9 % of the area but 2/9 of the section width over 2 mm next to the root, where the
    bending moment is largest: stiffness drops more than mass, so f1 drops, by a few per cent
    (4.5 % measured), certainly less than 10 %."""
    f_step = step_run.results["valves"]["suction"]["structure"]["frequencies_hz"][0]
    f_tongue = cold_run.results["valves"]["suction"]["structure"]["frequencies_hz"][0]
    assert 0.90 * f_tongue < f_step < f_tongue
