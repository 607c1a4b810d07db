""":class:`FlowTable` and the backends' flow fields (``meshio.Mesh``) as plain data and back.

``*_to_plain`` returns a tree of numbers, strings, lists and numpy arrays
(:mod:`reedcore.plain`); ``*_from_plain`` checks every field's type and shape before it builds
the object (the table's constructor then checks the lift column again). Used by the stage
cache, which must not run code when it reads an entry.
"""

from __future__ import annotations

import numpy as np

from cfd.table import FlowTable
from reedcore import plain as p

__all__ = ["field_mesh_from_plain", "field_mesh_to_plain", "table_from_plain", "table_to_plain"]

#: meshio cell types a flow field may hold, with their node counts
CELL_NODES = {"triangle": 3, "quad": 4, "triangle6": 6, "quad9": 9, "line": 2}


def _info_value(value, where):
    if value is None or isinstance(value, bool | int | float | str | np.ndarray):
        return value
    if isinstance(value, list):
        return [_info_value(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        return {str(k): _info_value(v, f"{where}.{k}") for k, v in value.items()}
    raise p.PlainDataError(f"{where}: expected a number, string, list or array, "
                           f"got {type(value).__name__}")


def table_to_plain(table: FlowTable) -> dict:
    return {
        "lift_m": table.lift_m, "effective_flow_area_m2": table.effective_flow_area_m2,
        "effective_force_area_m2": table.effective_force_area_m2,
        "backend": table.backend, "section": table.section,
        "reynolds_number": None if table.reynolds_number is None else
        float(table.reynolds_number),
        "geometry_hash": table.geometry_hash, "port_area_m2": float(table.port_area_m2),
        "port_diameter_m": float(table.port_diameter_m), "notes": list(table.notes),
        "info": [dict(i) for i in table.info],
    }


def table_from_plain(tree, where: str = "flow table") -> FlowTable:
    def f(name):
        return p.field(tree, name, where)

    lift = p.array(f("lift_m"), f"{where}.lift_m", ndim=1)
    n = (len(lift),)
    info = p.sequence(f("info"), f"{where}.info")
    for i, row in enumerate(info):
        if not isinstance(row, dict):
            raise p.PlainDataError(f"{where}.info[{i}]: expected a table")
        _info_value(row, f"{where}.info[{i}]")
    return FlowTable(
        lift_m=lift,
        effective_flow_area_m2=p.array(f("effective_flow_area_m2"),
                                       f"{where}.effective_flow_area_m2", shape=n),
        effective_force_area_m2=p.array(f("effective_force_area_m2"),
                                        f"{where}.effective_force_area_m2", shape=n),
        backend=p.string(f("backend"), f"{where}.backend"),
        section=p.string(f("section"), f"{where}.section"),
        reynolds_number=p.number(f("reynolds_number"), f"{where}.reynolds_number",
                                 optional=True),
        geometry_hash=p.string(f("geometry_hash"), f"{where}.geometry_hash"),
        port_area_m2=p.number(f("port_area_m2"), f"{where}.port_area_m2"),
        port_diameter_m=p.number(f("port_diameter_m"), f"{where}.port_diameter_m"),
        notes=tuple(p.string(s, f"{where}.notes[{i}]")
                    for i, s in enumerate(p.sequence(f("notes"), f"{where}.notes"))),
        info=tuple(info),
    )


def field_mesh_to_plain(mesh) -> dict:
    """A ``meshio.Mesh`` of a flow field: points, cell blocks, point and cell data."""
    return {
        "points": np.asarray(mesh.points),
        "cells": [{"type": block.type, "data": np.asarray(block.data)} for block in mesh.cells],
        "point_data": {str(k): np.asarray(v) for k, v in mesh.point_data.items()},
        "cell_data": {str(k): [np.asarray(a) for a in v] for k, v in mesh.cell_data.items()},
    }


def field_mesh_from_plain(tree, where: str = "flow field"):
    import meshio

    def f(name):
        return p.field(tree, name, where)

    points = p.array(f("points"), f"{where}.points", ndim=2, finite=False)
    if points.shape[1] not in (2, 3):
        raise p.PlainDataError(f"{where}.points: expected 2 or 3 columns")
    cells = []
    for i, block in enumerate(p.sequence(f("cells"), f"{where}.cells")):
        kind = p.string(p.field(block, "type", f"{where}.cells[{i}]"), f"{where}.cells[{i}].type")
        if kind not in CELL_NODES:
            raise p.PlainDataError(f"{where}.cells[{i}].type: expected one of "
                                   f"{sorted(CELL_NODES)}, got {kind!r}")
        data = p.indices(p.field(block, "data", f"{where}.cells[{i}]"),
                         f"{where}.cells[{i}].data", size=len(points),
                         shape=(None, CELL_NODES[kind]))
        cells.append((kind, data))
    point_data = f("point_data")
    cell_data = f("cell_data")
    if not isinstance(point_data, dict) or not isinstance(cell_data, dict):
        raise p.PlainDataError(f"{where}: point_data and cell_data must be tables")
    for name, arr in point_data.items():
        arr = p.array(arr, f"{where}.point_data.{name}", finite=False)
        if arr.ndim not in (1, 2) or len(arr) != len(points):
            raise p.PlainDataError(f"{where}.point_data.{name}: expected one row per point")
    for name, arrays in cell_data.items():
        arrays = p.sequence(arrays, f"{where}.cell_data.{name}", length=len(cells))
        for (_kind, data), arr in zip(cells, arrays, strict=True):
            arr = p.array(arr, f"{where}.cell_data.{name}", finite=False)
            if arr.ndim not in (1, 2) or len(arr) != len(data):
                raise p.PlainDataError(f"{where}.cell_data.{name}: expected one row per cell")
    return meshio.Mesh(points, cells, point_data=point_data, cell_data=cell_data)
