"""Per-point results on disk: one JSON file per finished point, written atomically.

A study folder holds ``points/<key>.json``. The key is a hash of the base case, the route
and the point's parameter values, so a restarted study (or an optimiser that revisits a
point) finds what is done by listing the folder; a file is complete or absent, never half
written (temporary file, then rename).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from pathlib import Path

from reedcore.atomic import atomic_path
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
    with atomic_path(path) as tmp, tmp.open("w", encoding="utf-8") as fh:
        json.dump(_jsonable(obj), fh, indent=indent, allow_nan=False)
        fh.flush()
        os.fsync(fh.fileno())


class ResultStore:
    """Finished points of one study folder (or of memory only, when ``folder`` is None)."""

    def __init__(self, folder: Path | None):
        self.folder = None if folder is None else Path(folder) / "points"
        self._memory: dict[str, dict] = {}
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
        self._memory[record["key"]] = _jsonable(record)
        if self.folder is not None:
            write_json_atomic(self.folder / f"{record['key']}.json", record)

    def __len__(self) -> int:
        return len(self._memory)
