"""Errors of the cycle simulator and valve model."""

from __future__ import annotations

from reedcore.errors import ReedsimError


class ModelError(ReedsimError, ValueError):
    """Inputs the valve or cycle model cannot use (names the quantity)."""


class ConvergenceError(ReedsimError, RuntimeError):
    """The cycle did not reach a periodic steady state (says how far it got)."""
