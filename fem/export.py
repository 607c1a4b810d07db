"""Write plate mode shapes and static deflections to VTK (.vtu) for reports."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem.model import StructuralModel


def mode_shape_arrays(model: StructuralModel) -> dict[str, np.ndarray]:
    """Vertex deflections: ``mode_<k>`` (mass-normalised) and ``static_port`` / ``static_point``
    (per metre of lift at the port centre)."""
    fields = model.fields
    mesh, _, dofs = fields._system()
    value = dofs.nodal_dofs[0]  # the deflection dof of every vertex
    out = {f"mode_{k + 1}": fields.mode_dofs[value, k] for k in range(fields.mode_dofs.shape[1])}
    out["static_port"] = fields.static_dofs[value, 0]
    out["static_point"] = fields.static_dofs[value, 1]
    return out


def write_modes_vtu(model: StructuralModel, path: str | Path) -> Path:
    """Write the mode shapes (as point data, and as z-displacement vectors) atomically."""
    import meshio

    path = Path(path)
    fields = model.fields
    pts = np.column_stack([fields.points_m, np.zeros(len(fields.points_m))])
    data = {}
    for name, w in mode_shape_arrays(model).items():
        data[name] = w
        data[f"{name}_displacement"] = np.column_stack([np.zeros_like(w), np.zeros_like(w), w])
    mesh = meshio.Mesh(pts, [("triangle", fields.triangles)], point_data=data,
                       field_data={f"frequency_hz_mode_{k + 1}": np.array([m.frequency_hz])
                                   for k, m in enumerate(model.modes)})
    from reedcore.atomic import atomic_path

    with atomic_path(path, suffix=".vtu") as tmp:
        mesh.write(tmp, file_format="vtu")
    return path
