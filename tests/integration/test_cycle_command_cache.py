"""``reedsim cycle`` through the stage cache (issue 16): the command reads and fills the cycle
and entitlement entries that ``reedsim run`` uses for the same valve models, its output is
byte-identical cold, warm and after ``run`` (JSON and text), a warm command imports no numba,
the covering reruns of a soft reed are cached too, and a corrupt or tampered entry of either
kind is a miss with a warning and the same numbers, never a result.

The timing figure ``integration_wall_time_s`` is part of the cached result, so a warm command
prints the figure of the solve it read; only a recomputed entry (the corrupt-entry tests) has a
new one, which those tests leave out of the comparison.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import subprocess
import sys

import numpy as np
import pytest

from reedcore import plain
from reedsim.case import default_case_text
from reedsim.cli import main
from tests.integration.conftest import run_cli


def _cycle(cache, *extra, case=None) -> tuple[int, str, str]:
    argv = ["cycle", *([str(case)] if case else []), "--cache", str(cache), *extra]
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        code = main(argv)
    return code, so.getvalue(), se.getvalue()


def _entries(cache, stage) -> list:
    folder = cache / stage
    return sorted(folder.iterdir()) if folder.is_dir() else []


def _untimed(text: str) -> dict:
    data = json.loads(text)
    data.pop("integration_wall_time_s")
    return data


def test_cycle_and_run_share_their_entries(coarse_case, tmp_path):
    """Cold cycle, warm cycle, run on the same cache (its analytic route reads the cycle's
    entries), cycle again; then the other way round on a fresh cache: run first, cycle warm."""
    one = tmp_path / "one"
    code, cold, _ = _cycle(one, "--json", case=coarse_case)
    assert code == 0
    assert len(_entries(one, "cycle")) == 1 and len(_entries(one, "entitlement")) == 1
    _code, cold_text, _ = _cycle(one, case=coarse_case)
    code, warm, _ = _cycle(one, "--json", case=coarse_case)
    assert code == 0 and warm == cold
    run = run_cli(coarse_case, tmp_path / "out", one, "--no-figures")
    assert run.code == 0, run.stderr
    assert run.stage("cycle")["items"] == {"computed": "miss", "analytic": "hit"}
    assert run.stage("entitlement")["items"] == {"computed": "miss", "analytic": "hit"}
    assert _cycle(one, "--json", case=coarse_case)[1] == cold
    assert _cycle(one, case=coarse_case)[1] == cold_text
    # run's analytic route is the cycle command's model: the same figures in results.json
    analytic, printed = run.results["routes"]["analytic"], json.loads(cold)
    assert analytic["summary"]["eer_btu_per_wh"] == printed["eer_btu_per_wh"]
    assert {f"{k}_delta_eer_percent": v["delta_eer_percent"]
            for k, v in analytic["entitlement"].items()} == {
        k: v for k, v in printed["entitlement"].items() if k.endswith("_percent")}

    two = tmp_path / "two"
    assert run_cli(coarse_case, tmp_path / "out2", two, "--no-figures").code == 0
    before = [p.stat().st_mtime_ns for p in _entries(two, "cycle") + _entries(two, "entitlement")]
    warm = _cycle(two, "--json", case=coarse_case)[1]
    assert _untimed(warm) == _untimed(cold)  # the timing is run's solve's
    assert _cycle(two, "--json", case=coarse_case)[1] == warm
    assert _cycle(two, case=coarse_case)[1] == cold_text
    after = [p.stat().st_mtime_ns for p in _entries(two, "cycle") + _entries(two, "entitlement")]
    assert after == before  # read, not rewritten: nothing was recomputed


def test_no_cache_computes_the_same_numbers(tmp_path):
    cache = tmp_path / "c"
    _code, cached, _ = _cycle(cache, "--json")
    code, uncached, _ = _cycle(tmp_path / "unused", "--json", "--no-cache")
    assert code == 0 and not (tmp_path / "unused").exists()
    assert _untimed(uncached) == _untimed(cached)


def test_warm_cycle_imports_no_numba(tmp_path):
    """The point of the cache for this command: a warm start does not load the kernels, nor
    CoolProp (the default case's shell balance ends at another inlet than the case's first
    guess: the entry stores that gas state, where re-deriving it cost a CoolProp import,
    3.7 s CPU a warm run instead of 0.6 s)."""
    cache = tmp_path / "c"
    assert _cycle(cache, "--json")[0] == 0
    probe = ("import sys\nfrom reedsim.cli import main\n"
             f"code = main(['cycle', '--json', '--cache', {str(cache)!r}])\n"
             "sys.stderr.write('NUMBA %s COOLPROP %s CODE %d' % ('numba' in sys.modules, "
             "'CoolProp' in sys.modules, code))\n")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=300, check=False)
    assert "NUMBA False COOLPROP False CODE 0" in proc.stderr, proc.stderr[-2000:]


SOFT = "thickness_m = 0.00012"


@pytest.fixture(scope="module")
def soft_case(tmp_path_factory):
    """A suction reed that lifts past its 0.4 d analytic table: reedsim cycle reruns it with
    a covering table (tests/rom/test_lift_beyond_table.py)."""
    path = tmp_path_factory.mktemp("soft") / "soft.toml"
    text = default_case_text()
    head, sep, tail = text.partition("[suction_valve.reed]\n")
    tail, n = re.subn(r"(?m)^thickness_m = [0-9.eE+-]+", SOFT, tail, count=1)
    assert n == 1
    path.write_text(head + sep + tail, encoding="utf-8")
    return path


def test_covering_reruns_are_cached(soft_case, tmp_path):
    cache = tmp_path / "c"
    code, cold, _ = _cycle(cache, "--json", case=soft_case)
    assert code == 0
    out = json.loads(cold)
    assert out["suction"]["lift_beyond_table_m"] == 0.0  # covered
    assert len(_entries(cache, "cycle")) >= 2            # the first cycle and its rerun(s)
    assert _cycle(cache, "--json", case=soft_case)[1] == cold
    code, uncached, _ = _cycle(tmp_path / "x", "--json", "--no-cache", case=soft_case)
    assert _untimed(uncached) == _untimed(cold)


def _tamper_cycle(path):
    """A well-formed entry (right header) whose pressure trace is one sample short."""
    tree = plain.unpack(path.read_bytes())
    value = dict(tree["value"])
    value["pressure_pa"] = np.asarray(value["pressure_pa"])[:-1]
    path.write_bytes(plain.pack({"header": tree["header"], "value": value}))


def _tamper_entitlement(path):
    tree = plain.unpack(path.read_bytes())
    value = {k: dict(v) for k, v in tree["value"].items()}
    first = next(iter(value))
    value[first]["delta_eer_percent"] = "1.0"
    path.write_bytes(plain.pack({"header": tree["header"], "value": value}))


@pytest.mark.parametrize("what", ["garbage cycle", "tampered cycle", "tampered rerun",
                                  "tampered entitlement", "pickle entitlement"])
def test_corrupt_entries_are_recomputed(soft_case, tmp_path, what, caplog):
    cache = tmp_path / "c"
    _code, cold, _ = _cycle(cache, "--json", case=soft_case)
    cycles = sorted(_entries(cache, "cycle"), key=lambda p: p.stat().st_mtime_ns)
    if what == "garbage cycle":
        cycles[0].write_bytes(b"PK\x03\x04 not an archive")
    elif what == "tampered cycle":
        _tamper_cycle(cycles[0])
    elif what == "tampered rerun":
        _tamper_cycle(cycles[-1])
    elif what == "tampered entitlement":
        _tamper_entitlement(_entries(cache, "entitlement")[0])
    else:
        import pickle

        _entries(cache, "entitlement")[0].write_bytes(pickle.dumps({"values": {}}))
    caplog.clear()
    code, again, _err = _cycle(cache, "--json", case=soft_case)
    assert code == 0
    warned = [r.getMessage() for r in caplog.records if "unreadable" in r.getMessage()]
    assert len(warned) == 1 and "recomputing" in warned[0]
    assert _untimed(again) == _untimed(cold)
    # and the recomputed entry is good again: a third run reads it without a warning
    caplog.clear()
    code, third, _err = _cycle(cache, "--json", case=soft_case)
    assert code == 0 and third == again
    assert not [r for r in caplog.records if "unreadable" in r.getMessage()]
