"""Fuzz the command line (issue 17 item 12): random case perturbations and random option values
for every command never give a traceback, and exit with 0, 2 or 3 only.

Deterministic (``derandomize=True``: the same examples every run) with a fixed budget
(``max_examples`` per test; about a minute in all on the 2-core CI machine). A failure prints
the argv and the case change that broke it. Option values that would start a long computation
(a whole ``run``, a sweep) are drawn from values the command must refuse before it computes.
"""

from __future__ import annotations

import contextlib
import io
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reedsim import case as casemod
from reedsim.case.schema import SECTIONS
from reedsim.cli import main

pytestmark = pytest.mark.slow

ALLOWED = {0, 2, 3}
def fuzz(max_examples: int):
    """Deterministic settings with a fixed budget."""
    return settings(derandomize=True, deadline=None, database=None, print_blob=False,
                    max_examples=max_examples,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])

#: every case key, dotted (the valve sections once each: suction_valve)
KEYS = sorted(f"{section}.{key.name}" for section, keys in SECTIONS.items()
              if not section.startswith("discharge_valve") for key in keys)

WEIRD_NUMBERS = st.sampled_from([0.0, -1.0, -0.0, 1e-300, 1e300, math.inf, -math.inf, math.nan,
                                 1e-9, 1e9, 0.5, 2.0, 1, 0, -3])
VALUES = st.one_of(WEIRD_NUMBERS, st.floats(allow_nan=True, allow_infinity=True),
                   st.integers(-10**6, 10**6), st.booleans(),
                   st.text(max_size=8), st.lists(st.floats(-1, 1), max_size=3),
                   st.just({"nested": 1}))


def _cli(argv, cwd: Path) -> tuple[int, str, str]:
    """``main(argv)`` in-process, in ``cwd`` (relative output folders stay in the test's)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def _assert_clean(argv, code, err, note=""):
    assert code in ALLOWED, f"{argv} {note}: exit {code}\n{err}"
    assert "Traceback" not in err and "internal error" not in err, f"{argv} {note}:\n{err}"


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return "{ nested = 1 }"


def _perturbed_case(path: Path, key: str, value, *, remove: bool) -> Path:
    """The default case text with ``key`` set to ``value`` (or removed), as TOML."""
    section, name = key.rsplit(".", 1)
    lines = casemod.default_case_text().splitlines()
    out, current, done = [], None, False
    for line in lines:
        stripped = line.strip()
        if stripped.startswith("["):
            if current == section and not done and not remove:
                out.append(f"{name} = {_toml(value)}")
                done = True
            current = stripped.strip("[]")
        elif current == section and stripped.split("=")[0].strip() == name:
            if not remove:
                out.append(f"{name} = {_toml(value)}")
            done = True
            continue
        out.append(line)
    if not done and not remove:
        out += ["", f"[{section}]", f"{name} = {_toml(value)}"]
    path.write_text("\n".join(out) + "\n", encoding="utf-8")
    return path


@fuzz(150)
@given(key=st.sampled_from(KEYS + ["suction_valve.reed.no_such_key", "no_section.key"]),
       value=VALUES, remove=st.booleans())
def test_fuzz_case_check(tmp_path, key, value, remove):
    case = _perturbed_case(tmp_path / "case.toml", key, value, remove=remove)
    argv = ["case", "check", case]
    code, _out, err = _cli(argv, tmp_path)
    _assert_clean(argv, code, err, f"({key} = {value!r}, removed: {remove})")
    assert code in (0, 2)


#: operating-point and compressor keys with values a user might type (units slipped included)
CYCLE_VALUES = {
    "operating_point.speed_hz": st.sampled_from([0.5, 5.0, 30.0, 120.0, 3000.0, 1e6]),
    "operating_point.suction_temperature_k": st.sampled_from([249.85, 260.0, 305.35, 400.0]),
    "operating_point.liquid_temperature_k": st.sampled_from([250.0, 305.35, 327.55, 340.0]),
    "compressor.clearance_volume_m3": st.sampled_from([1e-9, 1.3e-7, 3e-6, 1.3e-5, 0.13]),
    "suction_valve.reed.thickness_m": st.sampled_from([2e-5, 1.5e-4, 1e-3, 0.15]),
    "discharge_valve.stop_lift_m": st.sampled_from([1e-5, 1e-3, 0.1, 1.0]),
    "suction_valve.damping_ratio": st.sampled_from([0.0, 0.03, 0.9, 5.0]),
    "solver.max_cycles": st.sampled_from([1, 2, 80]),
}


@fuzz(15)
@given(changes=st.dictionaries(st.sampled_from(sorted(CYCLE_VALUES)), st.just(None),
                               min_size=1, max_size=2).flatmap(
    lambda d: st.fixed_dictionaries({k: CYCLE_VALUES[k] for k in d})))
def test_fuzz_cycle(tmp_path, changes):
    text = casemod.default_case_text()
    path = tmp_path / "case.toml"
    path.write_text(text, encoding="utf-8")
    for key, value in changes.items():
        section, name = key.rsplit(".", 1)
        if name == "max_cycles":
            text += f"\n[solver]\nmax_cycles = {value}\n"
            path.write_text(text, encoding="utf-8")
            continue
        _perturbed_case(path, key, value, remove=False)
        text = path.read_text(encoding="utf-8")
    argv = ["cycle", path, "--json", "--no-entitlement"]
    code, _out, err = _cli(argv, tmp_path)
    _assert_clean(argv, code, err, repr(changes))


BAD = st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e309", "abc", "", "1,2,x",
                       "/proc/nope/x", "KEY=1:2:3", "suction_valve.reed.nope=1:2:3",
                       "suction_valve.reed.thickness_m=3:1:0", "q<=", "--json"])


def _argv_strategies(tmp: Path):
    """(command line) strategies for every command; values that could start a long
    computation come from ``BAD`` only."""
    folder = tmp / "a-folder"
    folder.mkdir(exist_ok=True)
    small = st.sampled_from(["1", "2", "3"])
    return st.one_of(
        st.tuples(st.just("case"), st.sampled_from(["show", "check", "nope"]),
                  st.sampled_from(["", str(folder), "/nonexistent.toml"])),
        st.tuples(st.just("cycle"), st.sampled_from(["--out", "--cache"]),
                  st.sampled_from([str(folder / "f" / "g"), "/proc/nope"]),
                  st.just("--no-entitlement")),
        st.tuples(st.just("mesh"), st.sampled_from(["--valve", "--out"]), BAD),
        st.tuples(st.just("modal"), st.sampled_from(["--modes", "--element", "--valve"]), BAD),
        st.tuples(st.just("flow"), st.sampled_from(["--lifts", "--backend", "--section"]), BAD),
        st.tuples(st.just("run"), st.sampled_from(["--out", "--log"]),
                  st.sampled_from(["/proc/nope/x", str(tmp / "file.txt" / "x")]),
                  st.just("--no-figures")),
        st.tuples(st.just("sweep"), st.sampled_from(["--vary", "--workers", "--study"]), BAD),
        st.tuples(st.just("optimize"), st.sampled_from(["--vary", "--constraint",
                                                        "--max-evaluations"]), BAD),
        st.tuples(st.just("rig"), st.just("simulate"),
                  st.sampled_from(["--duration-s", "--pulse-frequency-hz", "--slots",
                                   "--supply-pressure-pa", "--manifold-volume-m3"]),
                  st.one_of(BAD, small.map(lambda s: f"{float(s) * 1e-3:g}")), st.just("--json")),
        st.tuples(st.just("rig"), st.just("identify"),
                  st.sampled_from([str(folder), "/nonexistent.csv", str(tmp / "bad.csv"),
                                   str(tmp / "decay.csv")]), st.just("--kind=decay"),
                  st.sampled_from(["--static-stiffness-n-per-m", "--added-mass-kg", "--out"]),
                  st.one_of(BAD, st.just(str(folder)))),
        st.tuples(st.just("compare"), st.sampled_from([str(tmp / "bad.csv"), str(folder)]),
                  st.sampled_from(["--gauge-angle-deg", "--strain-model", "--valve"]), BAD),
    )


@pytest.fixture(scope="module")
def fuzz_folder(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    (tmp / "file.txt").write_text("a file, not a folder\n")
    (tmp / "bad.csv").write_text("time_s,lift_m\n0,nan\n1,x\n")
    write_decay(tmp / "decay.csv")
    return tmp


def write_decay(path: Path) -> Path:
    """A free decay at 400 Hz, damping ratio 0.03 (0.06 s, 24 cycles)."""
    rows = ["time_s,lift_m"]
    for i in range(3000):
        t = i * 2e-5
        w = 2 * math.pi * 400.0
        rows.append(f"{t:.6g},{1e-4 * math.exp(-0.03 * w * t) * math.cos(w * t):.6g}")
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


@fuzz(150)
@given(data=st.data())
def test_fuzz_options_of_every_command(fuzz_folder, data):
    argv = [a for a in data.draw(_argv_strategies(fuzz_folder)) if a != ""]
    code, _out, err = _cli(argv, fuzz_folder)
    _assert_clean(argv, code, err)
