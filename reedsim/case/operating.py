"""The port Reynolds number of each valve at the case's rating point (issue 11 item 3).

``[<valve>.flow] reynolds_number = "operating"`` asks the viscous flow backends for the port
Reynolds number the valve sees in the compressor (``Re = U_port d / nu = 4 mdot / (pi d mu)``,
``docs/interfaces.md``), estimated from the case before any cycle is run, so the flow stage
still depends on its settings only:

* **states**: suction pressure ``p_s`` and discharge pressure ``p_d`` are the saturation
  pressures at the evaporating and condensing dew points; the gas entering the cylinder is at
  ``(p_s, T_inlet)`` (after suction heating); the gas leaving it is at ``(p_d, s_inlet)``
  (isentropic compression). Viscosities from CoolProp at those two states.
* **mass per revolution**: ideal cycle with isentropic re-expansion of the clearance gas,
  ``m = rho_1 V_max - rho_2 V_c`` (``rho_1``, ``rho_2`` the inlet and discharge densities).
* **open interval**: the suction valve is open from the end of re-expansion
  (``V = V_c rho_2 / rho_1``) to bottom dead centre; the discharge valve from the end of
  compression (``V = V_max rho_1 / rho_2``) to top dead centre (exact crank-slider
  kinematics, :mod:`rom.kinematics`).
* **port flow**: the mean mass flow while open, ``mdot = m f / (open fraction)``.
* **isentropic exponent** ``kappa = cp / cv`` of the upstream state (CoolProp): with ``mdot``,
  the pressure and the density it gives each flow-table row its gap Mach number
  (:mod:`cfd.compressible`, issue 11 item 4).

For the default case (R600a, ASHRAE LBP) this gives Re about 2.2e4 (suction) and 1.6e5
(discharge), the order issue 11 quotes. It ignores valve losses, flutter and leakage (a
real valve opens a little late and its flow peaks above the mean): an estimate for choosing
the Reynolds number of a table, not a cycle result.

This module is part of the case translation (it reads case sections, like
:mod:`reedsim.case.settings`); the flow stage receives the number.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache

from reedsim.case.casefile import Case, CaseError

#: the word of ``[<valve>.flow] reynolds_number`` that asks for the operating value
OPERATING = "operating"


@dataclass(frozen=True)
class OperatingFlow:
    """The rating-point estimate of one valve's port flow (SI)."""

    valve: str
    reynolds_number: float
    mass_flow_kg_s: float          # mean mass flow while the valve is open
    open_fraction: float           # of a revolution
    pressure_pa: float             # on the valve's upstream side
    temperature_k: float
    density_kg_m3: float
    viscosity_pa_s: float
    port_velocity_m_s: float       # U_port = mdot / (rho A_port)
    kappa: float = float("nan")    # cp / cv of the upstream state (the gap Mach number)

    def to_dict(self) -> dict:
        return asdict(self)


def operating_flow(case: Case, valve: str) -> OperatingFlow:
    """The operating-point port flow of ``valve`` (``"suction"`` or ``"discharge"``)."""
    from reedsim.case.settings import inlet_temperature_k

    if valve not in ("suction", "discharge"):
        raise CaseError(f"unknown valve {valve!r}: expected 'suction' or 'discharge'")
    op, comp = case.operating_point, case.compressor
    port = getattr(case, f"{valve}_valve").port
    values = _estimate(op.refrigerant, op.evaporating_temperature_k,
                       op.condensing_temperature_k, inlet_temperature_k(case), comp.bore_m,
                       comp.stroke_m, comp.connecting_rod_m, comp.clearance_volume_m3,
                       op.speed_hz)
    if values is None:
        raise CaseError(f"{case.source}: {valve}_valve.flow.reynolds_number = 'operating': "
                        "the ideal cycle of the case pumps no gas (clearance too large for "
                        "the pressure ratio); give the Reynolds number as a number")
    side = values[valve]
    mdot, frac = side["mass_flow_kg_s"], side["open_fraction"]
    d, mu, rho = port.diameter_m, side["viscosity_pa_s"], side["density_kg_m3"]
    re = 4.0 * mdot / (math.pi * d * mu)
    return OperatingFlow(valve=valve, reynolds_number=re, mass_flow_kg_s=mdot,
                         open_fraction=frac, pressure_pa=side["pressure_pa"],
                         temperature_k=side["temperature_k"], density_kg_m3=rho,
                         viscosity_pa_s=mu, port_velocity_m_s=mdot / (rho * math.pi * d**2 / 4),
                         kappa=side["kappa"])


@lru_cache(maxsize=64)
def _estimate(fluid, te, tc, t_inlet, bore, stroke, rod, clearance, speed_hz):
    """Per side: mass flow while open, open fraction and the gas state (module docstring);
    ``None`` when the ideal cycle delivers nothing. Cached on disk by its inputs and the
    CoolProp version (importing CoolProp takes seconds; a warm run never imports it)."""
    import hashlib
    import json
    from importlib import metadata

    from reedcore.atomic import write_text
    from rom._cache import cache_dir

    args = [fluid, te, tc, t_inlet, bore, stroke, rod, clearance, speed_hz]
    try:
        version = metadata.version("CoolProp")
    except metadata.PackageNotFoundError:  # pragma: no cover
        version = "unknown"
    digest = hashlib.sha256(json.dumps([version, 1, *map(repr, args)]).encode()).hexdigest()
    path = cache_dir() / "coolprop" / f"operating-{digest[:32]}.json"
    try:
        values = json.loads(path.read_text())
        if values is None or (isinstance(values, dict)
                              and set(values) == {"suction", "discharge"}):
            return values
    except (OSError, ValueError):
        pass
    values = _estimate_coolprop(*args)
    try:
        write_text(path, json.dumps(values))
    except OSError:
        pass
    return values


def _estimate_coolprop(fluid, te, tc, t_inlet, bore, stroke, rod, clearance, speed_hz):
    from rom.errors import ModelError
    from rom.kinematics import Kinematics
    from rom.properties import compression_states

    try:
        inlet, outlet = compression_states(fluid, evaporating_temperature_k=te,
                                           condensing_temperature_k=tc,
                                           inlet_temperature_k=t_inlet)
    except ModelError as exc:
        raise CaseError(f"operating port flow: {exc}") from None
    rho1, rho2 = inlet["density_kg_m3"], outlet["density_kg_m3"]
    kin = Kinematics(bore, stroke, rod, clearance)
    v_max = clearance + kin.swept_volume_m3
    v_suction_opens = clearance * rho2 / rho1
    v_discharge_opens = v_max * rho1 / rho2
    if not v_suction_opens < v_max or not v_discharge_opens > clearance:
        return None
    th_s = _crank_angle(kin, v_suction_opens)
    th_d = _crank_angle(kin, v_discharge_opens)
    mass = rho1 * v_max - rho2 * clearance
    frac_s, frac_d = (math.pi - th_s) / (2 * math.pi), th_d / (2 * math.pi)
    return {
        "suction": dict(mass_flow_kg_s=mass * speed_hz / frac_s, open_fraction=frac_s,
                        **inlet),
        "discharge": dict(mass_flow_kg_s=mass * speed_hz / frac_d, open_fraction=frac_d,
                          **outlet),
    }


def _crank_angle(kin, volume_m3: float) -> float:
    """The crank angle in [0, pi] where the cylinder volume is ``volume_m3`` (bisection: the
    volume increases from TDC to BDC); to 1e-12 rad."""
    lo, hi = 0.0, math.pi
    while hi - lo > 1e-12:
        mid = 0.5 * (lo + hi)
        if float(kin.volume_m3(mid)) < volume_m3:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
