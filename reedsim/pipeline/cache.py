"""On-disk cache of pipeline stage results (geometry, mesh, modes, flow tables, figures).

Each entry is one stage result stored as plain data (:mod:`reedcore.plain`: an ``.npz``
archive read with ``allow_pickle=False`` whose arrays hold the numbers and whose one JSON
member holds the rest), named by the SHA-256 of everything it depends on: the
stage name, the reedsim version, the stage's code version (a hash of the source of the
packages it runs, :data:`STAGE_CODE`, so an edited solver never reuses an old result), a
per-stage format number, the stage's settings (:mod:`reedsim.case.settings`) and the keys of
the stage results it was computed from (so a changed geometry invalidates the mesh, the
modes and the figures downstream). Each stage result type has a :class:`Codec`: a
to-plain / from-plain pair, whose reader checks every field's type and shape. An entry is
written atomically (temporary file, then rename) and repeats its stage, key and type; reading
one can never run code, and an entry that cannot be read, names another stage, key or type,
or fails its reader's checks is recomputed with a warning (the run's ``cache_warnings``),
never trusted. Old pickled entries (``*.pkl``, format 1) are never opened.

The folder is ``$REEDSIM_CACHE_DIR/stages`` or ``~/.cache/reedsim/stages`` (the property
tables of :mod:`rom._cache` live beside it), or the folder given with ``reedsim run --cache``.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import json
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from reedcore import plain
from reedcore.atomic import write_bytes
from reedsim import __version__

logger = logging.getLogger(__name__)

#: the format of an entry (in its header); entries of another format are misses
ENTRY_FORMAT = "reedsim-stage-cache 2"
SUFFIX = ".npz"
_MISSING = object()


@dataclass(frozen=True)
class Codec:
    """How one result type is stored: ``to_plain(value) -> tree`` and ``from_plain(tree) ->
    value`` (trees of :mod:`reedcore.plain`); ``from_plain`` raises on any unexpected field,
    type or shape. ``name`` is stored in the entry and must match on reading."""

    name: str
    to_plain: Callable
    from_plain: Callable


def _same(tree):
    return tree


#: a plain tree stored as it is (numbers, strings, lists, dicts, arrays, bytes)
PLAIN = Codec("plain", _same, _same)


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
    """A folder of stage results stored as plain data; ``enabled=False`` makes every lookup a
    miss.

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
        return self.folder / stage / f"{key}{SUFFIX}"

    def load(self, stage: str, key: str, codec: Codec = PLAIN):
        """The cached object, or ``None`` (absent, disabled, or unreadable: warned)."""
        if not self.enabled:
            self.events.append((stage, key, "off"))
            return None
        path = self.path(stage, key)
        value = self._read(path, stage, key, codec)
        if value is _MISSING:
            return None
        self.events.append((stage, key, "hit"))
        return value

    @staticmethod
    def header(stage: str, key: str, codec: Codec) -> dict:
        return {"format": ENTRY_FORMAT, "stage": stage, "key": key, "type": codec.name}

    def _read(self, path: Path, stage: str, key: str, codec: Codec):
        try:
            with open(path, "rb") as fh:
                blob = fh.read()
        except FileNotFoundError:
            self.events.append((stage, key, "miss"))
            return _MISSING
        except OSError as exc:
            return self._corrupt(path, stage, key, f"cannot read it ({exc.strerror})")
        try:
            tree = plain.unpack(blob)  # never unpickles
            if not isinstance(tree, dict) or set(tree) != {"header", "value"}:
                raise plain.PlainDataError("not a stage cache entry")
            if tree["header"] != self.header(stage, key, codec):
                raise plain.PlainDataError(f"wrong header {tree['header']!r}")
            value = codec.from_plain(tree["value"])
        except Exception as exc:  # noqa: BLE001 - any unreadable entry is recomputed
            return self._corrupt(path, stage, key, f"{type(exc).__name__}: {exc}")
        return value

    def _corrupt(self, path, stage, key, why):
        message = f"cache entry {path} is unreadable ({why}); recomputing"
        logger.warning(message)
        self.warnings.append(message)
        self.events.append((stage, key, "corrupt"))
        return _MISSING

    def save(self, stage: str, key: str, value, codec: Codec = PLAIN) -> None:
        """Write an entry atomically; a cache that cannot be written only logs a warning."""
        if not self.enabled:
            return
        path = self.path(stage, key)
        try:
            blob = plain.pack({"header": self.header(stage, key, codec),
                               "value": codec.to_plain(value)})
        except (plain.PlainDataError, TypeError, AttributeError, ValueError) as exc:
            logger.warning("stage %s: result cannot be cached (%s)", stage, exc)
            return
        try:
            write_bytes(path, blob)
        except OSError as exc:
            message = f"cannot write cache entry in {path.parent} ({exc.strerror})"
            logger.warning(message)
            self.warnings.append(message)

    def cached(self, stage: str, key: str, compute, codec: Codec = PLAIN):
        """``(value, hit)``: the cached value, or ``compute()`` saved under ``key``."""
        value = self.load(stage, key, codec)
        if value is not None:
            return value, True
        value = compute()
        self.save(stage, key, value, codec)
        return value, False
