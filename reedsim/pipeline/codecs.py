"""How each cached stage result is stored (:class:`reedsim.pipeline.cache.Codec`).

The to-plain / from-plain pairs live beside their types in the stage packages
(``geometry.plain``, ``fem.plain``, ``cfd.plain``); :class:`FlowResult` (a pipeline type),
the cycle results (:func:`cycle_codec`, :data:`ENTITLEMENT`) and the report's renders are
converted here. Every reader checks type and shape and raises on anything else, which the
cache treats as a miss.

A :class:`rom.cycle.CycleResult` is stored without its ``inputs`` (valve models, gas model,
kinematics): the cycle stage builds them from the case on every run anyway, and the entry's
key hashes everything they are built from, so :func:`cycle_codec` is made per lookup with
the inputs of that lookup and the reader attaches them.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from reedcore import plain as p
from reedsim.pipeline.cache import Codec

__all__ = ["ENTITLEMENT", "FLOW", "GEOMETRY", "MESH", "MODES", "cycle_codec", "file_name",
           "png"]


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
            "notes": list(value.notes),
            "curves": [{"lift_m": float(lift), "curves": {str(k): np.asarray(v, float)
                                                          for k, v in curves.items()}}
                       for lift, curves in value.curves]}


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
                      tuple(p.string(n, f"flow.notes[{i}]") for i, n in enumerate(notes)),
                      _curves_from(tree))


def _curves_from(tree) -> tuple:
    """The report curves of a flow entry; ``()`` for an entry written before they were kept
    (the report then re-solves what it draws: same key, so no recomputed stage)."""
    if not isinstance(tree, dict) or "curves" not in tree:
        return ()
    out = []
    for i, item in enumerate(p.sequence(tree["curves"], "flow.curves")):
        where = f"flow.curves[{i}]"
        lift = p.number(p.field(item, "lift_m", where), f"{where}.lift_m")
        named = p.field(item, "curves", where)
        if not isinstance(named, dict):
            raise p.PlainDataError(f"{where}.curves: expected a table of arrays")
        out.append((lift, {str(k): p.array(v, f"{where}.curves.{k}", shape=(None, 2))
                           for k, v in named.items()}))
    return tuple(out)


GEOMETRY = Codec("geometry.ReedGeometry", _geometry_to, _geometry_from)
MESH = Codec("geometry.ReedMesh", _mesh_to, _mesh_from)
MODES = Codec("fem.StructuralModel", _modes_to, _modes_from)
FLOW = Codec("reedsim.pipeline.FlowResult", _flow_to, _flow_from)

# --- cycle results ------------------------------------------------------------------------

#: the traces of a CycleResult: one value per output sample
_TRACES = ("theta_deg", "volume_m3", "pressure_pa", "temperature_k", "suction_lift_m",
           "discharge_lift_m", "suction_mass_flow_kg_s", "discharge_mass_flow_kg_s",
           "suction_side_pressure_pa", "discharge_side_pressure_pa")
_COUNTER_INTS = ("steps", "rhs_evaluations", "rejected_steps", "events")
_COUNTER_FLOATS = ("discharge_back_enthalpy_j_kg", "cylinder_inlet_temperature_k")
_IMPACT_KEYS = {"crank_angle_deg": "float", "kind": "str", "velocity_m_s": "float",
                "stress_pa": "float | None", "chatter": "bool"}


def _record_to(value) -> dict:
    """A flat dataclass (or dict) of numbers, strings and None as a dict, in field order."""
    items = value.items() if isinstance(value, dict) else \
        ((f.name, getattr(value, f.name)) for f in dataclasses.fields(value))
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in items}


def _scalar(value, kinds: str, where: str):
    """``value`` checked against a type annotation ``kinds`` ("float | None", "int", ...)."""
    allowed = {k.strip() for k in kinds.split("|")}
    if value is None:
        if "None" in allowed:
            return None
        raise p.PlainDataError(f"{where}: expected {kinds}, got None")
    if "bool" in allowed and isinstance(value, bool):
        return value
    if "int" in allowed and isinstance(value, int) and not isinstance(value, bool):
        return value
    if "float" in allowed and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if "str" in allowed and isinstance(value, str):
        return value
    raise p.PlainDataError(f"{where}: expected {kinds}, got {type(value).__name__}")


def _record_from(cls, tree, where: str, *, special=None):
    """An instance of the flat dataclass ``cls`` from its dict: exactly its fields, each of the
    type its annotation names (``special``: field -> reader, for the fields that are not
    scalars)."""
    special = special or {}
    if not isinstance(tree, dict):
        raise p.PlainDataError(f"{where}: expected a table, got {type(tree).__name__}")
    names = [f.name for f in dataclasses.fields(cls)]
    if list(tree) != names:
        raise p.PlainDataError(f"{where}: expected the fields {names}, got {list(tree)}")
    values = {}
    for f in dataclasses.fields(cls):
        reader = special.get(f.name)
        values[f.name] = (reader(tree[f.name], f"{where}.{f.name}") if reader else
                          _scalar(tree[f.name], str(f.type), f"{where}.{f.name}"))
    return cls(**values)


def _impacts_from(value, where: str) -> tuple:
    out = []
    for i, item in enumerate(p.sequence(value, where)):
        w = f"{where}[{i}]"
        if not isinstance(item, dict) or list(item) != list(_IMPACT_KEYS):
            raise p.PlainDataError(f"{w}: expected the fields {list(_IMPACT_KEYS)}")
        out.append({k: _scalar(item[k], t, f"{w}.{k}") for k, t in _IMPACT_KEYS.items()})
    return tuple(out)


def _cycle_to(value) -> dict:
    tree = {name: getattr(value, name) for name in _TRACES}
    for name in ("valve_states", "suction_modal_coordinates", "discharge_modal_coordinates",
                 "final_state", "final_flags", "impacts"):
        tree[name] = getattr(value, name)
    for name in ("performance", "suction", "discharge", "suction_events", "discharge_events"):
        tree[name] = _record_to(getattr(value, name))
    for name in ("suction", "discharge"):
        tree[name]["impacts"] = [_record_to(i) for i in getattr(value, name).impacts]
    tree["cycles_to_converge"] = value.cycles_to_converge
    tree["counters"] = _record_to(value.counters)
    # the gas state the solve ended with (the shell balance moves the cylinder inlet): read
    # back as it was, so a warm run needs no CoolProp to re-derive it
    tree["inlet_gas"] = {"rating": _record_to(value.inputs.gas.rating),
                         "params": value.inputs.gas.params}
    return tree


def _inlet_gas_from(tree, inputs, t_in: float, where: str):
    """The gas model a cycle ended with: the inputs' own, or (shell balance) the same model
    at the stored cylinder inlet; anything else is not this entry's gas."""
    from rom.properties import INLET_FIELDS, GasModel, RatingProperties

    if not isinstance(tree, dict) or list(tree) != ["rating", "params"]:
        raise p.PlainDataError(f"{where}: expected the fields ['rating', 'params']")
    gas = inputs.gas
    rating = _record_from(RatingProperties, tree["rating"], f"{where}.rating")
    params = p.array(tree["params"], f"{where}.params", shape=gas.params.shape)
    if rating == gas.rating and params.tobytes() == gas.params.tobytes():
        return gas
    moved = {f.name for f in dataclasses.fields(rating)
             if getattr(rating, f.name) != getattr(gas.rating, f.name)}
    if inputs.shell_balance is None or not moved <= set(INLET_FIELDS) or \
            rating.inlet_temperature_k != t_in:
        raise p.PlainDataError(f"{where}: the stored gas state is not the inputs' "
                               f"(fields {sorted(moved)} differ)")
    return GasModel(gas.kind, gas.fluid, params, gas.tables, rating)


def _cycle_from(tree, inputs):
    from rom.cycle import CycleFigures, CycleResult, ValveSummary
    from rom.events import ValveEvents

    w = "cycle"
    expected = {*_TRACES, "valve_states", "suction_modal_coordinates",
                "discharge_modal_coordinates", "final_state", "final_flags", "impacts",
                "performance", "suction", "discharge", "suction_events", "discharge_events",
                "cycles_to_converge", "counters", "inlet_gas"}
    if not isinstance(tree, dict) or set(tree) != expected:
        raise p.PlainDataError(f"{w}: expected the fields {sorted(expected)}")
    n = inputs.solver.output_points
    out = {name: p.array(tree[name], f"{w}.{name}", shape=(n,), finite=False)
           for name in _TRACES}
    out["valve_states"] = p.array(tree["valve_states"], f"{w}.valve_states", kind="i",
                                  shape=(n, 2))
    for valve in ("suction", "discharge"):
        name = f"{valve}_modal_coordinates"
        modes = len(getattr(inputs, valve).modes)
        out[name] = p.array(tree[name], f"{w}.{name}", shape=(n, modes), finite=False)
    out["final_state"] = p.array(tree["final_state"], f"{w}.final_state", ndim=1, finite=False)
    out["final_flags"] = p.array(tree["final_flags"], f"{w}.final_flags", ndim=1)
    out["impacts"] = p.array(tree["impacts"], f"{w}.impacts", ndim=2)
    out["performance"] = _record_from(CycleFigures, tree["performance"], f"{w}.performance")
    for valve in ("suction", "discharge"):
        out[valve] = _record_from(ValveSummary, tree[valve], f"{w}.{valve}",
                                  special={"impacts": _impacts_from})
        out[f"{valve}_events"] = _record_from(ValveEvents, tree[f"{valve}_events"],
                                              f"{w}.{valve}_events")
    out["cycles_to_converge"] = p.integer(tree["cycles_to_converge"],
                                          f"{w}.cycles_to_converge", minimum=0)
    counters = tree["counters"]
    keys = [*_COUNTER_INTS, *_COUNTER_FLOATS]
    if not isinstance(counters, dict) or list(counters) != keys:
        raise p.PlainDataError(f"{w}.counters: expected the fields {keys}")
    out["counters"] = {k: (p.integer(counters[k], f"{w}.counters.{k}") if k in _COUNTER_INTS
                           else p.number(counters[k], f"{w}.counters.{k}", finite=False))
                       for k in keys}
    t_in = out["counters"]["cylinder_inlet_temperature_k"]
    # the shell balance moved the cylinder inlet during the solve: a computed result carries
    # the inputs it ended with, so the read-back one must too (the report's port Reynolds
    # number reads the inlet gas's viscosity from them)
    gas = _inlet_gas_from(tree["inlet_gas"], inputs, t_in, f"{w}.inlet_gas")
    if gas is not inputs.gas:
        inputs = dataclasses.replace(inputs, gas=gas)
    return CycleResult(inputs=inputs, **out)


def cycle_codec(inputs) -> Codec:
    """How a :class:`rom.cycle.CycleResult` of ``inputs`` is stored (everything but its
    inputs, which the reader attaches after checking every field against them)."""
    return Codec("rom.cycle.CycleResult", _cycle_to, lambda tree: _cycle_from(tree, inputs))


_ENTITLEMENT_FIELDS = {"delta_eer_btu_per_wh": "float | None", "delta_eer_percent":
                       "float | None", "mass_flow_kg_s": "float", "eer_btu_per_wh": "float",
                       "reason": "str | None", "cycles_to_converge": "int"}
_ENTITLEMENT_NAMES = tuple(f"{valve}_{kind}" for valve in ("suction", "discharge")
                           for kind in ("no_flutter", "instantaneous_opening"))


def _entitlement_to(value) -> dict:
    return {name: dict(row) for name, row in value.values.items()}


def _entitlement_from(tree):
    from rom.cycle import Entitlement

    if not isinstance(tree, dict) or set(tree) != set(_ENTITLEMENT_NAMES):
        raise p.PlainDataError(f"entitlement: expected the fields {list(_ENTITLEMENT_NAMES)}")
    values = {}
    for name, row in tree.items():
        where = f"entitlement.{name}"
        failed = ["delta_eer_btu_per_wh", "delta_eer_percent", "reason"]  # not rerun
        if not isinstance(row, dict) or list(row) not in (list(_ENTITLEMENT_FIELDS), failed):
            raise p.PlainDataError(f"{where}: expected the fields {list(_ENTITLEMENT_FIELDS)}")
        values[name] = {k: _scalar(v, _ENTITLEMENT_FIELDS[k], f"{where}.{k}")
                        for k, v in row.items()}
    return Entitlement(values)


ENTITLEMENT = Codec("rom.cycle.Entitlement", _entitlement_to, _entitlement_from)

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
