"""A small on-disk cache for expensive, deterministic tables (property tables).

Entries are ``.npz`` files named by a SHA-256 of everything they depend on, written
atomically. An entry that cannot be read is recomputed (with a warning), never trusted.
The folder is ``$REEDSIM_CACHE_DIR`` or ``$XDG_CACHE_HOME/reedsim`` (``~/.cache/reedsim``).

Single property states (the cylinder-inlet state the shell balance moves,
:func:`rom.properties.with_inlet_temperature`) are stored too, but only where a process asks
for it (:func:`store_states`; ``reedsim run`` does): a state costs CoolProp 0.1 ms once it is
imported, and importing CoolProp costs 2.5-3 s, so a run whose tables are all cached should
not import it for the few states its cycles visit; a sweep, which visits thousands and has
CoolProp loaded anyway, would only pay for the files.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from pathlib import Path

import numpy as np

from reedcore.atomic import atomic_path

logger = logging.getLogger(__name__)

_STORE_STATES = False


def store_states(enabled: bool = True) -> None:
    """Keep single property states on disk in this process (:func:`states_stored`)."""
    global _STORE_STATES
    _STORE_STATES = bool(enabled)


def states_stored() -> bool:
    """True when single property states are read from and written to the disk cache."""
    return _STORE_STATES


def cache_dir() -> Path:
    env = os.environ.get("REEDSIM_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "reedsim"


def key_of(**parts) -> str:
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def load_arrays(kind: str, key: str) -> dict[str, np.ndarray] | None:
    path = cache_dir() / kind / f"{key}.npz"
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        if "_key" not in arrays or str(arrays["_key"]) != key:
            raise ValueError("key mismatch")
        return arrays
    except Exception as exc:  # noqa: BLE001 - any unreadable entry is recomputed
        logger.warning("cache entry %s is unreadable (%s); recomputing", path, exc)
        return None


def save_arrays(kind: str, key: str, arrays: dict[str, np.ndarray]) -> None:
    folder = cache_dir() / kind
    try:
        with atomic_path(folder / f"{key}.npz") as tmp, tmp.open("wb") as fh:
            np.savez(fh, _key=np.array(key), **arrays)
    except OSError as exc:
        logger.warning("could not write cache entry in %s (%s)", folder, exc)
