"""How each cached stage result is stored (:class:`reedsim.pipeline.cache.Codec`).

The to-plain / from-plain pairs live beside their types in the stage packages
(``geometry.plain``, ``fem.plain``, ``cfd.plain``); :class:`FlowResult` (a pipeline type) and
the report's renders are converted here. Every reader checks type and shape and raises on
anything else, which the cache treats as a miss.
"""

from __future__ import annotations

import re

from reedcore import plain as p
from reedsim.pipeline.cache import Codec

__all__ = ["FLOW", "GEOMETRY", "MESH", "MODES", "file_name", "png"]


def _geometry_to(value):
    from geometry.plain import geometry_to_plain
    return geometry_to_plain(value)


def _geometry_from(tree):
    from geometry.plain import geometry_from_plain
    return geometry_from_plain(tree)


def _mesh_to(value):
    from geometry.plain import mesh_to_plain
    return mesh_to_plain(value)


def _mesh_from(tree):
    from geometry.plain import mesh_from_plain
    return mesh_from_plain(tree)


def _modes_to(value):
    from fem.plain import model_to_plain
    return model_to_plain(value)


def _modes_from(tree):
    from fem.plain import model_from_plain
    return model_from_plain(tree)


def _flow_to(value) -> dict:
    from cfd.plain import field_mesh_to_plain, table_to_plain

    return {"table": table_to_plain(value.table),
            "fields": [{"lift_m": float(lift), "mesh": field_mesh_to_plain(mesh)}
                       for lift, mesh in value.fields],
            "notes": list(value.notes)}


def _flow_from(tree):
    from cfd.plain import field_mesh_from_plain, table_from_plain
    from reedsim.pipeline.stages import FlowResult

    fields = []
    for i, item in enumerate(p.sequence(p.field(tree, "fields", "flow"), "flow.fields")):
        where = f"flow.fields[{i}]"
        fields.append((p.number(p.field(item, "lift_m", where), f"{where}.lift_m"),
                       field_mesh_from_plain(p.field(item, "mesh", where), f"{where}.mesh")))
    notes = p.sequence(p.field(tree, "notes", "flow"), "flow.notes")
    return FlowResult(table_from_plain(p.field(tree, "table", "flow"), "flow.table"),
                      tuple(fields),
                      tuple(p.string(n, f"flow.notes[{i}]") for i, n in enumerate(notes)))


GEOMETRY = Codec("geometry.ReedGeometry", _geometry_to, _geometry_from)
MESH = Codec("geometry.ReedMesh", _mesh_to, _mesh_from)
MODES = Codec("fem.StructuralModel", _modes_to, _modes_from)
FLOW = Codec("reedsim.pipeline.FlowResult", _flow_to, _flow_from)

# --- checkers for the report's render caches ------------------------------------------------

_PNG = b"\x89PNG\r\n\x1a\n"
_FILE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,120}")


def png(value, where: str) -> bytes:
    """PNG bytes (checked by signature)."""
    blob = p.raw_bytes(value, where)
    if not blob.startswith(_PNG):
        raise p.PlainDataError(f"{where}: not a PNG image")
    return blob


def file_name(value, where: str) -> str:
    """A plain file name (no folder, no leading dot): safe to join to an output folder."""
    name = p.string(value, where)
    if not _FILE_NAME.fullmatch(name) or ".." in name:
        raise p.PlainDataError(f"{where}: {name!r} is not a plain file name")
    return name
