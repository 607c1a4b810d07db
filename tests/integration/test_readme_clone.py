"""The README's first set-up command, run on a fresh clone of this repository.

``python3 -m venv .venv && .venv/bin/pip install . && .venv/bin/reedsim run --out reedsim-out``

Two deliberate departures, so the test takes seconds instead of minutes and needs no network
for the dependencies: the venv is made by the interpreter running the tests (``python3`` on
PATH may be another one), and the dependencies are the ones of this test environment (a .pth
file in the new venv points at them; ``pip install . --no-deps``). The package itself is built
and installed from the clone, non-editable, so a module missing from the package list or a
data file missing from the wheel fails here. The second README command (install with
``.[test]`` and run pytest) is what ``.ci/run`` runs (tests/reedsim/test_readme.py).
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def first_setup_command() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Set-up on a fresh machine", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.*?)\n```", section, flags=re.S)[0]


def test_first_command_shape():
    venv, install, run = first_setup_command().split(" && ")
    assert venv == "python3 -m venv .venv"
    assert install == ".venv/bin/pip install ."
    assert run == ".venv/bin/reedsim run --out reedsim-out"


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_readme_first_command_on_a_fresh_clone(tmp_path):
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True, timeout=120)
    venv, install, run = first_setup_command().split(" && ")

    def sh(argv, **kw):
        proc = subprocess.run(argv, cwd=clone, capture_output=True, text=True, timeout=900,
                              env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"}, **kw)
        assert proc.returncode == 0, f"{argv}: {proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
        return proc

    sh([sys.executable, *shlex.split(venv)[1:]])
    site = subprocess.run([str(clone / ".venv/bin/python"), "-c",
                           "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    Path(site, "_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    sh([*shlex.split(install), "--no-deps", "--ignore-installed", "--quiet"])
    proc = sh(shlex.split(run))
    out = clone / "reedsim-out"
    assert (out / "report.html").stat().st_size > 100_000        # figures embedded
    results = json.loads((out / "results.json").read_text())
    assert results["case"] == "<default>" and results["summary"]["eer_btu_per_wh"] > 0
    assert "EER" in proc.stdout
    # the command ran the installed package, not the source tree or the editable install
    where = subprocess.run([str(clone / ".venv/bin/python"), "-c",
                            "import reedsim, geometry.cad; print(reedsim.__file__)"],
                           cwd=tmp_path, capture_output=True, text=True, check=True)
    assert where.stdout.strip().startswith(str(clone / ".venv"))
