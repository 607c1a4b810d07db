"""Shared builders for the plate-FEM tests: scikit-fem meshes of cantilever plates and strips,
reference tables (tests/data/reference, sources in its README.md), and a gmsh reed."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "reference"

# Steel-like constants; the frequency parameters tested are independent of them.
E, NU, RHO, H = 2.0e11, 0.3, 7800.0, 1.0e-3


def read_reference(name: str) -> list[dict]:
    with open(REFERENCE / name, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def material(nu=NU, thickness=H):
    from fem import PlateMaterial

    return PlateMaterial(thickness, E, nu, RHO)


def frequency_parameter(model, length_m, mat) -> np.ndarray:
    """lambda = omega a^2 sqrt(rho h / D)."""
    return (2 * np.pi * model.frequencies_hz * length_m**2
            * np.sqrt(mat.mass_per_area_kg_m2 / mat.bending_stiffness_n_m))


def cantilever(mesh, *, port_center, port_radius, element, n_modes=6, mat=None, clamp_x=0.0):
    """Solve a plate clamped on its facets at x = clamp_x, port disk of elements near a point."""
    from fem import solve_plate
    from fem.locate import locate

    mat = mat or material()
    size = np.ptp(mesh.p, axis=1).max()
    clamp = mesh.facets_satisfying(lambda x: np.abs(x[0] - clamp_x) < 1e-9 * size)
    mid = mesh.p[:, mesh.t].mean(axis=1)
    near = np.hypot(mid[0] - port_center[0], mid[1] - port_center[1]) < port_radius
    near[locate(mesh.p, mesh.t, np.reshape(port_center, (2, 1)))] = True  # coarse meshes
    port = np.flatnonzero(near)
    return solve_plate(mesh, clamp_facets=clamp, port_center_m=port_center, port_elements=port,
                       material=mat, n_modes=n_modes, element=element)


def square_mesh(n: int, a: float, *, pattern: str = "tensor"):
    """Square [0, a]^2: 'tensor' (n x n squares, one diagonal) or 'symmetric' (crossed, exactly
    mirror-symmetric about y = a/2; n a power of 2)."""
    from skfem import MeshTri

    if pattern == "tensor":
        return MeshTri.init_tensor(np.linspace(0, a, n + 1), np.linspace(0, a, n + 1))
    return MeshTri.init_symmetric().refined(int(np.log2(n))).scaled(a)


def strip_mesh(ratio: int, width: float, ny: int = 4):
    from skfem import MeshTri

    return MeshTri.init_tensor(np.linspace(0, ratio * width, ny * ratio + 1),
                               np.linspace(-width / 2, width / 2, ny + 1))


@pytest.fixture(scope="session")
def square_reference():
    rows = read_reference("plate_cantilever_square.csv")
    return {
        "lambda": np.array([float(r["lambda_ritz_converged"]) for r in rows]),
        "type": [r["type"] for r in rows],
    }


@pytest.fixture(scope="session")
def suction_reed_mesh():
    """The default case's suction reed (tongue 20 x 9 x 0.15 mm, port 6.5 mm at 15.5 mm)."""
    from geometry import Port, mesh_reed, reed_geometry

    g = reed_geometry("tongue", free_length_m=0.020, width_m=0.009, thickness_m=0.15e-3,
                      port=Port(center_m=(0.0155, 0.0), diameter_m=0.0065,
                                seat_land_width_m=0.0005))
    return mesh_reed(g, element_size_m=1.0e-3, refined_size_m=0.5e-3)


STEEL = dict(youngs_modulus_pa=2.06e11, poisson_ratio=0.30, density_kg_m3=7850.0)


@pytest.fixture(scope="session")
def suction_reed_model(suction_reed_mesh):
    from fem import solve_modes

    return solve_modes(suction_reed_mesh, n_modes=6, element="argyris", **STEEL)
