"""Kirchhoff plate FEM of the reed (scikit-fem): modes, port referral, stiffness and stress.

Entry point: :func:`solve_modes` (a ``geometry.ReedMesh``) or :func:`solve_plate` (a plain
scikit-fem mesh with clamp facets and port elements). Result: :class:`StructuralModel`.
"""

from fem.errors import FEMError
from fem.model import Mode, StressPeak, StructuralModel
from fem.solver import PlateMaterial, solve_modes, solve_plate

__all__ = ["FEMError", "Mode", "PlateMaterial", "StressPeak", "StructuralModel", "solve_modes",
           "solve_plate"]
