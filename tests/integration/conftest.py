"""Shared end-to-end runs: the default case at coarse settings, cold, then warm.

Every run goes through the command line in-process (``main(["run", ...])``), with a stage cache
in a temporary folder (``--cache``), so the runs never read a user's stage cache; the property
tables of ``rom`` go to the session's temporary ``$REEDSIM_CACHE_DIR`` (tests/conftest.py).
"""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import pytest

from reedsim.cli import main
from tests.integration.cases import write_case


@dataclass
class Run:
    """One ``reedsim run``: exit code, captured streams, output folder and results.json."""

    code: int
    stdout: str
    stderr: str
    out: Path
    cache: Path

    @property
    def results(self) -> dict:
        return json.loads((self.out / "results.json").read_text(encoding="utf-8"))

    def stage(self, name: str) -> dict:
        return next(s for s in self.results["provenance"]["stages"] if s["name"] == name)


def run_cli(case: Path | None, out: Path, cache: Path, *extra: str) -> Run:
    argv = ["run"] + ([str(case)] if case is not None else []) + [
        "--out", str(out), "--cache", str(cache), *extra]
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        code = main(argv)
    return Run(code, so.getvalue(), se.getvalue(), out, cache)


@pytest.fixture(scope="session")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("integration")


@pytest.fixture(scope="session")
def stage_cache(work) -> Path:
    return work / "stage-cache"


@pytest.fixture(scope="session")
def coarse_case(work) -> Path:
    return write_case(work / "coarse.toml")


@pytest.fixture(scope="session")
def cold_run(coarse_case, work, stage_cache) -> Run:
    """The coarse default case with an empty stage cache."""
    run = run_cli(coarse_case, work / "cold", stage_cache)
    assert run.code == 0, run.stderr
    return run


@pytest.fixture(scope="session")
def warm_run(cold_run, work, stage_cache) -> Run:
    """The same case with only speed_hz changed, on the cache the cold run filled."""
    case = write_case(work / "coarse_45hz.toml", speed_hz=45.0)
    run = run_cli(case, work / "warm", stage_cache)
    assert run.code == 0, run.stderr
    return run
