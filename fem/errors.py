"""Errors of the plate FEM stage."""

from __future__ import annotations

from reedcore.errors import ReedsimError


class FEMError(ReedsimError, ValueError):
    """Invalid plate-FEM input (names the field or mesh entity and what was expected)."""
