"""Errors of the flow stage."""

from __future__ import annotations

from reedcore.errors import ReedsimError


class FlowError(ReedsimError, ValueError):
    """Bad input to a flow solve or table (names the field or lift and what was expected)."""


class FlowConvergenceError(ReedsimError, RuntimeError):
    """A flow solve that did not converge; the message says at which lift."""
