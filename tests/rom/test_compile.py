"""The kernels compiled in a second process (rom/_compile.py, reedsim/pipeline/precompile.py;
issue 16: the first ``reedsim run`` after installing).

* The child fills numba's cache so that a real-gas cycle of the default case afterwards
  compiles nothing (numba's own cache log, ``NUMBA_DEBUG_CACHE``, reports no saved entry),
  and it does so without importing CoolProp.
* :func:`rom._compile.cached` tells an empty cache from a full one and an index whose source
  hash or numba version is not the installed one from a fresh one, without importing numba.
* The parent waits for the child on its first kernel import, and a failed, late or unneeded
  child is dropped: the parent then compiles as before (results never depend on it).
"""

from __future__ import annotations

import hashlib
import logging
import os
import pickle
import pickletools
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rom import _compile

ROOT = Path(__file__).resolve().parents[2]
PY = [sys.executable, "-c"]


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DEBUG_CACHE"}
    return env | extra


@pytest.mark.slow
def test_child_fills_the_cache_a_real_cycle_then_only_loads(tmp_path, monkeypatch):
    numba_dir = tmp_path / "numba"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(numba_dir))
    assert not _compile.cached()                      # empty folder: not cached
    child = subprocess.run(
        PY + ["import sys; from reedsim.pipeline.precompile import compile_kernels; "
              "compile_kernels(); print('CoolProp' in sys.modules)"],
        env=_env(NUMBA_CACHE_DIR=str(numba_dir), REEDSIM_CACHE_DIR=str(tmp_path / "empty")),
        capture_output=True, text=True, cwd=ROOT, check=True)
    assert child.stdout.split() == ["False"]          # compiled without CoolProp
    assert _compile.cached()
    # a real-gas cycle of the default case (the shell balance, CoolProp tables) in a fresh
    # process: numba loads every kernel and compiles none
    run = subprocess.run(
        PY + ["from reedsim import case; from reedsim.pipeline import build; "
              "import rom.cycle as C; i = build.cycle_inputs(case.load()); C.simulate(i); "
              "i.gas.pressure_temperature(i.gas.rating.inlet_density_kg_m3, "
              "i.gas.rating.inlet_internal_energy_j_kg)"],
        env=_env(NUMBA_CACHE_DIR=str(numba_dir), NUMBA_DEBUG_CACHE="1"),
        capture_output=True, text=True, cwd=ROOT, check=True)
    log = run.stdout + run.stderr
    assert "data loaded" in log and "saved" not in log
    # an index of another source (hash) or another numba is not a cache
    index = sorted(numba_dir.rglob("_kernels.*.nbi"))[0]
    good = index.read_bytes()
    with open(index, "rb") as fh:
        version = pickle.load(fh)
        data = fh.read()
    index.write_bytes(pickle.dumps(version + "-other") + data)
    assert not _compile.cached()
    stamp = next(pos for op, arg, pos in pickletools.genops(data) if isinstance(arg, bytes))
    stamp += 2                                        # SHORT_BINBYTES, length: the hash
    assert data[stamp:stamp + 32] == hashlib.sha256(
        (_compile._rom_dir() / "_kernels.py").read_bytes()).digest()
    index.write_bytes(pickle.dumps(version) + data[:stamp] + bytes(32) + data[stamp + 32:])
    assert not _compile.cached()
    index.write_bytes(good)
    assert _compile.cached()


def test_cached_says_no_when_it_cannot_tell(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert not _compile.cached()
    (tmp_path / "junk").mkdir()
    assert _compile._index_fresh(tmp_path / "missing.nbi", "0", b"") is False
    (tmp_path / "bad.nbi").write_bytes(b"not a pickle")
    assert _compile._index_fresh(tmp_path / "bad.nbi", "0", b"") is False


def test_an_index_of_another_numba_layout_is_not_fresh_and_builds_nothing(tmp_path):
    """Another numba's index layout, or a damaged one, degrades to "not cached" (then the
    child runs and numba itself loads or compiles): never an error, never an object built
    (a pickled class would import its module: pickle's opcodes name it, nothing loads it)."""
    digest = hashlib.sha256(b"source").digest()
    fresh = pickle.dumps("0.68.0") + pickle.dumps((digest, {"sig": "file.nbc"}))
    layouts = {
        "fresh": fresh,
        "older numba: (mtime, size) stamp": pickle.dumps("0.57.1") + pickle.dumps(
            ((1700000000.0, 4321), {"sig": "file.nbc"})),
        "this numba, a (mtime, size) stamp": pickle.dumps("0.68.0") + pickle.dumps(
            ((1700000000.0, 4321), {})),
        "version as bytes": pickle.dumps(b"0.68.0") + pickle.dumps((digest, {})),
        "version only": pickle.dumps("0.68.0"),
        "truncated in the hash": fresh[:len(pickle.dumps("0.68.0")) + 20],
        "a class reference": pickle.dumps("0.68.0") + pickle.dumps(pickle.PickleError),
        "empty": b"",
    }
    for name, data in layouts.items():
        path = tmp_path / f"{len(name)}.nbi"
        path.write_bytes(data)
        assert _compile._index_fresh(path, "0.68.0", digest) is (name == "fresh"), name
    assert _compile._index_fresh(tmp_path / f"{len('fresh')}.nbi", "0.69.0", digest) is False


def test_cache_folder_follows_numbas_locators(tmp_path, monkeypatch):
    """NUMBA_CACHE_DIR first (numba's subfolder: the source folder's name and the SHA-1 of
    its path), else __pycache__ beside a writable source."""
    source = _compile._rom_dir() / "_kernels.py"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    sub = f"rom_{hashlib.sha1(str(source.parent).encode()).hexdigest()}"
    assert _compile._cache_folder(source) == tmp_path / sub
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    if os.access(source.parent, os.W_OK):
        assert _compile._cache_folder(source) == source.parent / "__pycache__"


def test_wait_returns_after_the_child_and_forgets_it():
    assert _compile.start(PY + ["import time; time.sleep(0.3)"])
    assert _compile.running()
    t0 = time.perf_counter()
    assert _compile.wait() is True
    assert time.perf_counter() - t0 > 0.1             # it did wait
    assert not _compile.running() and _compile.wait() is False


def test_a_failed_child_is_reported_and_dropped(caplog):
    with caplog.at_level(logging.WARNING, logger="rom._compile"):
        assert _compile.start(PY + ["import sys; sys.stderr.write('boom\\n'); "
                                    "raise SystemExit(3)"])
        assert _compile.wait() is False
    assert "exit 3: boom" in caplog.text and not _compile.running()


def test_a_late_child_is_killed_and_the_parent_goes_on(caplog):
    with caplog.at_level(logging.WARNING, logger="rom._compile"):
        assert _compile.start(PY + ["import time; time.sleep(60)"])
        t0 = time.perf_counter()
        assert _compile.wait(timeout_s=0.2) is False
    assert time.perf_counter() - t0 < 10.0 and "took more than" in caplog.text


def test_stop_terminates_a_child_still_running():
    assert _compile.start(PY + ["import time; time.sleep(60)"])
    child = _compile._child
    _compile.stop()
    assert child.poll() is not None and not _compile.running()


def test_the_first_kernel_import_waits_for_the_child():
    """In a fresh process: importing rom._jit (what every kernel module imports first)
    blocks until the compile child has exited."""
    code = ("import sys, time; from rom import _compile; "
            "_compile.start([sys.executable, '-c', 'import time; time.sleep(1.0)']); "
            "t = time.perf_counter(); import rom._jit; "
            "print(time.perf_counter() - t > 0.8, _compile.running())")
    out = subprocess.run(PY + [code], env=_env(), capture_output=True, text=True, cwd=ROOT,
                         check=True)
    assert out.stdout.split() == ["True", "False"]


def test_the_child_takes_its_cases_refrigerant_as_known(monkeypatch):
    """The compile child loads the embedded case without CoolProp's fluid list: the name that
    case gives is the known one (not a fixed "R600A"), so an embedded case of another
    refrigerant still compiles every kernel (they do not depend on the fluid)."""
    from reedsim.case import casefile
    from reedsim.pipeline import precompile

    text = casefile.default_case_text()
    assert precompile.case_fluids(text) == {"R600A"}
    other = re.sub(r'(?m)^refrigerant = "R600a"', 'refrigerant = "R134a"', text)
    assert other != text and precompile.case_fluids(other) == {"R134A"}
    assert precompile.case_fluids("not toml [") == frozenset()
    monkeypatch.setattr(casefile, "_TRUSTED_FLUIDS", frozenset())  # restored after
    monkeypatch.setattr(casefile, "default_case_text", lambda: other)

    def no_coolprop_list():
        raise AssertionError("the compile child read CoolProp's fluid list")

    monkeypatch.setattr(casefile, "_known_fluids", no_coolprop_list)
    precompile.compile_kernels()          # a fixed "R600A" raised CaseError here
    assert casefile._TRUSTED_FLUIDS == {"R134A"}
