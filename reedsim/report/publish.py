"""The output folder of ``reedsim run``: written whole into a staging folder, then published.

Everything is written into a staging folder beside the target; on success it replaces the
target, on any error it is removed and the target is untouched.

* **Nothing of the user's is lost.** The folder holds a manifest, :data:`OUTPUT_MARKER` (JSON:
  the reedsim version and every file reedsim wrote there). An existing target must be empty or
  an earlier reedsim output holding only the files of its manifest; a folder holding anything
  else (a NOTES.txt the user added) is refused unless ``overwrite`` (``--overwrite``) is given.
* **One atomic switch.** On Linux the finished staging folder and the old output are swapped
  with one ``renameat2(RENAME_EXCHANGE)`` call: at every instant the target is either the old
  or the new output. Elsewhere the old output is first renamed to ``.<name>.old-<pid>-*`` and
  the new one renamed in; a crash between the two renames leaves the old output there, and the
  next run puts it back (and says so).
* **No litter.** Staging and old folders carry the writing process's id; the next run removes
  those whose process is gone (a SIGKILL during ``reedsim run``).

Files are fsynced before they are renamed (:mod:`reedcore.atomic`); the staging folder is
synced before the switch.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import logging
import os
import re
import shutil
import tempfile
from pathlib import Path

from reedcore.atomic import sync_folder
from reedcore.errors import ReedsimError

logger = logging.getLogger(__name__)

OUTPUT_MARKER = ".reedsim-run"
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


class OutputError(ReedsimError, OSError):
    """The output folder cannot be written (or would overwrite something that is not ours)."""


# --- the manifest ------------------------------------------------------------------------------


def write_manifest(folder: Path, version: str) -> None:
    """:data:`OUTPUT_MARKER` listing every file under ``folder`` (relative, sorted)."""
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    text = json.dumps({"reedsim": version, "files": files}, indent=1) + "\n"
    (folder / OUTPUT_MARKER).write_text(text, encoding="utf-8")


def _manifest(folder: Path) -> set[str] | None:
    """The files the manifest lists; ``None`` if the folder has no readable manifest."""
    try:
        data = json.loads((folder / OUTPUT_MARKER).read_text(encoding="utf-8"))
        files = data["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return {f for f in files if isinstance(f, str)} if isinstance(files, list) else None


def foreign_files(folder: Path) -> list[str]:
    """Files (and folders) under an existing output ``folder`` that reedsim did not write."""
    ours = (_manifest(folder) or set()) | {OUTPUT_MARKER}
    out = []
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if path.is_dir() and not path.is_symlink():
            if not any(f.startswith(rel + "/") for f in ours):
                out.append(rel + "/")
        elif rel not in ours:
            out.append(rel)
    return out


def check_target(out: Path, *, overwrite: bool = False) -> None:
    """Refuse a target that is a file, or a folder holding what reedsim did not write."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out}: exists and is not a folder")
    if not out.is_dir() or not any(out.iterdir()) or overwrite:
        return
    if not (out / OUTPUT_MARKER).exists():
        raise OutputError(f"--out {out}: folder exists, is not empty and is not an earlier "
                          "reedsim run output; choose another folder (or --overwrite to "
                          "replace it)")
    foreign = foreign_files(out)
    if foreign:
        shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5
                                           else "")
        raise OutputError(f"--out {out}: the earlier output holds files reedsim did not write "
                          f"({shown}); move them away, choose another folder, or pass "
                          "--overwrite to replace the folder with them")


# --- staging, stale folders, recovery -----------------------------------------------------------


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def _stale(out: Path, kind: str) -> list[Path]:
    """``.<name>.<kind>-<pid>-*`` folders beside ``out`` whose process is gone."""
    pattern = re.compile(rf"\.{re.escape(out.name)}\.{kind}-(\d+)-")
    found = []
    for path in out.parent.glob(f".{out.name}.{kind}-*"):
        match = pattern.match(path.name)
        if match and path.is_dir() and not _pid_alive(int(match.group(1))):
            found.append(path)
    return sorted(found)


def clean_stale(out: Path) -> None:
    """Put back an old output a crash left aside (if ``out`` is missing); remove the staging
    and old folders of processes that are gone."""
    for old in _stale(out, "old"):
        previous = old / "previous"
        if previous.is_dir() and not out.exists():
            os.replace(previous, out)
            logger.warning("%s: an earlier run stopped while publishing; the previous output "
                           "was restored from %s", out, old)
        elif previous.is_dir():
            logger.warning("%s: removing the previous output an interrupted run left in %s",
                           out, old)
        shutil.rmtree(old, ignore_errors=True)
    for staging in _stale(out, "staging"):
        logger.info("%s: removing the staging folder of a run that is gone (%s)", out,
                    staging.name)
        shutil.rmtree(staging, ignore_errors=True)


def make_staging(out: Path) -> Path:
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        clean_stale(out)
        return Path(tempfile.mkdtemp(dir=parent, prefix=f".{out.name}.staging-{os.getpid()}-"))
    except OSError as exc:
        raise OutputError(f"--out {out}: cannot write in {parent} "
                          f"({exc.strerror or exc})") from None


# --- publishing -------------------------------------------------------------------------------


def _normal_permissions(folder: Path) -> None:
    """Temporary files are private (0600); give the outputs the user's usual permissions."""
    mask = os.umask(0)
    os.umask(mask)
    folder.chmod(0o777 & ~mask)
    for path in folder.rglob("*"):
        path.chmod((0o777 if path.is_dir() else 0o666) & ~mask)


def exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one atomic step (Linux ``renameat2(RENAME_EXCHANGE)``); ``False``
    where the call is not available (other systems, old kernels or file systems)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    errno = ctypes.get_errno()
    if errno in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: not supported here
        return False
    raise OSError(errno, os.strerror(errno), str(b))


def publish(staging: Path, out: Path) -> None:
    """Put the finished ``staging`` folder at ``out`` (replacing an earlier output) in one
    atomic step where the system allows it (module doc)."""
    _normal_permissions(staging)
    sync_folder(staging)
    try:
        if not out.exists():
            os.replace(staging, out)
        elif exchange(staging, out):
            shutil.rmtree(staging, ignore_errors=True)  # now the old output
        else:
            _publish_two_renames(staging, out)
    except OSError as exc:
        raise OutputError(f"--out {out}: cannot move the results in place ({exc.strerror})") \
            from None
    sync_folder(out.parent)


def _publish_two_renames(staging: Path, out: Path) -> None:
    """The fallback: old output aside (kept for :func:`clean_stale` if we die here), new in."""
    old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-{os.getpid()}-"))
    os.replace(out, old / "previous")
    try:
        os.replace(staging, out)
    except OSError:
        os.replace(old / "previous", out)
        shutil.rmtree(old, ignore_errors=True)
        raise
    shutil.rmtree(old, ignore_errors=True)
