"""On-disk cache of pipeline stage results (geometry, mesh, modes, flow tables, figures).

Each entry is one pickled stage result, named by the SHA-256 of everything it depends on: the
stage name, the reedsim version, a per-stage format number, the case fields the stage reads
and the keys of the stage results it was computed from (so a changed geometry invalidates the
mesh, the modes and the figures downstream). An entry is written atomically (temporary file,
then rename) and starts with a small header repeating its key; an entry that cannot be read,
has the wrong header or holds an object of the wrong type is recomputed with a warning, never
trusted.

The folder is ``$REEDSIM_CACHE_DIR/stages`` or ``~/.cache/reedsim/stages`` (the property
tables of :mod:`rom._cache` live beside it), or the folder given with ``reedsim run --cache``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import pickle
from dataclasses import dataclass, field
from pathlib import Path

from reedcore.atomic import write_bytes
from reedsim import __version__

logger = logging.getLogger(__name__)

MAGIC = b"reedsim-stage-cache 1\n"
_MISSING = object()


def default_cache_dir() -> Path:
    """``<rom cache dir>/stages``: ``$REEDSIM_CACHE_DIR/stages`` or ``~/.cache/reedsim/stages``."""
    from rom._cache import cache_dir

    return cache_dir() / "stages"


def stage_key(stage: str, **parts) -> str:
    """SHA-256 (hex) of the stage name, the package version and ``parts`` (JSON, sorted)."""
    payload = {"stage": stage, "reedsim_version": __version__, "parts": parts}
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes (CAD inputs are keyed by content, not by name)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _json_default(obj):
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return repr(obj)


@dataclass
class StageCache:
    """A folder of pickled stage results; ``enabled=False`` makes every lookup a miss.

    ``events`` records what happened to every lookup (``hit``, ``miss``, ``corrupt``, ``off``)
    and ``warnings`` the messages of entries that were unreadable, for the run's provenance.
    """

    folder: Path | None = None
    enabled: bool = True
    events: list = field(default_factory=list)
    warnings: list = field(default_factory=list)

    def __post_init__(self):
        if self.folder is None:
            self.folder = default_cache_dir()
        self.folder = Path(self.folder)

    def path(self, stage: str, key: str) -> Path:
        return self.folder / stage / f"{key}.pkl"

    def load(self, stage: str, key: str, kind: type | tuple = object):
        """The cached object, or ``None`` (absent, disabled, or unreadable: warned)."""
        if not self.enabled:
            self.events.append((stage, key, "off"))
            return None
        path = self.path(stage, key)
        value = self._read(path, stage, key, kind)
        if value is _MISSING:
            return None
        self.events.append((stage, key, "hit"))
        return value

    def _read(self, path: Path, stage: str, key: str, kind):
        try:
            with open(path, "rb") as fh:
                blob = fh.read()
        except FileNotFoundError:
            self.events.append((stage, key, "miss"))
            return _MISSING
        except OSError as exc:
            return self._corrupt(path, stage, key, f"cannot read it ({exc.strerror})")
        try:
            header, _, payload = blob[len(MAGIC):].partition(b"\n")
            if not blob.startswith(MAGIC) or json.loads(header) != {"stage": stage, "key": key}:
                raise ValueError("wrong header")
            value = pickle.loads(payload)
            if not isinstance(value, kind):
                raise TypeError(f"holds a {type(value).__name__}")
        except Exception as exc:  # noqa: BLE001 - any unreadable entry is recomputed
            return self._corrupt(path, stage, key, f"{type(exc).__name__}: {exc}")
        return value

    def _corrupt(self, path, stage, key, why):
        message = f"cache entry {path} is unreadable ({why}); recomputing"
        logger.warning(message)
        self.warnings.append(message)
        self.events.append((stage, key, "corrupt"))
        return _MISSING

    def save(self, stage: str, key: str, value) -> None:
        """Write an entry atomically; a cache that cannot be written only logs a warning."""
        if not self.enabled:
            return
        path = self.path(stage, key)
        header = json.dumps({"stage": stage, "key": key}).encode()
        try:
            blob = MAGIC + header + b"\n" + pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            logger.warning("stage %s: result cannot be cached (%s)", stage, exc)
            return
        try:
            write_bytes(path, blob)
        except OSError as exc:
            message = f"cannot write cache entry in {path.parent} ({exc.strerror})"
            logger.warning(message)
            self.warnings.append(message)

    def cached(self, stage: str, key: str, compute, kind: type | tuple = object):
        """``(value, hit)``: the cached value, or ``compute()`` saved under ``key``."""
        value = self.load(stage, key, kind)
        if value is not None:
            return value, True
        value = compute()
        self.save(stage, key, value)
        return value, False
