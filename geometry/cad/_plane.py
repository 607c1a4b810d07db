"""The planform plane of a flat solid: a 2D basis, and checks of flatness."""

from __future__ import annotations

import numpy as np

from geometry.errors import GeometryError

#: relative tolerance for "parallel", "same area" and "prism volume" of a flat solid
FLAT_RTOL = 1e-6


def basis(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit normal (largest component made positive) and in-plane axes ``e1``, ``e2``.

    ``e1`` is the file's x axis projected on the plane (its y axis if x is nearly normal),
    ``e2 = n x e1``: a reed drawn in the xy plane keeps its file coordinates.
    """
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    if n[np.argmax(np.abs(n))] < 0:
        n = -n
    ref = np.eye(3)[0] if abs(n[0]) < 0.9 else np.eye(3)[1]
    e1 = ref - (ref @ n) * n
    e1 /= np.linalg.norm(e1)
    return n, e1, np.cross(n, e1)


def check_flat(source, *, area_a, area_b, normal_a, normal_b, thickness, volume) -> None:
    """Two large faces parallel and equal, and the volume that of a prism between them."""
    if abs(abs(np.dot(normal_a, normal_b)) - 1) > FLAT_RTOL:
        raise GeometryError(f"{source}: non-flat solid: its two largest faces are not parallel")
    if abs(area_a - area_b) > FLAT_RTOL * area_a * 10:
        raise GeometryError(f"{source}: non-flat solid: its two largest faces differ in area "
                            f"({area_a:.6g} and {area_b:.6g} m^2)")
    if not thickness > 0:
        raise GeometryError(f"{source}: zero thickness: its two largest faces coincide")
    if abs(volume - area_a * thickness) > 1e-4 * volume:
        raise GeometryError(f"{source}: non-flat solid: volume {volume:.6g} m^3 is not face "
                            f"area x thickness ({area_a * thickness:.6g} m^3)")
