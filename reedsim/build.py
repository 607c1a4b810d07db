"""Deprecated alias of :mod:`reedsim.pipeline.build` (kept for one release, CHANGELOG.md)."""

from reedsim.pipeline.build import (  # noqa: F401
    cycle_inputs,
    cycle_inputs_from,
    gas_from_case,
    valve_from_case,
    valve_model,
)
