"""Per-point results on disk: one JSON file per finished point, written atomically.

A study folder holds ``points/<key>.json``. The key is a hash of the base case, the route
and the point's parameter values, so a restarted study (or an optimiser that revisits a
point) finds what is done by listing the folder; a file is complete or absent, never half
written (temporary file, flushed to disk, then renamed).

Points reach the disk in batches (:meth:`ResultStore.flush`): at most every
:data:`FLUSH_SECONDS` or :data:`FLUSH_POINTS` points, and when the study's evaluation ends
(also by an error or an interrupt). Each batch costs one folder sync instead of one per
point; with the per-file syncs the former per-point writes cost about 28 ms of wall time a
point on the shared machine, more than a cycle-only point itself. A crash loses at most the
points of the batch not yet written, which a rerun computes again.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from pathlib import Path

from reedcore.atomic import atomic_path, sync_folder
from reedcore.jsontools import jsonable

logger = logging.getLogger(__name__)


def point_key(base_text: str, route: str, evaluator: str, point: dict) -> str:
    """A stable 20-hex-digit key for a point of a study."""
    values = {k: float(f"{float(v):.12g}") for k, v in sorted(point.items())}
    text = json.dumps([base_text, route, evaluator, values], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


_jsonable = jsonable  # one JSON conversion for every writer (reedcore.jsontools)


def write_json_atomic(path: Path, obj, *, indent: int | None = None) -> None:
    """Write JSON via a temporary file in the same folder, fsync, then rename."""
    with atomic_path(path) as tmp:
        _write_plain_json(tmp, _jsonable(obj), indent=indent)


def _write_plain_json(path: Path, obj, *, indent: int | None = None) -> None:
    with path.open("w", encoding="utf-8") as fh:
        json.dump(obj, fh, indent=indent, allow_nan=False)


#: a batch of finished points is written at the latest this many seconds after its first
FLUSH_SECONDS = 1.0
#: ... or when it holds this many points
FLUSH_POINTS = 64


class ResultStore:
    """Finished points of one study folder (or of memory only, when ``folder`` is None)."""

    def __init__(self, folder: Path | None):
        self.folder = None if folder is None else Path(folder) / "points"
        self._memory: dict[str, dict] = {}
        self._pending: list[dict] = []
        self._since = 0.0
        if self.folder is not None:
            self.folder.mkdir(parents=True, exist_ok=True)
            self._memory.update(self._load())

    def _load(self) -> dict[str, dict]:
        out = {}
        for path in sorted(self.folder.glob("*.json")):
            try:
                rec = json.loads(path.read_text("utf-8"))
            except (OSError, ValueError):
                logger.warning("%s: unreadable point record, it will be recomputed", path)
                continue
            out[rec["key"]] = rec
        if out:
            logger.info("%s: %d finished points found", self.folder, len(out))
        return out

    def get(self, key: str) -> dict | None:
        return self._memory.get(key)

    def put(self, record: dict) -> None:
        """Keep ``record`` (as plain JSON data); it reaches the folder with its batch."""
        rec = _jsonable(record)
        self._memory[rec["key"]] = rec
        if self.folder is None:
            return
        if not self._pending:
            self._since = time.monotonic()
        self._pending.append(rec)
        if (len(self._pending) >= FLUSH_POINTS
                or time.monotonic() - self._since >= FLUSH_SECONDS):
            self.flush()

    def flush(self) -> None:
        """Write the pending points, each to its own file: temporary files, each flushed to
        disk, renamed onto ``<key>.json``, then one sync of the folder."""
        pending, self._pending = self._pending, []
        if not pending or self.folder is None:
            return
        done = []
        try:
            for rec in pending:
                with atomic_path(self.folder / f"{rec['key']}.json", folder_sync=False) as tmp:
                    _write_plain_json(tmp, rec)
                done.append(rec)
        finally:
            if done:
                sync_folder(self.folder)

    def __len__(self) -> int:
        return len(self._memory)
