"""The reedsim pipeline: CAD or parameters to EER, one function per stage, each cached.

Stages (each takes the previous stage's result object and returns its own)::

    geometry_stage(case)                  -> Geometries   per valve ReedGeometry
    mesh_stage(case, geometries)          -> Meshes       per valve ReedMesh
    modes_stage(case, meshes)             -> Modes        per valve StructuralModel (plate FEM)
    flow_stage(case, geometries)          -> Flows        per valve FlowTable (cfd backend)
    valves_stage(case, modes, flows)      -> Valves       per route and valve ValveModel
    cycle_stage(case, valves)             -> Cycles       per route CycleResult
    entitlement_stage(cycles)             -> Entitlements per route Entitlement (Table 1)

and :func:`run` chains them, then writes the report (:mod:`reedsim.report`) into a staging
folder that replaces the output folder in one rename. Geometry, mesh, modes and flow tables
(and the mesh and mode renders of the report) are cached (:mod:`reedsim.cache`), keyed by the
case fields they read, the keys of the results they were computed from and the package
version; so a run that changes only operating-point, compressor or cylinder values recomputes
only the cycle, the entitlement and the report.

Two routes are computed (docs/pipeline.md):

* ``computed``: plate FEM modes and the flow table of the case's flow backend, ``potential``
  when the case says ``analytic`` (the headline result of ``reedsim run``);
* ``analytic``: the case's own structure (beam theory by default) with the analytic flow table:
  the model of ``reedsim cycle``.
"""

from __future__ import annotations

import logging
import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from reedcore.errors import ReedsimError
from reedsim import __version__
from reedsim.build import VALVE_NAMES
from reedsim.cache import StageCache, file_digest, stage_key
from reedsim.case import Case, CaseError

logger = logging.getLogger(__name__)

ROUTES = ("computed", "analytic")
PRIMARY_ROUTE = "computed"
#: flow backend of the computed route when the case says "analytic"
DEFAULT_COMPUTED_BACKEND = "potential"
#: bumped when a stage's result format changes (invalidates that stage's cache entries)
STAGE_FORMATS = {"geometry": 1, "mesh": 1, "modes": 1, "flow": 2}
#: names of the stages, in order, as shown by the progress bar and the provenance
STAGES = ("geometry", "mesh", "modes", "flow", "valves", "cycle", "entitlement", "report")
OUTPUT_MARKER = ".reedsim-run"
STRUCTURE_WORDS = {"beam": "beam theory", "plate": "plate FEM",
                   "identified": "identified mode (rig)"}


class PipelineError(ReedsimError, RuntimeError):
    """The pipeline could not run to the end (the message names the stage and the cause)."""


class OutputError(ReedsimError, OSError):
    """The output folder cannot be written (or would overwrite something that is not ours)."""


# ---------------------------------------------------------------------------------------
# run context: cache, progress and the stage records of the provenance


class NullProgress:
    """Progress hooks that do nothing (library use, ``--quiet``)."""

    def stage_started(self, name: str, total: int) -> None:
        pass

    def step(self, note: str = "") -> None:
        pass

    def stage_finished(self, record: StageRecord) -> None:
        pass


@dataclass(frozen=True)
class StageRecord:
    """Provenance of one stage: wall time and what the cache did (per valve or item)."""

    name: str
    seconds: float
    cache: str                                   # hit, miss, partial, off, n/a
    items: Mapping[str, str] = field(default_factory=dict)   # item -> hit/miss/off/corrupt
    keys: Mapping[str, str] = field(default_factory=dict)    # item -> cache key

    def to_dict(self) -> dict:
        return {"name": self.name, "seconds": self.seconds, "cache": self.cache,
                "items": dict(self.items), "keys": dict(self.keys)}


@dataclass
class Context:
    """What every stage shares: the cache (``None``: no caching), progress, records."""

    cache: StageCache | None = None
    progress: object = field(default_factory=NullProgress)
    records: list = field(default_factory=list)
    _item_states: dict = field(default_factory=dict)
    _item_keys: dict = field(default_factory=dict)
    _t0: float = 0.0

    def begin(self, name: str, total: int) -> None:
        self._item_states, self._item_keys = {}, {}
        self._t0 = time.perf_counter()
        logger.info("stage %s", name)
        self.progress.stage_started(name, total)

    def cached(self, stage: str, item: str, key: str, compute: Callable, kind=object):
        """Look ``key`` up in the cache, else compute and store; records hit or miss."""
        self._item_keys[item] = key
        if self.cache is None:
            self._item_states[item] = "off"
            return compute()
        n_events = len(self.cache.events)
        value, _hit = self.cache.cached(stage, key, compute, kind)
        state = self.cache.events[n_events][2]  # the lookup's own event: hit/miss/corrupt/off
        self._item_states[item] = state
        return value

    def end(self, name: str) -> StageRecord:
        states = set(self._item_states.values())
        if not states:
            summary = "n/a"
        elif states == {"hit"}:
            summary = "hit"
        elif "hit" in states:
            summary = "partial"
        elif states == {"off"}:
            summary = "off"
        else:
            summary = "miss"
        record = StageRecord(name, time.perf_counter() - self._t0, summary,
                             dict(self._item_states), dict(self._item_keys))
        self.records.append(record)
        self.progress.stage_finished(record)
        return record


def _valve_section(case: Case, valve: str):
    return getattr(case, f"{valve}_valve")


def _raw(case: Case, dotted: str):
    node = case.to_dict()
    for part in dotted.split("."):
        node = node.get(part, {}) if isinstance(node, dict) else {}
    return node


# ---------------------------------------------------------------------------------------
# geometry


@dataclass(frozen=True)
class Geometries:
    """Reed geometry per valve and the cache key each was stored under."""

    valves: Mapping[str, object]        # valve -> geometry.ReedGeometry
    keys: Mapping[str, str]


def geometry_key(case: Case, valve: str) -> str:
    sec = _valve_section(case, valve)
    parts = {"reed": _raw(case, f"{valve}_valve.reed"), "port": _raw(case, f"{valve}_valve.port"),
             "stop_lift_m": sec.stop_lift_m, "format": STAGE_FORMATS["geometry"]}
    if sec.reed.shape == "file":
        path = case.resolve_path(sec.reed.file or "")
        if not path.is_file():
            raise CaseError(f"{case.source}: {valve}_valve.reed.file = {sec.reed.file!r}: "
                            f"no such file ({path})")
        try:
            parts["file_sha256"] = file_digest(path)
        except OSError as exc:
            raise CaseError(f"{case.source}: {valve}_valve.reed.file = {sec.reed.file!r}: "
                            f"cannot read {path} ({exc.strerror})") from None
        parts["file"] = None  # the content counts, not the name
    return stage_key("geometry", **parts)


def geometry_stage(case: Case, *, ctx: Context | None = None) -> Geometries:
    """Reed planform, port and stop of each valve, from parameters or the CAD file."""
    from geometry import ReedGeometry
    from reedsim.commands.mesh import geometry_from_valve

    ctx = ctx or Context()
    ctx.begin("geometry", len(VALVE_NAMES))
    valves, keys = {}, {}
    for valve in VALVE_NAMES:
        keys[valve] = geometry_key(case, valve)
        valves[valve] = ctx.cached("geometry", valve, keys[valve],
                                   lambda v=valve: geometry_from_valve(case, f"{v}_valve"),
                                   ReedGeometry)
        ctx.progress.step(valve)
    ctx.end("geometry")
    return Geometries(valves, keys)


# ---------------------------------------------------------------------------------------
# mesh


@dataclass(frozen=True)
class Meshes:
    valves: Mapping[str, object]        # valve -> geometry.ReedMesh
    keys: Mapping[str, str]
    geometries: Geometries


def mesh_stage(case: Case, geometries: Geometries, *, ctx: Context | None = None) -> Meshes:
    """Tagged triangle mesh of each reed with the case's ``[<valve>.mesh]`` sizes and order."""
    from geometry import ReedMesh, mesh_reed

    ctx = ctx or Context()
    ctx.begin("mesh", len(VALVE_NAMES))
    valves, keys = {}, {}
    for valve in VALVE_NAMES:
        m = _valve_section(case, valve).mesh
        keys[valve] = stage_key("mesh", geometry=geometries.keys[valve],
                                mesh=_raw(case, f"{valve}_valve.mesh"),
                                format=STAGE_FORMATS["mesh"])

        def compute(v=valve, m=m):
            return mesh_reed(geometries.valves[v], element_size_m=m.element_size_m,
                             refined_size_m=m.refined_size_m, order=m.order)

        valves[valve] = ctx.cached("mesh", valve, keys[valve], compute, ReedMesh)
        ctx.progress.step(valve)
    ctx.end("mesh")
    return Meshes(valves, keys, geometries)


# ---------------------------------------------------------------------------------------
# plate modes


@dataclass(frozen=True)
class Modes:
    valves: Mapping[str, object]        # valve -> fem.StructuralModel
    keys: Mapping[str, str]
    meshes: Meshes


def modes_stage(case: Case, meshes: Meshes, *, ctx: Context | None = None) -> Modes:
    """Plate FEM modes of each reed (material and ``[<valve>.fem]`` of the case)."""
    from fem import StructuralModel, solve_modes

    ctx = ctx or Context()
    ctx.begin("modes", len(VALVE_NAMES))
    valves, keys = {}, {}
    for valve in VALVE_NAMES:
        sec = _valve_section(case, valve)
        mat = sec.material
        keys[valve] = stage_key(
            "modes", mesh=meshes.keys[valve], fem=_raw(case, f"{valve}_valve.fem"),
            material={"youngs_modulus_pa": mat.youngs_modulus_pa,
                      "poisson_ratio": mat.poisson_ratio, "density_kg_m3": mat.density_kg_m3},
            format=STAGE_FORMATS["modes"])

        def compute(v=valve, sec=sec, mat=mat):
            return solve_modes(meshes.valves[v], youngs_modulus_pa=mat.youngs_modulus_pa,
                               poisson_ratio=mat.poisson_ratio, density_kg_m3=mat.density_kg_m3,
                               n_modes=sec.fem.modes, element=sec.fem.element)

        valves[valve] = ctx.cached("modes", valve, keys[valve], compute, StructuralModel)
        ctx.progress.step(valve)
    ctx.end("modes")
    return Modes(valves, keys, meshes)


# ---------------------------------------------------------------------------------------
# flow tables


@dataclass(frozen=True)
class FlowResult:
    """One computed flow table and the flow fields its backend returned (lift, meshio.Mesh)."""

    table: object                       # cfd.FlowTable
    fields: tuple = ()
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Flows:
    valves: Mapping[str, FlowResult]
    keys: Mapping[str, str]
    geometries: Geometries


def computed_backend(case: Case, valve: str) -> str:
    """Flow backend of the computed route: the case's, or ``potential`` for ``analytic``."""
    backend = _valve_section(case, valve).flow.backend
    return DEFAULT_COMPUTED_BACKEND if backend == "analytic" else backend


def _flow_settings(case: Case, valve: str, geometry) -> dict:
    """What a flow table is computed from (its cache key): case fields and the reed width.

    The Reynolds number is part of the key for every backend (inviscid ones ignore it); the
    backend registry is consulted only when a table is computed, so a cached run does not
    import the solvers."""
    sec = _valve_section(case, valve)
    return {"backend": computed_backend(case, valve), "section": sec.flow.section,
            "port_diameter_m": sec.port.diameter_m, "reed_width_m": float(geometry.width_m),
            "seat_land_width_m": sec.port.seat_land_width_m, "stop_lift_m": sec.stop_lift_m,
            "lift_count": sec.flow.lifts, "reynolds_number": sec.flow.reynolds_number}


def flow_stage(case: Case, geometries: Geometries, *, ctx: Context | None = None) -> Flows:
    """Effective flow and force areas against lift of each valve (the computed backend)."""
    ctx = ctx or Context()
    settings = {v: _flow_settings(case, v, geometries.valves[v]) for v in VALVE_NAMES}
    ctx.begin("flow", sum(s["lift_count"] - 1 for s in settings.values()))
    valves, keys = {}, {}
    for valve in VALVE_NAMES:
        s = settings[valve]
        # keyed by what the flow solve reads (port, reed width, land, stop, backend options),
        # not by the whole geometry: a longer or thicker reed reuses its flow table
        keys[valve] = stage_key("flow", settings=s, format=STAGE_FORMATS["flow"])
        valves[valve] = ctx.cached("flow", valve, keys[valve],
                                   lambda v=valve, s=s: _solve_flow(v, s, ctx), FlowResult)
        if ctx._item_states.get(valve) == "hit":
            for _ in range(s["lift_count"] - 1):
                ctx.progress.step(f"{valve} (cached)")
    ctx.end("flow")
    return Flows(valves, keys, geometries)


def _solve_flow(valve: str, s: dict, ctx: Context) -> FlowResult:
    from cfd import flow_table, get_backend

    record = get_backend(s["backend"])
    section, notes = s["section"], []
    if section not in record.sections:
        section = record.sections[0]
        notes.append(f"the {s['backend']} backend solves {section} sections only; the case "
                     f"asks for {s['section']}, so the table uses the {section} section and "
                     "the 2D -> 3D rule")
    fields = []

    def on_lift(lift_m, result):
        if getattr(result, "fields", None) is not None:
            fields.append((float(lift_m), result.fields))
        ctx.progress.step(f"{valve} lift {lift_m * 1e3:.3f} mm")

    table = flow_table(s["backend"], port_diameter_m=s["port_diameter_m"],
                       reed_width_m=s["reed_width_m"], seat_land_width_m=s["seat_land_width_m"],
                       section=section,
                       reynolds_number=s["reynolds_number"] if record.viscous else None,
                       stop_lift_m=s["stop_lift_m"], lift_count=s["lift_count"],
                       fields_callback=on_lift)
    return FlowResult(table, tuple(fields), tuple(notes) + tuple(table.notes))


# ---------------------------------------------------------------------------------------
# valve models (two routes)


@dataclass(frozen=True)
class Valves:
    """Valve models per route (``computed``, ``analytic``) and what each is made of."""

    routes: Mapping[str, Mapping[str, object]]     # route -> valve -> rom.valve.ValveModel
    cases: Mapping[str, Case]                      # route -> the case the route's cycle uses
    descriptions: Mapping[str, Mapping[str, str]]  # route -> valve -> "plate FEM, potential"
    modes: Modes
    flows: Flows


def _analytic_route_case(case: Case) -> tuple[Case, dict]:
    changes, notes = {}, {}
    for valve in VALVE_NAMES:
        sec = _valve_section(case, valve)
        if sec.structure == "beam" and sec.reed.shape == "file":
            changes[f"{valve}_valve.structure"] = "plate"
            notes[valve] = "plate FEM (a CAD reed has no beam model)"
        changes[f"{valve}_valve.flow.backend"] = "analytic"
    return case.replace(changes), notes


def valves_stage(case: Case, modes: Modes, flows: Flows, *, ctx: Context | None = None) -> Valves:
    """ValveModels of both routes: plate + computed flow, and the case's structure + analytic."""
    from reedsim.build import valve_from_case

    ctx = ctx or Context()
    ctx.begin("valves", 2 * len(VALVE_NAMES))
    computed_case = case.replace({f"{v}_valve.structure": "plate" for v in VALVE_NAMES})
    analytic_case, forced = _analytic_route_case(case)
    routes, desc = {"computed": {}, "analytic": {}}, {"computed": {}, "analytic": {}}
    for valve in VALVE_NAMES:
        table = flows.valves[valve].table
        routes["computed"][valve] = valve_from_case(computed_case, valve,
                                                    structural=modes.valves[valve], flow=table)
        n = len(routes["computed"][valve].modes)
        desc["computed"][valve] = (f"plate FEM ({n} mode{'s' * (n > 1)}), {table.backend} flow "
                                   f"({table.section})")
        ctx.progress.step(f"computed {valve}")
        structure = _valve_section(analytic_case, valve).structure
        routes["analytic"][valve] = valve_from_case(analytic_case, valve,
                                                    structural=modes.valves[valve])
        desc["analytic"][valve] = forced.get(valve, STRUCTURE_WORDS.get(structure, structure)) \
            + ", analytic flow"
        ctx.progress.step(f"analytic {valve}")
    ctx.end("valves")
    return Valves(routes, {"computed": computed_case, "analytic": analytic_case}, desc,
                  modes, flows)


# ---------------------------------------------------------------------------------------
# cycle and entitlement


@dataclass(frozen=True)
class Cycles:
    results: Mapping[str, object]       # route -> rom.cycle.CycleResult
    valves: Valves


def cycle_stage(case: Case, valves: Valves, *, ctx: Context | None = None) -> Cycles:
    """The periodic steady cycle of each route."""
    from reedsim.build import cycle_inputs
    from rom.cycle import simulate

    ctx = ctx or Context()
    ctx.begin("cycle", len(ROUTES))
    results = {}
    for route in ROUTES:
        v = valves.routes[route]
        inputs = cycle_inputs(valves.cases[route], suction=v["suction"],
                              discharge=v["discharge"])
        results[route] = simulate(inputs)
        ctx.progress.step(route)
    ctx.end("cycle")
    return Cycles(results, valves)


@dataclass(frozen=True)
class Entitlements:
    values: Mapping[str, object]        # route -> rom.cycle.Entitlement
    cycles: Cycles


def entitlement_stage(cycles: Cycles, *, ctx: Context | None = None) -> Entitlements:
    """No-flutter and instantaneous-opening delta-EER of both valves, for each route."""
    from rom.cycle import entitlement

    ctx = ctx or Context()
    ctx.begin("entitlement", len(ROUTES))
    values = {}
    for route in ROUTES:
        values[route] = entitlement(cycles.results[route])
        ctx.progress.step(route)
    ctx.end("entitlement")
    return Entitlements(values, cycles)


def case_valves(case: Case, *, ctx: Context | None = None) -> dict:
    """The case's own valve models (its ``structure`` and ``flow`` keys), running the mesh,
    FEM and flow stages (cached) only when a valve asks for them; for ``reedsim cycle`` and
    studies that take a case with ``structure = "plate"`` or a computed flow backend."""
    from reedsim.build import valve_from_case

    ctx = ctx or Context()
    secs = {v: _valve_section(case, v) for v in VALVE_NAMES}
    modes = flows = None
    if any(s.structure == "plate" for s in secs.values()):
        modes = modes_stage(case, mesh_stage(case, geometry_stage(case, ctx=ctx), ctx=ctx),
                            ctx=ctx)
    if any(s.flow.backend != "analytic" for s in secs.values()):
        flows = flow_stage(case, modes.meshes.geometries if modes else
                           geometry_stage(case, ctx=ctx), ctx=ctx)
    return {v: valve_from_case(
        case, v, structural=modes.valves[v] if modes and s.structure == "plate" else None,
        flow=flows.valves[v].table if flows and s.flow.backend != "analytic" else None)
        for v, s in secs.items()}


# ---------------------------------------------------------------------------------------
# the whole chain


@dataclass(frozen=True)
class PipelineResult:
    """Everything a run produced, with its provenance."""

    case: Case
    geometries: Geometries
    meshes: Meshes
    modes: Modes
    flows: Flows
    valves: Valves
    cycles: Cycles
    entitlements: Entitlements
    records: tuple[StageRecord, ...]
    warnings: tuple[str, ...] = ()
    cache_dir: str | None = None

    @property
    def primary(self):
        return self.cycles.results[PRIMARY_ROUTE]


def compute(case: Case, *, ctx: Context | None = None) -> PipelineResult:
    """Run every stage up to the entitlement (no files written)."""
    ctx = ctx or Context()
    try:
        geometries = geometry_stage(case, ctx=ctx)
        meshes = mesh_stage(case, geometries, ctx=ctx)
        modes = modes_stage(case, meshes, ctx=ctx)
        flows = flow_stage(case, geometries, ctx=ctx)
        valves = valves_stage(case, modes, flows, ctx=ctx)
        cycles = cycle_stage(case, valves, ctx=ctx)
        entitlements = entitlement_stage(cycles, ctx=ctx)
    except ReedsimError:
        raise
    except (ArithmeticError, ValueError, RuntimeError) as exc:
        stage = STAGES[len(ctx.records)] if len(ctx.records) < len(STAGES) else "?"
        raise PipelineError(f"stage {stage} failed: {type(exc).__name__}: {exc}") from exc
    warnings = tuple(ctx.cache.warnings) if ctx.cache is not None else ()
    return PipelineResult(case, geometries, meshes, modes, flows, valves, cycles, entitlements,
                          tuple(ctx.records), warnings,
                          str(ctx.cache.folder) if ctx.cache is not None else None)


def run(case: Case, out_dir: str | Path, *, cache: StageCache | None = None,
        progress=None, figures: bool = True) -> PipelineResult:
    """Run the pipeline and write the report folder ``out_dir`` (all or nothing).

    Everything is written into a staging folder beside ``out_dir`` which then replaces it
    with a rename; on any error the staging folder is removed and ``out_dir`` is untouched.
    An existing ``out_dir`` must be empty or an earlier reedsim output.
    """
    from reedsim.report import write_outputs

    t_start = time.perf_counter()
    out = Path(out_dir).absolute()
    _check_target(out)
    staging = _make_staging(out)
    ctx = Context(cache=cache, progress=progress or NullProgress())
    try:
        result = compute(case, ctx=ctx)
        write_outputs(result, staging, ctx=ctx, figures=figures, t_start=t_start)
        (staging / OUTPUT_MARKER).write_text(f"reedsim {__version__}\n", encoding="utf-8")
        _publish(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return PipelineResult(**{**result.__dict__, "records": tuple(ctx.records)})


def _check_target(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / OUTPUT_MARKER).exists():
        raise OutputError(f"--out {out}: folder exists, is not empty and is not an earlier "
                          "reedsim run output; choose another folder")


def _make_staging(out: Path) -> Path:
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(dir=parent, prefix=f".{out.name}.staging-"))
    except OSError as exc:
        raise OutputError(f"--out {out}: cannot write in {parent} "
                          f"({exc.strerror or exc})") from None


def _normal_permissions(folder: Path) -> None:
    """Temporary files are private (0600); give the outputs the user's usual permissions."""
    mask = os.umask(0)
    os.umask(mask)
    folder.chmod(0o777 & ~mask)
    for path in folder.rglob("*"):
        path.chmod((0o777 if path.is_dir() else 0o666) & ~mask)


def _publish(staging: Path, out: Path) -> None:
    _normal_permissions(staging)
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
        os.replace(out, old / "previous")
    try:
        os.replace(staging, out)
    except OSError as exc:
        if old is not None:
            os.replace(old / "previous", out)
        raise OutputError(f"--out {out}: cannot move the results in place ({exc.strerror})") \
            from None
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def finite_or_none(x):
    """JSON-friendly float: NaN and inf become ``None``."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None
