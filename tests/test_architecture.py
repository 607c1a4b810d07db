"""The shape of the code (docs/architecture.md): layers, one translation of the case, links.

These fail when a change imports upward (a lower stage importing a higher one, library code
importing the command line), reads case sections outside :mod:`reedsim.case.settings`, or
points at a file that does not exist.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("reedcore", "geometry", "fem", "cfd", "rom", "reedsim")


def _sources():
    for package in SOURCES:
        yield from sorted((ROOT / package).rglob("*.py"))


def test_import_layers_hold():
    """import-linter contracts of pyproject.toml ([tool.importlinter]): reedcore -> geometry ->
    fem, cfd -> rom -> reedsim, and inside reedsim cli -> studies, report -> pipeline -> case."""
    exe = Path(sys.executable).with_name("lint-imports")
    if not exe.exists():
        pytest.fail(f"{exe} not found: install the test extras (pip install '.[test]')")
    run = subprocess.run([str(exe), "--no-cache"], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert "0 broken" in run.stdout


#: case sections read as attributes (``case.suction_valve``, ``getattr(case, ...)``)
_CASE_READ = re.compile(r"\bcase\.(suction_valve|discharge_valve|operating_point|compressor|"
                        r"cylinder|suction_heating|suction_line|discharge_line|solver|rig|rating)\b"
                        r"|getattr\(\s*case\s*,")


def test_only_the_settings_module_reads_case_sections():
    """One translation: case -> stage settings happens in reedsim/case/ only."""
    offenders = []
    for path in _sources():
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("reedsim/case/"):
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if _CASE_READ.search(line):
                offenders.append(f"{rel}:{n}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


_FILE_REF = re.compile(r"(?<![\w/.-])((?:docs|tests|benchmarks|studies|reedsim|rom|cfd|fem|"
                       r"geometry|reedcore)/[\w./-]+\.(?:md|py|toml|csv|json))")


def _referenced_files():
    texts = [*_sources(), *sorted((ROOT / "docs").glob("*.md")), ROOT / "README.md"]
    for path in texts:
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for ref in _FILE_REF.findall(line):
                yield path, n, ref.rstrip(".")


def test_no_reference_to_a_missing_file():
    """Every ``docs/...``, ``tests/...``, package path named in the code and the docs exists."""
    missing = [f"{p.relative_to(ROOT)}:{n}: {ref}" for p, n, ref in _referenced_files()
               if not (ROOT / ref).exists() and "<" not in ref and "*" not in ref]
    assert not missing, "\n".join(missing)


def test_the_contracts_are_cited_by_their_path():
    """The stage contracts are docs/interfaces.md (a copy of ../shared/INTERFACES.md)."""
    bad = [f"{p.relative_to(ROOT)}:{n}" for p in _sources()
           for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
           if re.search(r"(?<![/\w])INTERFACES\.md", line)]
    assert not bad, "cite docs/interfaces.md instead of INTERFACES.md: " + ", ".join(bad)


def test_no_copied_block_of_six_lines():
    """pylint's duplicate-code check over the sources: no block of 6 or more identical lines
    (imports, signatures, docstrings and comments aside) stands in two places."""
    run = subprocess.run(
        [sys.executable, "-m", "pylint", "--disable=all", "--enable=duplicate-code",
         "--min-similarity-lines=6", "--ignore-imports=yes", "--ignore-signatures=yes",
         "--ignore-docstrings=yes", "--ignore-comments=yes", "--score=no", *SOURCES],
        cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert "No module named pylint" not in run.stderr, "install the test extras"
    assert run.returncode == 0, run.stdout[-4000:]


def test_the_schema_offers_every_registered_backend_and_structure():
    """A new backend or structure kind is one module plus one registration: the case schema
    lists the registered names (and nothing else), so the two cannot drift apart."""
    from cfd.registry import BACKENDS, get_backend
    from reedsim.case.schema import FLOW_BACKENDS, STRUCTURE_KINDS
    from reedsim.pipeline.build import STRUCTURES

    get_backend(FLOW_BACKENDS[0])  # loads the built-in backends
    assert set(FLOW_BACKENDS) == set(BACKENDS)
    assert set(STRUCTURE_KINDS) == set(STRUCTURES)
