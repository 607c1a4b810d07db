"""Bad input end to end: exit code 2, one clear message, no partial output left behind."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.integration.cases import write_case
from tests.integration.conftest import run_cli


def _setup_missing_cad(tmp: Path):
    return write_case(tmp / "case.toml", suction_file=tmp / "nope.step"), tmp / "out", \
        "nope.step"


def _setup_broken_cad(tmp: Path):
    bad = tmp / "broken.step"
    bad.write_text("ISO-10303-21;\nHEADER;\nthis is not a STEP file\n")
    return write_case(tmp / "case.toml", suction_file=bad), tmp / "out", "broken.step"


def _setup_invalid_case(tmp: Path):
    case = write_case(tmp / "case.toml", speed_hz=-50.0)
    return case, tmp / "out", "speed_hz"


def _setup_unwritable_out(tmp: Path):
    blocker = tmp / "a-file"
    blocker.write_text("not a folder\n")
    return write_case(tmp / "case.toml"), blocker / "out", "cannot write"


def _setup_foreign_folder(tmp: Path):
    out = tmp / "out"
    out.mkdir()
    (out / "thesis.tex").write_text("precious\n")
    return write_case(tmp / "case.toml"), out, "not an earlier reedsim run output"


def _setup_users_file_in_earlier_output(tmp: Path):
    """An earlier reedsim output (manifest) to which the user added NOTES.txt (issue 17)."""
    import json

    out = tmp / "out"
    out.mkdir()
    (out / "report.html").write_text("earlier\n")
    (out / ".reedsim-run").write_text(json.dumps({"reedsim": "x", "files": ["report.html"]}))
    (out / "NOTES.txt").write_text("my notes\n")
    return write_case(tmp / "case.toml"), out, "NOTES.txt); move them away"


CASES = {"missing CAD file": _setup_missing_cad, "broken CAD file": _setup_broken_cad,
         "user's file in an earlier output": _setup_users_file_in_earlier_output,
         "invalid case": _setup_invalid_case, "unwritable output folder": _setup_unwritable_out,
         "foreign output folder": _setup_foreign_folder}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_exits_2_with_one_message_and_no_output(name, tmp_path, stage_cache):
    case, out, words = CASES[name](tmp_path)
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    run = run_cli(case, out, stage_cache, "--no-figures")
    assert run.code == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith("reedsim run: error:") and words in lines[0], lines[0]
    assert "Traceback" not in run.stderr
    after = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    assert after == before        # nothing created, nothing changed (no staging folder left)


def test_no_rendering_fails_cleanly(cold_run, coarse_case, tmp_path, monkeypatch):
    """A drawing that comes back as one flat colour (a broken canvas) stops the run with one
    message pointing at --no-figures; nothing is written."""
    import shutil

    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    cache = tmp_path / "cache"
    for stage in ("geometry", "mesh", "modes", "flow"):        # renders are not cached here
        shutil.copytree(cold_run.cache / stage, cache / stage)
    monkeypatch.setattr(FigureCanvasAgg, "buffer_rgba",
                        lambda self: np.full((300, 400, 4), 255, np.uint8))
    # the valve figures are drawn here, not in the drawing process (which would not see the
    # patched canvas; a broken canvas there fails the child, and the run draws them here:
    # tests/reedsim/test_run_overlap.py)
    monkeypatch.setattr("reedsim.report.draw.start", lambda *args, **kwargs: None)
    out = tmp_path / "out"
    run = run_cli(coarse_case, out, cache)
    assert run.code == 2
    lines = [x for x in run.stderr.splitlines() if x.startswith("reedsim run: error:")]
    assert len(lines) == 1 and "--no-figures" in lines[0] and "empty picture" in lines[0]
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if ".staging-" in p.name]
