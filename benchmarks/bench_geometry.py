"""Geometry benchmark: ``python benchmarks/bench_geometry.py`` prints one JSON object.

- mesh the default suction reed at the FEM's resolution, about 20k Morley plate dofs
  (vertices + edges; element 0.22 mm, refined 0.15 mm: ~5k vertices, ~10k triangles),
  target <= 0.5 s;
- import the STEP sample (tests/data/cad/reed.step), target <= 2 s.
Times are the minimum of several repeats (the machine is shared).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from geometry import Port, mesh_reed, read_cad, reed_geometry  # noqa: E402

REPEATS = 5


def _load() -> float | None:
    try:
        return float(Path("/proc/loadavg").read_text().split()[0])
    except OSError:
        return None


def _best(func):
    times, result = [], None
    for _ in range(REPEATS):
        t = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - t)
    return min(times), result


def _gmsh_baseline(nodes: int) -> float:
    """Plain gmsh on a rectangle with the same node count: shows the machine's load."""
    import gmsh

    def run():
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.model.occ.addRectangle(0, 0, 0, 0.020, 0.009)
            gmsh.model.occ.synchronize()
            gmsh.option.setNumber("Mesh.MeshSizeMax", (0.020 * 0.009 / nodes / 0.866) ** 0.5)
            gmsh.option.setNumber("Mesh.Algorithm", 5)
            gmsh.model.mesh.generate(2)
        finally:
            gmsh.finalize()

    return _best(run)[0]


def main() -> None:
    port = Port((0.0155, 0.0), 0.0065, 0.0005)
    reed = reed_geometry("tongue", free_length_m=0.020, width_m=0.009, thickness_m=0.00015,
                         port=port)
    t_mesh, mesh = _best(lambda: mesh_reed(reed, element_size_m=2.2e-4, refined_size_m=1.5e-4))
    t_default, default = _best(lambda: mesh_reed(reed, element_size_m=5e-4,
                                                 refined_size_m=2.5e-4))
    t_step, g = _best(lambda: read_cad(ROOT / "tests/data/cad/reed.step", port=port))
    out = {
        "mesh_20k_dofs_s": t_mesh, "mesh_20k_dofs_target_s": 0.5,
        "mesh_20k_vertices": mesh.n_vertices, "mesh_20k_triangles": len(mesh.triangles),
        "mesh_20k_morley_dofs": mesh.plate_dofs_morley,
        "mesh_20k_min_angle_deg": mesh.min_angle_deg,
        "mesh_20k_area_rel_error": mesh.area_m2 / reed.area_m2 - 1,
        "gmsh_baseline_same_nodes_s": _gmsh_baseline(mesh.n_vertices),
        "load_average_1min": _load(),
        "mesh_default_case_s": t_default, "mesh_default_case_triangles": len(default.triangles),
        "mesh_default_case_area_rel_error": default.area_m2 / reed.area_m2 - 1,
        "step_import_s": t_step, "step_import_target_s": 2.0,
        "step_area_m2": g.area_m2,
        "repeats": REPEATS,
    }
    out["targets_met"] = bool(t_mesh <= 0.5 and t_step <= 2.0)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
