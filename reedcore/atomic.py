"""Atomic file writes, shared by every stage: a file is either whole or absent.

Writes go to a temporary file in the target's folder, which is flushed to disk (``fsync``),
then ``os.replace`` renames it over the target (atomic on POSIX and Windows for the same
filesystem) and the folder is synced, so neither a crash nor a power loss leaves an empty or
half-written file under the target's name.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(target: str | Path, *, suffix: str | None = None,
                folder_sync: bool = True) -> Iterator[Path]:
    """A temporary path beside ``target``; renamed onto it when the block succeeds, removed
    when it fails. ``suffix`` (default the target's) lets writers that go by the file name,
    such as meshio, pick the right format. ``folder_sync=False``: the caller syncs the
    folder itself, once after many renames (:func:`sync_folder`)."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.",
                               suffix=target.suffix if suffix is None else suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        _fsync_file(tmp)
        os.replace(tmp, target)
        if folder_sync:
            sync_folder(target.parent)
    finally:
        Path(tmp).unlink(missing_ok=True)


def _fsync_file(path) -> None:
    with open(path, "rb") as handle:
        os.fsync(handle.fileno())


def sync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable (POSIX); a no-op where folders cannot be opened
    (Windows)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_bytes(target: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
    return Path(target)


def write_text(target: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``target`` atomically."""
    return write_bytes(target, text.encode("utf-8"))
