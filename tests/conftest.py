"""Suite-wide fixtures.

Tests never read or write the user's cache: ``$REEDSIM_CACHE_DIR`` (the rom property tables,
CoolProp's fluid list and the stage cache all live under it, see ``rom/_cache.py`` and
``reedsim/cache.py``) and ``$XDG_CACHE_HOME`` point to one temporary folder per test session,
set before any test runs (subprocesses inherit it). ``$MPLCONFIGDIR`` too (matplotlib's font
cache). The numba cache (``__pycache__`` beside the sources, or ``$NUMBA_CACHE_DIR``) is the
package's compiled code, not user data, and is left alone.
"""

from __future__ import annotations

import pytest

_CACHE_VARS = ("REEDSIM_CACHE_DIR", "XDG_CACHE_HOME", "MPLCONFIGDIR")


@pytest.fixture(scope="session", autouse=True)
def _private_caches(tmp_path_factory):
    root = tmp_path_factory.mktemp("caches")
    with pytest.MonkeyPatch.context() as mp:
        for name in _CACHE_VARS:
            folder = root / name.lower()
            folder.mkdir()
            mp.setenv(name, str(folder))
        yield root

