"""The point evaluator: one design point -> one row of the study table.

:func:`evaluate_task` is the only function an executor calls; it runs in a worker process,
so it takes plain picklable data (:class:`PointTask`, the case as JSON text) and returns
plain data (:class:`Outcome`). The stages a point needs (valve structure, flow, cycle inputs)
come from an *evaluator route* chosen by name (:data:`ROUTES`): ``"direct"`` builds them with
:func:`reedsim.build.cycle_inputs` (beam theory, or the plate FEM for structure = "plate",
and the analytic flow table); a cached pipeline route can be registered beside it and chosen
by name without touching the executors. Stages are memoised per worker by case hash, so a
ratio-only sweep builds its valves once and reruns only the cycle.

Stress per point: the cycle's own peak bending stress over the revolution
(``peak_bending_stress_pa`` of the valve summary, from the stress per modal coordinate of the
valve model) when the cycle reports it; otherwise a quasi-static estimate at the peak lift:

- structure = "beam" (**beam estimate**): a cantilever with a point load at the port,
  ``F = 3 E I x / a^3``, ``M = F a`` at the clamp, ``sigma = M (h/2) / I = 3 E h x / (2 a^2)``,
  ``a`` the port centre's distance from the clamp, ``x`` the peak port lift;
- structure = "plate": the plate FEM's peak surface von Mises stress for a static port lift
  (uniform pressure on the port disk, :meth:`fem.StructuralModel.static_stress`), scaled
  linearly to the peak lift.

Fatigue margin = ``[<valve>.material] endurance_limit_pa / max_stress_pa`` (> 1 is safe).
Ratios (stiffness_ratio, mass_ratio) leave the stress per unit lift of the geometry unchanged.
"""

from __future__ import annotations

import json
import logging
import math
import time
import traceback
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from reedsim.case import Case, from_dict
from reedsim.studies.parameters import StudyError, scale_valve, split_point

logger = logging.getLogger(__name__)

VALVE_NAMES = ("suction", "discharge")

#: cycle figures copied into every row
CYCLE_QUANTITIES = (
    "eer_btu_per_wh", "cop", "cooling_capacity_w", "mass_flow_kg_s", "indicated_power_w",
    "shaft_power_w", "electrical_power_w", "volumetric_efficiency", "isentropic_efficiency",
    "suction_valve_loss_w", "discharge_valve_loss_w", "cycles_to_converge")
#: per-valve figures, as ``<valve>_<name>``
VALVE_QUANTITIES = (
    "flutter_oscillations", "openings_per_cycle", "open_angle_deg", "close_angle_deg",
    "peak_lift_m", "seat_impact_velocity_m_s", "stop_impact_velocity_m_s", "backflow_kg",
    "max_stress_pa", "fatigue_margin")
#: worst case over both valves
AGGREGATE_QUANTITIES = ("max_stress_pa", "min_fatigue_margin", "seat_impact_velocity_m_s",
                        "stop_impact_velocity_m_s", "flutter_oscillations")
QUANTITIES = (CYCLE_QUANTITIES
              + tuple(f"{v}_{q}" for v in VALVE_NAMES for q in VALVE_QUANTITIES)
              + AGGREGATE_QUANTITIES)
ALIASES = {"eer": "eer_btu_per_wh", "mass_flow": "mass_flow_kg_s",
           "fatigue_margin": "min_fatigue_margin", "stress": "max_stress_pa"}


def quantity(name: str, *, flag: str = "quantity") -> str:
    """The table column for ``name`` (aliases allowed); a clear error for an unknown one."""
    name = ALIASES.get(name, name)
    if name not in QUANTITIES:
        raise StudyError(f"{flag} {name!r}: unknown quantity (known: "
                         f"{', '.join(sorted(set(QUANTITIES) | set(ALIASES)))})")
    return name


@dataclass(frozen=True)
class CaseSpec:
    """A case as picklable, hashable data (a :class:`Case` holds mapping proxies)."""

    text: str
    source: str
    base_dir: str

    @classmethod
    def of(cls, case: Case) -> CaseSpec:
        return cls(json.dumps(case.to_dict(), sort_keys=True), case.source, str(case.base_dir))


@lru_cache(maxsize=8)
def _case(spec: CaseSpec) -> Case:
    return from_dict(json.loads(spec.text), source=spec.source, base_dir=Path(spec.base_dir))


@dataclass(frozen=True)
class WarmStart:
    """What :func:`rom.cycle.simulate` reads from ``start``: the converged end state."""

    final_state: np.ndarray
    final_flags: np.ndarray
    counters: dict

    @classmethod
    def of(cls, result) -> WarmStart:
        return cls(result.final_state, result.final_flags,
                   {"discharge_back_enthalpy_j_kg":
                    result.counters["discharge_back_enthalpy_j_kg"]})


@dataclass(frozen=True)
class PointTask:
    """One design point to evaluate."""

    key: str
    index: int
    point: dict
    base: CaseSpec
    route: str = "direct"
    evaluator: str = "cycle"
    traces: bool = False


@dataclass(frozen=True)
class Outcome:
    """A finished point: its row, or its error (``status`` "ok" or "error")."""

    key: str
    index: int
    point: dict
    status: str
    row: dict = field(default_factory=dict)
    error: str | None = None
    seconds: float = 0.0
    warm: WarmStart | None = field(default=None, repr=False)
    traces: dict | None = field(default=None, repr=False)

    def record(self) -> dict:
        """The JSON record written to the results store."""
        return {"key": self.key, "index": self.index, "point": self.point,
                "status": self.status, "error": self.error, "seconds": self.seconds,
                "row": self.row, "traces": self.traces}


@dataclass(frozen=True)
class Stages:
    """What a point needs before the cycle: its inputs and the stress per unit peak lift."""

    inputs: object                       # rom.cycle.CycleInputs
    stress_per_lift_pa_per_m: dict       # {"suction": ..., "discharge": ...}
    endurance_limit_pa: dict


def beam_stress_per_lift(case: Case, valve: str) -> float:
    """Beam estimate ``3 E h / (2 a^2)`` [Pa/m] (module docstring)."""
    sec = getattr(case, f"{valve}_valve")
    a = sec.port.center_from_clamp_m
    return 3.0 * sec.material.youngs_modulus_pa * sec.reed.thickness_m / (2.0 * a * a)


def _direct_stages(case: Case) -> Stages:
    from reedsim import build

    valves, per_lift = {}, {}
    for v in VALVE_NAMES:
        sec = getattr(case, f"{v}_valve")
        if sec.flow.backend != "analytic":
            raise StudyError(f"{v}_valve.flow.backend = {sec.flow.backend!r}: the direct study "
                             "route has only the analytic flow; computed flow tables come "
                             "through the pipeline route")
        if sec.structure == "plate":
            model = _plate_model(case, v)
            valves[v] = build.valve_from_case(case, v, structural=model)
            ref = 1e-3
            per_lift[v] = model.static_stress(ref, load="port").von_mises_pa / ref
        else:
            valves[v] = build.valve_from_case(case, v)
            per_lift[v] = beam_stress_per_lift(case, v)
    inputs = build.cycle_inputs(case, suction=valves["suction"], discharge=valves["discharge"])
    limits = {v: getattr(case, f"{v}_valve").material.endurance_limit_pa for v in VALVE_NAMES}
    return Stages(inputs, per_lift, limits)


def _plate_model(case: Case, valve: str):
    from reedsim.commands.modal import structural_model_from_valve

    return structural_model_from_valve(case, f"{valve}_valve")


#: evaluator routes by name: case -> Stages
ROUTES = {"direct": _direct_stages}


@lru_cache(maxsize=32)
def _stages(spec: CaseSpec, changes_json: str, route: str) -> Stages:
    case = _case(spec)
    changes = json.loads(changes_json)
    if changes:
        case = case.replace(changes)
    try:
        build = ROUTES[route]
    except KeyError:
        raise StudyError(f"unknown study route {route!r} (known: {', '.join(ROUTES)})") from None
    return build(case)


def point_inputs(task: PointTask):
    """(CycleInputs, Stages) for a task: case changes through the route, then ratios."""
    changes, ratios = split_point(task.point)
    stages = _stages(task.base, json.dumps(changes, sort_keys=True), task.route)
    inputs = stages.inputs
    for valve, r in ratios.items():
        inputs = replace(inputs, **{valve: scale_valve(getattr(inputs, valve), **r)})
    return inputs, stages


def row_from_result(result, stages: Stages) -> dict:
    """The table row of a converged cycle."""
    s = result.summary()
    row = {q: s[q] for q in CYCLE_QUANTITIES}
    for v in VALVE_NAMES:
        vs = s[v]
        for q in VALVE_QUANTITIES[:-2]:
            row[f"{v}_{q}"] = vs[q]
        stress = vs.get("peak_bending_stress_pa")  # the cycle's own, over the revolution
        if stress is None:
            stress = stages.stress_per_lift_pa_per_m[v] * vs["peak_lift_m"]
        row[f"{v}_max_stress_pa"] = stress
        row[f"{v}_fatigue_margin"] = (stages.endurance_limit_pa[v] / stress
                                      if stress > 0 else math.inf)
    row["max_stress_pa"] = max(row[f"{v}_max_stress_pa"] for v in VALVE_NAMES)
    row["min_fatigue_margin"] = min(row[f"{v}_fatigue_margin"] for v in VALVE_NAMES)
    for q in ("seat_impact_velocity_m_s", "stop_impact_velocity_m_s", "flutter_oscillations"):
        vals = [row[f"{v}_{q}"] for v in VALVE_NAMES if row[f"{v}_{q}"] is not None]
        row[q] = max(vals) if vals else 0.0
    return row


def _traces(result) -> dict:
    step = max(1, result.theta_deg.size // 720)
    return {"crank_angle_deg": result.theta_deg[::step].tolist(),
            "suction_lift_m": result.suction_lift_m[::step].tolist(),
            "discharge_lift_m": result.discharge_lift_m[::step].tolist(),
            "cylinder_pressure_pa": result.pressure_pa[::step].tolist()}


def _cycle_evaluator(task: PointTask, start):
    """The default evaluator: route stages, ratios, the periodic cycle, the row."""
    from rom.cycle import simulate

    inputs, stages = point_inputs(task)
    result = simulate(inputs, start=start)
    return (row_from_result(result, stages), WarmStart.of(result),
            _traces(result) if task.traces else None)


#: evaluators by name: (task, start) -> (row, warm start or None, traces or None)
EVALUATORS = {"cycle": _cycle_evaluator}


def evaluate_task(task: PointTask, start: WarmStart | Outcome | None = None) -> Outcome:
    """Run one point (warm-started from ``start`` if given); never raises for a bad point."""
    if isinstance(start, Outcome):
        start = start.warm
    t0 = time.perf_counter()
    try:
        evaluator = EVALUATORS[task.evaluator]
        row, warm, traces = evaluator(task, start)
    except Exception as exc:  # a failing point is recorded and the study goes on
        logger.debug("point %s failed:\n%s", task.key, traceback.format_exc())
        return Outcome(task.key, task.index, task.point, "error",
                       error=f"{type(exc).__name__}: {exc}",
                       seconds=time.perf_counter() - t0)
    return Outcome(task.key, task.index, task.point, "ok", row=row,
                   seconds=time.perf_counter() - t0, warm=warm, traces=traces)


def outcome_from_record(record: dict, *, index: int | None = None) -> Outcome:
    """An :class:`Outcome` from a stored record (no warm start)."""
    return Outcome(record["key"], record["index"] if index is None else index,
                   record["point"], record["status"],
                   row=record.get("row") or {}, error=record.get("error"),
                   seconds=record.get("seconds") or 0.0, traces=record.get("traces"))
