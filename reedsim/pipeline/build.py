"""Stage settings and stage results -> the cycle's inputs (valve models, gas, CycleInputs).

The settings come from :mod:`reedsim.case.settings` (the only reader of the case); this module
turns them, with the plate-FEM result and the flow table where a valve uses them, into the
objects of :mod:`rom`. Valve structure kinds are a registry: the physics of each kind is a
builder in :mod:`rom.structures`, and :data:`STRUCTURES` here says which settings it takes.

``valve_from_case``, ``cycle_inputs`` and ``gas_from_case`` take a case for convenience
(tests, scripts) and go through the same settings functions.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import asdict
from typing import TYPE_CHECKING

import numpy as np

from reedsim.case import Case, CaseError
from reedsim.case.settings import (
    VALVE_NAMES,
    CycleSettings,
    GasSettings,
    RigSettings,
    ValveSettings,
    cycle_settings,
    gas_settings,
    valve_settings,
)

if TYPE_CHECKING:
    from fem import StructuralModel
    from rom.cycle import CycleInputs
    from rom.flow import ValveFlow
    from rom.rig import RigInputs
    from rom.valve import ValveModel

__all__ = ["STRUCTURES", "VALVE_NAMES", "cycle_inputs", "cycle_inputs_from", "gas_from_case",
           "gas_model_from", "register_structure", "rig_inputs_from", "rig_valve",
           "valve_from_case", "valve_model"]

#: per valve structure kind (the registry of :mod:`rom.structures`): the keyword arguments of
#: its builder from the valve's settings and the plate-FEM result (None unless "plate")
StructureArguments = Callable[[ValveSettings, "StructuralModel | None"], dict]
STRUCTURES: dict[str, StructureArguments] = {}

logger = logging.getLogger(__name__)


def register_structure(name: str, arguments: StructureArguments) -> StructureArguments:
    """Say how the settings feed the rom builder of structure kind ``name`` (registered with
    :func:`rom.structures.register_structure`)."""
    STRUCTURES[name] = arguments
    return arguments


def _beam_reed(vs: ValveSettings):
    from rom.structures import BeamReed

    b = vs.beam
    return BeamReed(free_length_m=b.free_length_m, width_m=b.width_m,
                    thickness_m=vs.reed_thickness_m, youngs_modulus_pa=vs.youngs_modulus_pa,
                    density_kg_m3=b.density_kg_m3, port_center_m=vs.port_center_from_clamp_m,
                    port_diameter_m=vs.port_diameter_m, damping_ratio=vs.damping_ratio,
                    shape=b.shape)


def _beam(vs: ValveSettings, structural=None) -> dict:
    if vs.beam is None:
        raise CaseError(f"{vs.name}_valve.structure = 'beam' needs a parametric reed shape; "
                        "a CAD reed needs structure = 'plate'")
    return asdict(_beam_reed(vs))


def _plate(vs: ValveSettings, structural=None) -> dict:
    if structural is None:
        raise CaseError(f"{vs.name}_valve.structure = 'plate' needs the plate FEM result "
                        "(run through the pipeline: reedsim run)")
    from reedsim.pipeline.detail import dropped_modes

    for message in dropped_modes(vs.name, vs.n_modes, structural):
        logger.warning(message)
    return dict(structural_model=structural, n_modes=vs.n_modes,
                damping_ratio=vs.damping_ratio)


def _identified(vs: ValveSettings, structural=None) -> dict:
    """Mode 1 from the measured frequency and modal mass; eta and the stress per lift from
    beam theory of a parametric reed (rom.structures.identified_structure)."""
    return dict(natural_frequency_hz=vs.identified_natural_frequency_hz,
                modal_mass_kg=vs.identified_modal_mass_kg, port_diameter_m=vs.port_diameter_m,
                damping_ratio=vs.damping_ratio,
                beam=None if vs.beam is None else _beam_reed(vs))


register_structure("beam", _beam)
register_structure("plate", _plate)
register_structure("identified", _identified)


def valve_model(vs: ValveSettings, *, structural: StructuralModel | None = None,
                flow=None) -> ValveModel:
    """The valve model of ``vs``; ``structural``: the plate-FEM result (structure 'plate');
    ``flow``: a computed flow table (any object with the docs/interfaces.md columns), else
    the analytic table up to the stop or 0.4 port diameters."""
    from rom.flow import analytic_flow, as_valve_flow
    from rom.structures import get_structure
    from rom.valve import ValveModel

    try:
        arguments = STRUCTURES[vs.structure]
    except KeyError:
        raise CaseError(f"{vs.name}_valve.structure = {vs.structure!r}: unknown (known: "
                        f"{', '.join(sorted(STRUCTURES))})") from None
    built = get_structure(vs.structure)(**arguments(vs, structural))
    modes, static, stress = (built.modes, built.static_stiffness_n_per_m,
                             built.stress_per_modal_coordinate_pa)
    table: ValveFlow = (analytic_flow(vs.port_diameter_m, max_lift_m=vs.max_lift_m)
                        if flow is None else as_valve_flow(flow))
    return ValveModel(
        name=vs.name, modes=tuple(modes), flow=table, port_diameter_m=vs.port_diameter_m,
        stop_lift_m=vs.stop_lift_m, preload_n=vs.preload_n,
        seat_restitution=vs.seat_restitution, stop_restitution=vs.stop_restitution,
        contact_rest_speed_m_s=vs.contact_rest_speed_m_s, leakage_gap_m=vs.leakage_gap_m,
        stiction=vs.stiction, oil_viscosity_pa_s=vs.oil_viscosity_pa_s,
        oil_film_thickness_m=vs.oil_film_thickness_m, seat_land_width_m=vs.seat_land_width_m,
        structure=vs.structure, static_stiffness_n_per_m=static,
        stress_per_modal_coordinate_pa=stress, endurance_limit_pa=vs.endurance_limit_pa)


def gas_model_from(gs: GasSettings):
    from rom.properties import gas_model

    return gas_model(
        gs.kind, gs.refrigerant, evaporating_temperature_k=gs.evaporating_temperature_k,
        condensing_temperature_k=gs.condensing_temperature_k,
        suction_temperature_k=gs.suction_temperature_k,
        liquid_temperature_k=gs.liquid_temperature_k,
        inlet_temperature_k=gs.inlet_temperature_k, polytropic_exponent=gs.polytropic_exponent)


def _trace(trace):
    if trace is None:
        return None
    return np.array(trace.crank_angle_deg), np.array(trace.pressure_pa)


def _plenum(ps):
    from rom.cycle import Plenum

    if ps is None:
        return None
    return Plenum(ps.volume_m3, ps.line_diameter_m, ps.line_length_m, ps.loss_coefficient)


def cycle_inputs_from(cs: CycleSettings, *, suction: ValveModel, discharge: ValveModel,
                      gas=None) -> CycleInputs:
    """The cycle's inputs from its settings and the two valve models."""
    from rom.cycle import CycleInputs, SolverOptions
    from rom.kinematics import Kinematics

    return CycleInputs(
        kinematics=Kinematics(cs.bore_m, cs.stroke_m, cs.connecting_rod_m,
                              cs.clearance_volume_m3),
        speed_hz=cs.speed_hz, gas=gas or gas_model_from(cs.gas),
        suction=suction, discharge=discharge,
        mechanical_efficiency=cs.mechanical_efficiency, motor_efficiency=cs.motor_efficiency,
        heat_transfer=cs.heat_transfer, wall_temperature_k=cs.wall_temperature_k,
        piston_gap_m=cs.piston_gap_m, piston_length_m=cs.piston_length_m,
        suction_plenum=_plenum(cs.suction_plenum),
        discharge_plenum=_plenum(cs.discharge_plenum),
        suction_pressure_trace=_trace(cs.suction_pressure_trace),
        discharge_pressure_trace=_trace(cs.discharge_pressure_trace),
        solver=SolverOptions(cs.periodic_tolerance, cs.max_cycles, cs.relative_tolerance,
                             cs.max_step_deg, cs.output_points),
        friction_torque_n_m=cs.friction_torque_n_m,
        viscous_friction_n_m_s=cs.viscous_friction_n_m_s,
        motor_constant_loss_w=cs.motor_constant_loss_w,
        shell_balance=_shell_balance(cs.shell_balance), rating_convention=cs.gas.convention)


def _shell_balance(sb):
    from rom.rating import ShellBalance

    if sb is None:
        return None
    return ShellBalance(sb.loss_fraction, sb.conductance_w_k, sb.shell_temperature_k)


def rig_valve(rs: RigSettings, model: ValveModel) -> ValveModel:
    """The valve model on the rig; rig-identified frequency and mass replace mode 1's."""
    from dataclasses import replace

    if rs.identified_natural_frequency_hz is None:
        return model
    m1 = model.modes[0]
    phi = m1.phi_port
    if rs.identified_modal_mass_kg is not None:
        phi = 1.0 / np.sqrt(rs.identified_modal_mass_kg)
    mode = replace(m1, frequency_hz=rs.identified_natural_frequency_hz, phi_port=phi,
                   gamma_port=m1.gamma_port * phi / m1.phi_port)
    return replace(model, modes=(mode, *model.modes[1:]))


def rig_inputs_from(rs: RigSettings, *, valve: ValveModel) -> RigInputs:
    """The rig's inputs from its settings and the model of the valve on it (identified
    frequency and mass applied)."""
    from rom.rig import ConstantOpening, RigInputs, SlottedDisc

    if rs.disc == "open":
        area = rs.open_area_m2 or rs.disc_discharge_coefficient * np.pi * (
            rs.nozzle_diameter_m / 2) ** 2
        disc = ConstantOpening(area)
    else:
        disc = SlottedDisc(rs.slots, rs.pulse_frequency_hz, rs.slot_width_m, rs.pitch_radius_m,
                           rs.nozzle_diameter_m, rs.slot_shape, rs.disc_discharge_coefficient)
    return RigInputs(
        valve=rig_valve(rs, valve), supply_pressure_pa=rs.supply_pressure_pa, disc=disc,
        manifold_volume_m3=rs.manifold_volume_m3, gas=rs.gas,
        atmospheric_pressure_pa=rs.atmospheric_pressure_pa, temperature_k=rs.temperature_k,
        manifold_model=rs.manifold_model, oil_added_mass_kg=rs.oil_added_mass_kg,
        duration_s=rs.duration_s, sample_rate_hz=rs.sample_rate_hz)


# ---------------------------------------------------------------------------------------
# the same from a case (through the settings functions)


def valve_from_case(case: Case, valve: str, *, structural=None, flow=None) -> ValveModel:
    """:func:`valve_model` of the case's ``valve`` (``"suction"`` or ``"discharge"``)."""
    return valve_model(valve_settings(case, valve), structural=structural, flow=flow)


def gas_from_case(case: Case, *, kind: str | None = None):
    return gas_model_from(gas_settings(case, kind=kind))


def cycle_inputs(case: Case, *, suction: ValveModel | None = None,
                 discharge: ValveModel | None = None, gas=None) -> CycleInputs:
    """CycleInputs from the case (valves from beam theory and the analytic table by default)."""
    return cycle_inputs_from(cycle_settings(case),
                             suction=suction or valve_from_case(case, "suction"),
                             discharge=discharge or valve_from_case(case, "discharge"),
                             gas=gas)
