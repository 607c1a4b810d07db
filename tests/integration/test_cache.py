"""Stage cache: reuse after an operating-point change, and corrupt entries recomputed."""

from __future__ import annotations

import logging
import pickle

import pytest

from reedsim.pipeline.cache import StageCache, stage_key
from tests.integration.conftest import run_cli

CACHED_STAGES = ("geometry", "mesh", "modes", "flow")


def test_speed_change_reuses_geometry_fem_and_flow(cold_run, warm_run):
    for stage in CACHED_STAGES:
        cold, warm = cold_run.stage(stage), warm_run.stage(stage)
        assert warm["cache"] == "hit", stage
        assert warm["keys"] == cold["keys"], stage
    # the renders of meshes and modes and the mesh files come from the cache too
    report = warm_run.stage("report")
    assert report["items"] and set(report["items"].values()) == {"hit"}
    assert warm_run.results["case_hash"] != cold_run.results["case_hash"]
    # the cycle did run again: 45 Hz instead of 50 Hz pumps about 10 % less
    ratio = (warm_run.results["summary"]["mass_flow_kg_s"]
             / cold_run.results["summary"]["mass_flow_kg_s"])
    assert 0.85 < ratio < 0.95


def test_corrupt_entry_is_recomputed_with_a_warning(warm_run, work, caplog):
    key = warm_run.stage("modes")["keys"]["suction"]
    path = warm_run.cache / "modes" / f"{key}.pkl"
    assert path.is_file()
    path.write_bytes(path.read_bytes()[:200])          # a truncated entry
    case = work / "coarse_45hz.toml"
    with caplog.at_level(logging.WARNING, logger="reedsim.pipeline.cache"):
        run = run_cli(case, work / "recomputed", warm_run.cache, "--no-figures")
    assert run.code == 0, run.stderr
    assert any(str(path) in r.getMessage() and "recomputing" in r.getMessage()
               for r in caplog.records)
    modes = run.stage("modes")
    assert modes["items"] == {"suction": "corrupt", "discharge": "hit"}
    assert run.results["provenance"]["cache_warnings"]
    # same inputs, same modes (to the eigensolver's tolerance; ARPACK starts from a random
    # vector) and the same EER to the cycle's periodic tolerance (1e-4)
    f_new = run.results["valves"]["suction"]["structure"]["frequencies_hz"]
    f_old = warm_run.results["valves"]["suction"]["structure"]["frequencies_hz"]
    assert f_new == pytest.approx(f_old, rel=1e-8)
    assert run.results["summary"]["eer_btu_per_wh"] == pytest.approx(
        warm_run.results["summary"]["eer_btu_per_wh"], rel=1e-4)
    # and the entry was rewritten: readable again
    assert StageCache(warm_run.cache).load("modes", key) is not None


class Thing:
    pass


def test_cache_roundtrip_and_distrust(tmp_path, caplog):
    cache = StageCache(tmp_path)
    key = stage_key("demo", a=1)
    assert key != stage_key("demo", a=2) and key == stage_key("demo", a=1)
    assert cache.load("demo", key) is None                           # miss
    value, hit = cache.cached("demo", key, lambda: {"x": 1.5})
    assert (value, hit) == ({"x": 1.5}, False)
    assert cache.cached("demo", key, lambda: pytest.fail("recomputed"))[1] is True
    entry = cache.path("demo", key)
    # an entry whose header names another key is not trusted (renamed or swapped files)
    other = stage_key("demo", a=2)
    entry.rename(cache.path("demo", other))
    with caplog.at_level(logging.WARNING, logger="reedsim.pipeline.cache"):
        assert cache.load("demo", other) is None
    assert "wrong header" in caplog.text
    # an entry holding the wrong type is not trusted either
    cache.save("demo", key, Thing())
    assert cache.load("demo", key, dict) is None
    assert [e[2] for e in cache.events][-1] == "corrupt"
    # a disabled cache neither reads nor writes
    off = StageCache(tmp_path / "off", enabled=False)
    assert off.cached("demo", key, lambda: 3) == (3, False)
    assert not (tmp_path / "off").exists()
    # pickled payload after the header (so a reader can check the key before unpickling)
    blob = cache.path("demo", key).read_bytes()
    assert blob.startswith(b"reedsim-stage-cache 1\n")
    assert isinstance(pickle.loads(blob.split(b"\n", 2)[2]), Thing)
