"""Error hierarchy shared by every stage.

The base lives in the lowest stage so that every stage can subclass it without
importing a higher one (imports go geometry -> fem, cfd -> rom -> reedsim).
"""

from __future__ import annotations


class ReedsimError(Exception):
    """Base of every error raised on purpose by reedsim."""


class GeometryError(ReedsimError, ValueError):
    """Invalid reed, port or CAD input (names the file, entity or field)."""
