"""The output folder (issue 17 items 13-15): the user's files are never deleted without
``--overwrite``, stale staging folders of dead runs are removed, and the switch from the old
output to the new one leaves an output folder at every instant (or restores it)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from reedsim.report.publish import (
    OUTPUT_MARKER,
    OutputError,
    check_target,
    exchange,
    make_staging,
    publish,
    write_manifest,
)

ROOT = Path(__file__).resolve().parents[2]


def _output(out: Path, text: str) -> None:
    """Publish a small reedsim output holding ``report.html`` = ``text``."""
    staging = make_staging(out)
    (staging / "report.html").write_text(text)
    (staging / "meshes").mkdir()
    (staging / "meshes" / "suction.vtu").write_text("mesh")
    write_manifest(staging, "test")
    publish(staging, out)


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_manifest_lists_what_reedsim_wrote(tmp_path):
    out = tmp_path / "out"
    _output(out, "one")
    data = json.loads((out / OUTPUT_MARKER).read_text())
    assert data["files"] == ["meshes/suction.vtu", "report.html"]
    check_target(out)                                    # an own output may be replaced


@pytest.mark.parametrize("extra", ["NOTES.txt", "meshes/my_mesh.msh", "mine/"])
def test_a_folder_with_the_users_files_is_refused_without_overwrite(tmp_path, extra):
    out = tmp_path / "out"
    _output(out, "one")
    target = out / extra.rstrip("/")
    if extra.endswith("/"):
        target.mkdir()
    else:
        target.write_text("precious\n")
    with pytest.raises(OutputError, match=r"did not write \(.*" + extra.split("/")[0]):
        check_target(out)
    with pytest.raises(OutputError, match="--overwrite"):
        check_target(out)
    check_target(out, overwrite=True)


def test_a_legacy_marker_without_manifest_protects_the_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / OUTPUT_MARKER).write_text("reedsim 0.1\n")
    (out / "report.html").write_text("old")
    with pytest.raises(OutputError, match="report.html"):
        check_target(out)


def test_stale_staging_folders_of_dead_runs_are_removed(tmp_path):
    out = tmp_path / "out"
    dead = tmp_path / f".out.staging-{_dead_pid()}-abc"
    alive = tmp_path / f".out.staging-{os.getpid()}-def"      # a concurrent live run
    other = tmp_path / f".other.staging-{_dead_pid()}-ghi"    # another output's
    for folder in (dead, alive, other):
        folder.mkdir()
        (folder / "results.json").write_text("{}")
    staging = make_staging(out)
    assert not dead.exists() and alive.exists() and other.exists()
    assert staging.name.startswith(f".out.staging-{os.getpid()}-")


def test_publish_swaps_in_one_step_and_leaves_nothing_behind(tmp_path):
    out = tmp_path / "out"
    _output(out, "one")
    _output(out, "two")
    assert (out / "report.html").read_text() == "two"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "x").write_text("a")
    if not exchange(a, b):
        pytest.skip("renameat2(RENAME_EXCHANGE) not available here")
    assert (b / "x").read_text() == "a" and not (a / "x").exists()


def test_a_kill_between_the_two_renames_is_recovered(tmp_path):
    """Where the atomic exchange is not available: a process killed (os._exit) after moving
    the old output aside leaves no output folder; the next run puts the old one back."""
    out = tmp_path / "out"
    _output(out, "old")
    script = textwrap.dedent(f"""
        import os, sys
        from pathlib import Path
        sys.path.insert(0, {str(ROOT)!r})
        import importlib
        p = importlib.import_module("reedsim.report.publish")
        p.exchange = lambda a, b: False
        real, calls = os.replace, []
        def dying(src, dst):
            calls.append(src)
            if len(calls) == 2:
                os._exit(9)                     # SIGKILL-like: no cleanup runs
            real(src, dst)
        out = Path({str(out)!r})
        staging = p.make_staging(out)
        (staging / "report.html").write_text("new")
        p.write_manifest(staging, "test")
        p.os.replace = dying
        p.publish(staging, out)
    """)
    code = subprocess.run([sys.executable, "-c", script], check=False).returncode
    assert code == 9
    assert not out.exists()                                   # the crash window
    assert any(p.name.startswith(".out.old-") for p in tmp_path.iterdir())
    make_staging(out)                                         # the next run
    assert (out / "report.html").read_text() == "old"
    assert not any(p.name.startswith(".out.old-") or p.name.startswith(".out.staging-")
                   and p.name.split("-")[1] != str(os.getpid()) for p in tmp_path.iterdir())
