"""A flow-table lift range that covers the motion (issue 11 item 5).

A flow table runs from lift 0 to the stop, or, without a stop, to ``0.4 d``
(``docs/interfaces.md``). A soft reed without a stop can lift further; the cycle then reads
the table's last row (the table is clamped), which makes a soft reed look better than it is.
So, for each valve without a stop, a **probe cycle** runs first: the case's compressor and
operating point with both valves on the analytic flow table (beam theory for a parametric
reed, whatever its ``structure``; the identified mode for ``structure = "identified"``),
the stopless valves' tables reaching :data:`PROBE_TOP_PORT_DIAMETERS` port diameters. When
:data:`COVER_FACTOR` times the probe's peak lift is above ``0.4 d``, the valve's tables
(the computed backend's and the analytic route's) reach that lift, rounded up to a multiple
of :data:`ROUND_PORT_DIAMETERS` ``d`` so that a small change of the case keeps the cached
tables. Otherwise the range stays ``0.4 d`` (so the default case's tables do not change).

What the probe cannot see (a plate model much softer than its beam estimate, a CAD reed,
which has no beam model and is not probed) the cycle still reports: the per-valve summary's
``lift_beyond_table_m`` and ``crank_deg_beyond_table`` and a ``model_warnings`` line
(:func:`reedsim.pipeline.detail.lift_beyond_table`).
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace

from reedcore.errors import ReedsimError
from reedsim.case import Case
from reedsim.case import settings as cs

logger = logging.getLogger(__name__)

#: top of the probe cycle's analytic tables, in port diameters (the analytic A_ef is within
#: 0.2 % of A_port from 0.6 d on, so this reaches well past any lift the table changes over)
PROBE_TOP_PORT_DIAMETERS = 1.5
#: a table reaches at least this many times the probe's peak lift (issue 11)
COVER_FACTOR = 1.2
#: the top is rounded up to a multiple of this many port diameters (stable cache keys)
ROUND_PORT_DIAMETERS = 0.05

_PROBED: dict[str, dict[str, float | None]] = {}


def covering_top_m(peak_lift_m: float, port_diameter_m: float,
                   default_top_m: float) -> float | None:
    """The table top that covers ``peak_lift_m`` (``None``: the default top covers it)."""
    need = COVER_FACTOR * float(peak_lift_m)
    if not math.isfinite(need) or need <= default_top_m * (1.0 + 1e-12):
        return None
    step = ROUND_PORT_DIAMETERS * port_diameter_m
    return math.ceil(need / step - 1e-9) * step


def lift_tops(case: Case, *, cache=None) -> dict[str, float | None]:
    """Per valve: the top of its tables' lift range when the default does not cover the
    probe cycle's motion, else ``None``. Valves with a stop are never probed (their tables
    reach the stop). With a stage ``cache`` (:class:`reedsim.pipeline.cache.StageCache`)
    stored on disk under the case's hash (read back each time, so a corrupt entry is
    reported and recomputed like any other), else remembered in the process."""
    key = _case_key(case)
    if cache is not None:
        from reedsim.pipeline.cache import PLAIN

        tree, _hit = cache.cached("lift_range", _stage_key(key), lambda: _probe(case), PLAIN)
        return {v: None if tree.get(v) is None else float(tree[v]) for v in cs.VALVE_NAMES}
    if key not in _PROBED:
        _PROBED[key] = _probe(case)
    return dict(_PROBED[key])


def known_lift_tops(case: Case, *, cache=None) -> dict[str, float | None] | None:
    """:func:`lift_tops` when it needs no probe cycle now (stored in ``cache`` or in the
    process, or no valve is probed), else ``None``; never solves a cycle."""
    key = _case_key(case)
    if cache is not None:
        if cache.path("lift_range", _stage_key(key)).exists():
            return lift_tops(case, cache=cache)
    elif key in _PROBED:
        return dict(_PROBED[key])
    if _probe_valves(case) is None:
        return lift_tops(case, cache=cache)          # nothing to probe: no cycle
    return None


def _case_key(case: Case) -> str:
    """The case hash the probe's result is kept under (the probe ignores the flow backend)."""
    return cs.with_flow_backend(case, "analytic").hash()


def _stage_key(case_key: str) -> str:
    from reedsim.pipeline.cache import stage_key

    return stage_key("lift_range", case=case_key)


def _probe_valves(case: Case):
    """The probe cycle's valve models, or ``None`` when there is nothing to probe."""
    from reedsim.pipeline.build import valve_model

    settings = {v: cs.valve_settings(case, v) for v in cs.VALVE_NAMES}
    stopless = [v for v, s in settings.items() if s.stop_lift_m is None]
    if not stopless:
        return None
    valves = {}
    for v, s in settings.items():
        structure = s.structure
        if structure in ("plate", "beam"):
            if s.beam is None:
                logger.info("lift range: %s valve is a CAD reed (no beam model): no probe "
                            "cycle; the cycle reports any lift beyond its table", v)
                return None
            structure = "beam"
        top = PROBE_TOP_PORT_DIAMETERS * s.port_diameter_m if v in stopless else s.max_lift_m
        valves[v] = valve_model(replace(s, structure=structure, flow_backend="analytic",
                                        max_lift_m=top))
    return settings, stopless, valves


def _probe(case: Case) -> dict[str, float | None]:
    from reedsim.pipeline.build import cycle_inputs_from
    from rom.cycle import simulate

    tops: dict[str, float | None] = dict.fromkeys(cs.VALVE_NAMES)
    probe = _probe_valves(case)
    if probe is None:
        return tops
    settings, stopless, valves = probe
    try:
        result = simulate(cycle_inputs_from(cs.cycle_settings(case), **valves))
    except (ReedsimError, ArithmeticError, ValueError) as exc:
        logger.info("lift range: the probe cycle failed (%s); tables keep their default "
                    "range and the cycle reports any lift beyond it", exc)
        return tops
    for v in stopless:
        peak = float(getattr(result, v).peak_lift_m)
        tops[v] = covering_top_m(peak, settings[v].port_diameter_m, settings[v].max_lift_m)
        if tops[v] is not None:
            logger.info("lift range: the %s valve lifts %.3g mm in the probe cycle; its flow "
                        "tables reach %.3g mm", v, peak * 1e3, tops[v] * 1e3)
    return tops


#: most reruns of :func:`cover_analytic` (each extends the analytic tables to the lift seen)
COVER_RERUNS = 3


def _simulate(inputs, start=None, tops=None):
    from rom.cycle import simulate

    return simulate(inputs, start=start)


def cover_analytic(inputs, result=None, *, solve=_simulate):
    """Rerun a cycle whose valves on the *analytic* table went past its top with that table
    reaching :func:`covering_top_m` of the lift reached, until the table covers the motion
    (at most :data:`COVER_RERUNS` times). Computed tables are left alone (reported instead).
    Returns the last ``(inputs, result)``; ``result`` None: simulate ``inputs`` first.

    ``solve(inputs, start, tops)`` solves a rerun (``tops``: valve -> its table's new top;
    default: :func:`rom.cycle.simulate` from ``start``; a cached solve in
    :func:`reedsim.pipeline.stages.case_cycle`)."""
    from rom.flow import analytic_flow

    if result is None:
        result = solve(inputs)
    for _ in range(COVER_RERUNS):
        changes, tops = {}, {}
        for name in cs.VALVE_NAMES:
            valve, summary = getattr(inputs, name), getattr(result, name)
            if valve.flow.backend != "analytic" or summary.lift_beyond_table_m <= 0.0:
                continue
            top = covering_top_m(summary.peak_lift_m, valve.port_diameter_m,
                                 float(valve.flow.lift_m[-1]))
            if top is None or valve.stop_lift_m is not None:
                continue
            changes[name] = replace(valve, flow=analytic_flow(valve.port_diameter_m,
                                                              max_lift_m=top))
            tops[name] = top
            logger.info("lift range: the %s valve lifts %.3g mm past its analytic table; "
                        "rerun with the table reaching %.3g mm", name,
                        summary.lift_beyond_table_m * 1e3, top * 1e3)
        if not changes:
            break
        inputs = replace(inputs, **changes)
        result = solve(inputs, result, tops)
    return inputs, result
