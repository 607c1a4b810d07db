"""Bad parametric and geometric input: each raises GeometryError naming the entity."""

from __future__ import annotations

import numpy as np
import pytest

from geometry import GeometryError, Port, ReedGeometry, reed_geometry
from geometry import segments as seg
from tests.geometry.conftest import PORT, L, T, W

SQUARE = np.array([(0, -W / 2), (L, -W / 2), (L, W / 2), (0, W / 2)])
CLAMP = ((0.0, -W / 2), (0.0, W / 2))


def _make(outline=SQUARE, clamp=CLAMP, thickness=T, port=PORT, holes=()):
    return ReedGeometry(outline, holes, thickness, clamp, (port,))


@pytest.mark.parametrize("make, words", [
    (lambda: ReedGeometry.from_loops(
        (seg.Line((0, -W / 2), (L, -W / 2)), seg.Line((L, -W / 2), (L, W / 2)),
         seg.Line((L, W / 2), (0, W / 2))), thickness_m=T, clamp_line_m=CLAMP, ports=(PORT,)),
     "outline: open loop"),
    (lambda: _make(np.array([(0, -W / 2), (L, W / 2), (L, -W / 2), (0, W / 2)])),
     "outline: self-intersecting"),
    (lambda: _make(port=Port((0.0195, 0.0), 0.0065, 0.0)), "port 1 .* outside the planform"),
    (lambda: _make(port=Port((0.003, 0.0), 0.0065, 0.0)), "outside the planform"),
    (lambda: _make(clamp=((0.0, -W / 2), (0.001, W / 2))), "clamp line"),
    (lambda: _make(np.array([(0.001, -W / 2), (L, -W / 2), (L, W / 2), (0.001, W / 2)])),
     "clamp line: not on the outline"),
    (lambda: _make(thickness=0.0), "thickness_m"),
    (lambda: _make(thickness=-1e-4), "thickness_m"),
    (lambda: _make(holes=(np.array([(0.019, 0), (0.021, 0), (0.02, 0.001)]),)),
     "hole 1: not inside"),
    (lambda: Port((0.01, 0), -0.001, 0.0), "diameter_m"),
    (lambda: reed_geometry("oval", free_length_m=L, width_m=W, thickness_m=T, port=PORT),
     "unknown 'oval'"),
    (lambda: reed_geometry("tongue", free_length_m=0.004, width_m=W, thickness_m=T, port=PORT),
     "free_length_m"),
    (lambda: reed_geometry("necked_tongue", free_length_m=L, width_m=W, thickness_m=T,
                           port=PORT, neck_width_m=0.01, neck_length_m=0.005), "neck_width_m"),
    (lambda: reed_geometry("necked_tongue", free_length_m=L, width_m=W, thickness_m=T,
                           port=PORT, neck_width_m=0.006, neck_length_m=0.005,
                           fillet_radius_m=0.002), "fillet_radius_m"),
    (lambda: reed_geometry("tongue", free_length_m=L, width_m=W, thickness_m=T, port=PORT,
                           stop_lift_m=0.0), "stop_lift_m"),
])
def test_bad_geometry_raises_a_named_error(make, words):
    with pytest.raises(GeometryError, match=words):
        make()


def test_geometry_error_is_a_value_error():
    with pytest.raises(ValueError):
        _make(thickness=0.0)
