"""Errors of the geometry stage."""

from __future__ import annotations

from reedcore.errors import ReedsimError

__all__ = ["GeometryError", "ReedsimError"]  # ReedsimError: alias kept for one release


class GeometryError(ReedsimError, ValueError):
    """Invalid reed, port or CAD input (names the file, entity or field)."""
