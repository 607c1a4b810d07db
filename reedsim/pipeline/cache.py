"""On-disk cache of pipeline stage results (geometry, mesh, modes, flow tables, figures).

Each entry is one pickled stage result, named by the SHA-256 of everything it depends on: the
stage name, the reedsim version, the stage's code version (a hash of the source of the
packages it runs, :data:`STAGE_CODE`, so an edited solver never reuses an old result), a
per-stage format number, the stage's settings (:mod:`reedsim.case.settings`) and the keys of
the stage results it was computed from (so a changed geometry invalidates the mesh, the
modes and the figures downstream). An entry is written atomically (temporary file,
then rename) and starts with a small header repeating its key; an entry that cannot be read,
has the wrong header or holds an object of the wrong type is recomputed with a warning, never
trusted.

The folder is ``$REEDSIM_CACHE_DIR/stages`` or ``~/.cache/reedsim/stages`` (the property
tables of :mod:`rom._cache` live beside it), or the folder given with ``reedsim run --cache``.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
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
    from rom._cache import cache_dir  # the rom stage's cache folder (a lower layer)

    return cache_dir() / "stages"


#: the packages whose source code a stage's results depend on; their hash is in the key
STAGE_CODE = {
    "geometry": ("reedcore", "geometry"),
    "mesh": ("reedcore", "geometry"),
    "modes": ("reedcore", "geometry", "fem"),
    "flow": ("reedcore", "geometry", "cfd"),
}
#: stages not listed (the report's renders) depend on everything
ALL_CODE = ("reedcore", "geometry", "fem", "cfd", "rom", "reedsim")


def stage_key(stage: str, **parts) -> str:
    """SHA-256 (hex) of the stage name, the package version, the stage's code version and
    ``parts`` (JSON, sorted)."""
    payload = {"stage": stage, "reedsim_version": __version__,
               "code": code_version(STAGE_CODE.get(stage, ALL_CODE)), "parts": parts}
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@functools.cache
def code_version(packages: tuple[str, ...]) -> str:
    """SHA-256 of the Python sources of ``packages`` (paths and contents, in sorted order)."""
    h = hashlib.sha256()
    for name in packages:
        spec = importlib.util.find_spec(name)
        roots = list(spec.submodule_search_locations or ()) if spec else []
        for root in roots:
            for path in sorted(Path(root).rglob("*.py")):
                h.update(f"{name}/{path.relative_to(root).as_posix()}\n".encode())
                h.update(path.read_bytes())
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
