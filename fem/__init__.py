"""Kirchhoff plate FEM of the reed (scikit-fem)."""
