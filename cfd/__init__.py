"""Quasi-steady 2D flow through the port and reed gap: effective flow and force areas.

Entry point: :func:`cfd.table.flow_table` (also :func:`flow_table` here), which solves the
flow sections of :mod:`geometry.sections` with a registered backend (:mod:`cfd.registry`):
``"potential"`` (free-streamline, :mod:`cfd.potential`) or ``"navier_stokes"``.
"""

from cfd.errors import FlowConvergenceError, FlowError
from cfd.registry import BACKENDS, SectionFlow, get_backend, register_backend
from cfd.table import FlowTable, default_lifts, flow_table, planar_to_3d

__all__ = ["BACKENDS", "FlowConvergenceError", "FlowError", "FlowTable", "SectionFlow",
           "default_lifts", "flow_table", "get_backend", "planar_to_3d", "register_backend"]
