"""The pipeline: the stages from reed geometry to EER, chained with a stage cache.

- :mod:`reedsim.pipeline.context`: what a run shares (cache, progress hook, stage records).
- :mod:`reedsim.pipeline.cache`: the on-disk stage cache.
- :mod:`reedsim.pipeline.build`: stage settings and stage results -> the cycle's inputs.
- :mod:`reedsim.pipeline.stages`: the stages and :func:`compute`, which chains them.

Writing the report folder of ``reedsim run`` is :func:`reedsim.report.run`.
"""

from reedsim.pipeline.context import Context, NullProgress, StageRecord
from reedsim.pipeline.stages import (
    DEFAULT_COMPUTED_BACKEND,
    PRIMARY_ROUTE,
    ROUTES,
    STAGES,
    Cycles,
    Entitlements,
    FlowResult,
    Flows,
    Geometries,
    Meshes,
    Modes,
    PipelineError,
    PipelineResult,
    Valves,
    case_valves,
    compute,
    cycle_stage,
    entitlement_stage,
    flow_stage,
    geometry_stage,
    mesh_stage,
    modes_stage,
    plate_models,
    solve_flow,
    valves_stage,
)

__all__ = ["DEFAULT_COMPUTED_BACKEND", "PRIMARY_ROUTE", "ROUTES", "STAGES", "Context",
           "Cycles", "Entitlements", "FlowResult", "Flows", "Geometries", "Meshes", "Modes",
           "NullProgress", "PipelineError", "PipelineResult", "StageRecord", "Valves",
           "case_valves", "compute", "cycle_stage", "entitlement_stage", "flow_stage",
           "geometry_stage", "mesh_stage", "modes_stage", "plate_models", "solve_flow",
           "valves_stage"]
