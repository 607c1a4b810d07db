"""Remake the regression meshes: ``python tests/data/meshes/make_meshes.py``.

Each case folder gets ``reed.msh`` (gmsh 2.2 ASCII written by meshio from
``ReedMesh.to_meshio()``; physical tags 1 clamp, 10 plate, 11 port, 12 land) and
``case.json`` (the parameters that made it, the tool versions, and its invariants). The tests
recompute the invariants from ``reed.msh``, compare them with ``case.json``, and mesh the same
parameters afresh to compare again with stated tolerances (never the file bytes).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path.insert(0, str(ROOT))

CASES = {
    "tongue_suction": {
        "shape": "tongue", "free_length_m": 0.020, "width_m": 0.009, "thickness_m": 0.00015,
        "port": {"center_m": [0.0155, 0.0], "diameter_m": 0.0065, "seat_land_width_m": 0.0005},
        "element_size_m": 0.001, "refined_size_m": 0.0005, "order": 1,
    },
    "necked_tongue_hole_p2": {
        "shape": "necked_tongue", "free_length_m": 0.018, "width_m": 0.008,
        "thickness_m": 0.0002, "neck_width_m": 0.005, "neck_length_m": 0.004,
        "fillet_radius_m": 0.0008, "holes": [[0.002, 0.0, 0.0007]],
        "port": {"center_m": [0.0125, 0.0], "diameter_m": 0.005, "seat_land_width_m": 0.0004},
        "element_size_m": 0.001, "refined_size_m": 0.0005, "order": 2,
    },
    "step_sample": {
        "file": "../../cad/reed.step",
        "port": {"center_m": [0.0155, 0.0], "diameter_m": 0.0065, "seat_land_width_m": 0.0005},
        "element_size_m": 0.001, "refined_size_m": 0.0005, "order": 1,
    },
}


def build(folder: Path, params: dict):
    """The ReedMesh of a case's parameters (also used by the tests)."""
    from geometry import Port, mesh_reed, read_cad, reed_geometry

    port = Port(tuple(params["port"]["center_m"]), params["port"]["diameter_m"],
                params["port"]["seat_land_width_m"])
    if "file" in params:
        geom = read_cad(folder / params["file"], port=port)
    else:
        keys = ("free_length_m", "width_m", "thickness_m", "neck_width_m", "neck_length_m",
                "fillet_radius_m")
        geom = reed_geometry(params["shape"], port=port,
                             holes=[tuple(h) for h in params.get("holes", [])],
                             **{k: params[k] for k in keys if k in params})
    return mesh_reed(geom, element_size_m=params["element_size_m"],
                     refined_size_m=params["refined_size_m"], order=params["order"])


def invariants(path: Path) -> dict:
    """Invariants of a stored mesh file, from the file alone (meshio)."""
    import meshio
    import numpy as np

    m = meshio.read(path)
    pts = m.points[:, :2]
    out = {"nodes": int(len(pts))}
    phys = m.cell_data_dict["gmsh:physical"]
    for block in m.cells:
        tags = phys[block.type]
        if block.type.startswith("triangle"):
            tri = block.data[:, :3]
            p = pts[tri]
            d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
            area = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
            out["triangles"] = int(len(tri))
            out["min_signed_area_m2"] = float(area.min())
            out["area_m2"] = float(area.sum())
            for name, code in (("plate", 10), ("port", 11), ("land", 12)):
                out[f"{name}_triangles"] = int((tags == code).sum())
                out[f"{name}_area_m2"] = float(area[tags == code].sum())
            ang = []
            for k in range(3):
                u = p[:, (k + 1) % 3] - p[:, k]
                v = p[:, (k + 2) % 3] - p[:, k]
                c = (u * v).sum(1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1)
                ang.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
            out["min_angle_deg"] = float(np.min(ang))
        else:
            e = block.data[:, :2]
            out["clamp_edges"] = int(len(e))
            out["clamp_length_m"] = float(np.linalg.norm(pts[e[:, 1]] - pts[e[:, 0]],
                                                         axis=1).sum())
    return out


def main() -> None:
    import gmsh
    import meshio

    for name, params in CASES.items():
        folder = HERE / name
        folder.mkdir(exist_ok=True)
        mesh = build(folder, params)
        mesh.to_meshio().write(folder / "reed.msh", file_format="gmsh22", binary=False)
        record = {"parameters": params,
                  "versions": {"gmsh": gmsh.__version__, "meshio": meshio.__version__},
                  "port_center_m": list(mesh.points_m[mesh.port_center_node]),
                  "geometry_area_m2": mesh.geometry.area_m2,
                  "invariants": invariants(folder / "reed.msh")}
        (folder / "case.json").write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
