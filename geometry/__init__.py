"""Reed planform, port, seat and stop geometry; meshing with tagged regions."""

from geometry.errors import GeometryError, ReedsimError

__all__ = ["GeometryError", "ReedsimError"]
