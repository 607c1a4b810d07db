"""``reedsim run`` on a compressor that does not pump: the report is written, results.json
says ``"status": "not_pumping"`` with the reason, and the exit code is 3 (issue 17)."""

from __future__ import annotations

import re

from reedsim.pipeline.status import EXIT_NOT_PUMPING
from tests.integration.cases import case_text
from tests.integration.conftest import run_cli


def test_cold_run_is_ok(cold_run):
    assert cold_run.results["status"] == "ok" and cold_run.results["status_reason"] is None
    assert all(r["status"] == "ok" for r in cold_run.results["routes"].values())


def test_a_two_metre_reed_run_ends_with_exit_3(work, stage_cache, tmp_path, cold_run):
    text = case_text()
    text, n = re.subn(r"(?m)^free_length_m = 0.0200.*$", "free_length_m = 2.0", text, count=1)
    assert n == 1
    # a mesh the 2 m reed can afford (coarse away from the clamp and the port)
    text, n = re.subn(r"(?s)(\[suction_valve.mesh\]\n)element_size_m = [^\n]*\n",
                      r"\1element_size_m = 0.02\n", text, count=1)
    assert n == 1
    case = tmp_path / "long_reed.toml"
    case.write_text(text, encoding="utf-8")
    run = run_cli(case, tmp_path / "out", stage_cache, "--no-figures")
    assert run.code == EXIT_NOT_PUMPING == 3, run.stderr
    assert run.results["status"] == "not_pumping"
    assert "does not pump" in run.stderr and run.results["status_reason"] in run.stderr
    assert "Traceback" not in run.stderr
    assert (tmp_path / "out" / "report.html").is_file()     # what was computed is kept
