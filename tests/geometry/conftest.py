"""Shared reeds for the geometry tests."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from geometry import Port, reed_geometry

DATA = Path(__file__).resolve().parents[1] / "data"
CAD = DATA / "cad"
MESHES = DATA / "meshes"

#: the default suction reed of reedsim/data/default_case.toml
L, W, T = 0.020, 0.009, 0.00015
PORT = Port((0.0155, 0.0), 0.0065, 0.0005)
#: the CAD sample reed (tests/data/cad/README.md): the default reed with a 1 mm rivet hole
HOLE = (0.003, 0.0, 0.001)
SAMPLE_AREA_M2 = (L - W / 2) * W + math.pi * (W / 2) ** 2 / 2 - math.pi * HOLE[2] ** 2


@pytest.fixture(scope="session")
def tongue():
    return reed_geometry("tongue", free_length_m=L, width_m=W, thickness_m=T, port=PORT)


@pytest.fixture(scope="session")
def sample_reed():
    return reed_geometry("tongue", free_length_m=L, width_m=W, thickness_m=T, port=PORT,
                         holes=[HOLE])
