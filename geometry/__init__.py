"""Reed planform, port, seat and stop geometry; meshing with tagged regions.

Entry points: :func:`reed_geometry` (parametric shapes), :func:`read_cad` (STEP, STL, DXF)
-> :class:`ReedGeometry`; :func:`mesh_reed` -> :class:`ReedMesh`.
"""

from geometry.cad import read_cad
from geometry.errors import GeometryError, ReedsimError
from geometry.mesh import ReedMesh, mesh_reed
from geometry.reed import Port, ReedGeometry
from geometry.shapes import SHAPES, reed_geometry

__all__ = ["GeometryError", "Port", "ReedGeometry", "ReedMesh", "ReedsimError", "SHAPES",
           "mesh_reed", "read_cad", "reed_geometry"]
