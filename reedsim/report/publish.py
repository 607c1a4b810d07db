"""The output folder of ``reedsim run``: written whole into a staging folder, then published.

Everything is written into a staging folder beside the target; on success it replaces the
target with a rename, on any error it is removed and the target is untouched. An existing
target must be empty or an earlier reedsim output (it holds :data:`OUTPUT_MARKER`).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from reedcore.errors import ReedsimError

OUTPUT_MARKER = ".reedsim-run"


class OutputError(ReedsimError, OSError):
    """The output folder cannot be written (or would overwrite something that is not ours)."""


def check_target(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / OUTPUT_MARKER).exists():
        raise OutputError(f"--out {out}: folder exists, is not empty and is not an earlier "
                          "reedsim run output; choose another folder")


def make_staging(out: Path) -> Path:
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(dir=parent, prefix=f".{out.name}.staging-"))
    except OSError as exc:
        raise OutputError(f"--out {out}: cannot write in {parent} "
                          f"({exc.strerror or exc})") from None


def _normal_permissions(folder: Path) -> None:
    """Temporary files are private (0600); give the outputs the user's usual permissions."""
    mask = os.umask(0)
    os.umask(mask)
    folder.chmod(0o777 & ~mask)
    for path in folder.rglob("*"):
        path.chmod((0o777 if path.is_dir() else 0o666) & ~mask)


def publish(staging: Path, out: Path) -> None:
    """Move the finished ``staging`` folder to ``out`` (replacing an earlier output)."""
    _normal_permissions(staging)
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
        os.replace(out, old / "previous")
    try:
        os.replace(staging, out)
    except OSError as exc:
        if old is not None:
            os.replace(old / "previous", out)
        raise OutputError(f"--out {out}: cannot move the results in place ({exc.strerror})") \
            from None
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
