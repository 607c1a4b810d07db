"""The CLI starts fast: building the parser imports no stage numerics (gmsh, the FEM,
scipy.sparse, numba, CoolProp); each command imports what it needs when it runs."""

import subprocess
import sys

HEAVY = ["gmsh", "fem.solver", "scipy.sparse", "numba", "CoolProp", "pyvista", "matplotlib",
         "dask", "cfd.navier_stokes", "rom._kernels"]


def test_building_the_parser_imports_no_heavy_module():
    code = ("import sys; from reedsim.cli import build_parser; build_parser(); "
            f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "", f"imported at CLI start-up: {out}"
