"""Is a computed cycle a result at all? ``ok``, or ``not_pumping`` with the reason.

A cycle that ran to its periodic steady state can still describe a compressor that does not
pump: a re-expansion volume that never lets the suction valve open (huge clearance), a speed
at which the valves cannot follow, a reed too soft to close. Its capacity, COP or EER is then
zero, negative or undefined, which is never a successful result: ``reedsim cycle`` and
``reedsim run`` write what they computed, mark it ``"status": "not_pumping"`` with the reason,
and exit with :data:`EXIT_NOT_PUMPING`.

The check reads only the public summary of :class:`rom.cycle.CycleResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rom.rating import NO_FLOW_SHARE

#: exit code of a run that finished but whose compressor does not pump
EXIT_NOT_PUMPING = 3

#: a compressor delivering less than this share of its swept volume does not pump (the
#: share at which the shell heat balance stops too: rom.rating.NO_FLOW_SHARE)
MIN_VOLUMETRIC_EFFICIENCY = NO_FLOW_SHARE

OK, NOT_PUMPING = "ok", "not_pumping"


@dataclass(frozen=True)
class Status:
    status: str
    reason: str | None = None

    @property
    def ok(self) -> bool:
        return self.status == OK

    def to_dict(self) -> dict:
        return {"status": self.status, "status_reason": self.reason}


def cycle_status(summary: dict) -> Status:
    """:data:`OK`, or :data:`NOT_PUMPING` with the reason, from a cycle summary
    (``CycleResult.summary()``: EER, COP, capacity, mass flow, volumetric efficiency)."""
    names = {"eer_btu_per_wh": "EER", "cop": "COP", "cooling_capacity_w": "cooling capacity",
             "mass_flow_kg_s": "mass flow", "volumetric_efficiency": "volumetric efficiency"}
    values = {k: summary.get(k) for k in names}
    undefined = [names[k] for k, v in values.items()
                 if not isinstance(v, int | float) or not math.isfinite(v)]
    if undefined:
        return Status(NOT_PUMPING, f"{', '.join(undefined)} undefined (no net flow through "
                                   "the valves or no compression work)")
    eta_v = values["volumetric_efficiency"]
    if values["mass_flow_kg_s"] <= 0 or eta_v < MIN_VOLUMETRIC_EFFICIENCY:
        return Status(NOT_PUMPING, f"the compressor delivers {eta_v:.3g} of its swept volume "
                                   f"(volumetric efficiency below {MIN_VOLUMETRIC_EFFICIENCY:g}; "
                                   f"mass flow {values['mass_flow_kg_s']:.3g} kg/s, EER "
                                   f"{values['eer_btu_per_wh']:.3g})")
    for key in ("cooling_capacity_w", "cop", "eer_btu_per_wh"):
        if values[key] <= 0:
            return Status(NOT_PUMPING, f"{names[key]} is {values[key]:.3g} (not positive)")
    return Status(OK)


def not_pumping_message(command: str, status: Status) -> str:
    """The one line on stderr of a run that ends with :data:`EXIT_NOT_PUMPING`."""
    return (f"reedsim {command}: the run finished, but the compressor does not pump: "
            f"{status.reason}\n")
