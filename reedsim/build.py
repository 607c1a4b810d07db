"""Translate a validated :class:`~reedsim.case.Case` into the stages' own input objects.

The stages never see the case; this module is the only place that knows both.
"""

from __future__ import annotations

import csv

import numpy as np

from reedsim.case import Case, CaseError
from rom.cycle import CycleInputs, Plenum, SolverOptions
from rom.flow import ValveFlow, analytic_flow, as_valve_flow
from rom.kinematics import Kinematics
from rom.properties import gas_model
from rom.valve import ValveMode, ValveModel, beam_modes, modes_from_structural_model

VALVE_NAMES = ("suction", "discharge")


def inlet_temperature_k(case: Case) -> float:
    """Cylinder-inlet gas temperature after suction heating (effectiveness model)."""
    op, sh = case.operating_point, case.suction_heating
    return op.suction_temperature_k + sh.effectiveness * (
        sh.shell_temperature_k - op.suction_temperature_k)


def gas_from_case(case: Case, *, kind: str | None = None):
    op, cyl = case.operating_point, case.cylinder
    return gas_model(
        kind or cyl.gas_model, op.refrigerant,
        evaporating_temperature_k=op.evaporating_temperature_k,
        condensing_temperature_k=op.condensing_temperature_k,
        suction_temperature_k=op.suction_temperature_k,
        liquid_temperature_k=op.liquid_temperature_k,
        inlet_temperature_k=inlet_temperature_k(case),
        polytropic_exponent=cyl.polytropic_exponent)


def max_lift_m(case: Case, valve: str) -> float:
    """Top of the flow-table range: the stop, or 0.4 port diameters without one."""
    section = getattr(case, f"{valve}_valve")
    return section.stop_lift_m or 0.4 * section.port.diameter_m


def analytic_flow_from_case(case: Case, valve: str) -> ValveFlow:
    section = getattr(case, f"{valve}_valve")
    return analytic_flow(section.port.diameter_m, max_lift_m=max_lift_m(case, valve))


def valve_from_case(case: Case, valve: str, *, structural=None, flow=None) -> ValveModel:
    """The valve model; ``structural``: a plate-FEM StructuralModel for structure = 'plate';
    ``flow``: a flow table (any object with the INTERFACES.md columns) for computed flow."""
    sec = getattr(case, f"{valve}_valve")
    reed, mat, port = sec.reed, sec.material, sec.port
    if sec.structure == "plate":
        if structural is None:
            raise CaseError(f"{valve}_valve.structure = 'plate' needs the plate FEM result "
                            "(run through the pipeline: reedsim run)")
        modes = modes_from_structural_model(structural, n_modes=sec.modes,
                                            damping_ratio=sec.damping_ratio)
        static = float(structural.static_stiffness_point_n_per_m)
        stress = _plate_modal_stress(structural, sec.modes)
    elif sec.structure == "identified":
        modes, static, stress = _identified_modes(case, valve)
    else:
        if reed.shape == "file":
            raise CaseError(f"{valve}_valve.structure = 'beam' needs a parametric reed shape; "
                            "a CAD reed needs structure = 'plate'")
        modes, static, info = beam_modes(
            free_length_m=reed.free_length_m, width_m=reed.width_m,
            thickness_m=reed.thickness_m, youngs_modulus_pa=mat.youngs_modulus_pa,
            density_kg_m3=mat.density_kg_m3, port_center_m=port.center_from_clamp_m,
            port_diameter_m=port.diameter_m, damping_ratio=sec.damping_ratio,
            shape=reed.shape)
        stress = (info["stress_per_modal_coordinate_pa"],)
    table = analytic_flow_from_case(case, valve) if flow is None else as_valve_flow(flow)
    return ValveModel(
        name=valve, modes=tuple(modes), flow=table, port_diameter_m=port.diameter_m,
        stop_lift_m=sec.stop_lift_m, preload_n=sec.preload_n,
        seat_restitution=sec.seat_restitution, stop_restitution=sec.stop_restitution,
        contact_rest_speed_m_s=sec.contact_rest_speed_m_s, leakage_gap_m=sec.leakage_gap_m,
        stiction=sec.stiction == "squeeze_film", oil_viscosity_pa_s=sec.oil_viscosity_pa_s,
        oil_film_thickness_m=sec.oil_film_thickness_m, seat_land_width_m=port.seat_land_width_m,
        structure=sec.structure, static_stiffness_n_per_m=static,
        stress_per_modal_coordinate_pa=stress, endurance_limit_pa=mat.endurance_limit_pa)


def _identified_modes(case: Case, valve: str):
    """Mode 1 from a measured frequency and modal mass; the port-mean factor eta and the
    stress per unit lift come from beam theory of the reed (eta is within 0.2 % of 1 for a
    reed over its port, docs/rom.md)."""
    sec = getattr(case, f"{valve}_valve")
    reed, mat, port = sec.reed, sec.material, sec.port
    mass = sec.identified_modal_mass_kg
    phi = 1.0 / np.sqrt(mass)
    eta, stress_per_lift = 1.0, None
    if reed.shape != "file":
        (beam,), _k, info = beam_modes(
            free_length_m=reed.free_length_m, width_m=reed.width_m,
            thickness_m=reed.thickness_m, youngs_modulus_pa=mat.youngs_modulus_pa,
            density_kg_m3=mat.density_kg_m3, port_center_m=port.center_from_clamp_m,
            port_diameter_m=port.diameter_m, damping_ratio=sec.damping_ratio, shape=reed.shape)
        eta = beam.gamma_port / (np.pi * port.diameter_m**2 / 4 * beam.phi_port)
        stress_per_lift = info["stress_per_modal_coordinate_pa"] / beam.phi_port
    area = np.pi * port.diameter_m**2 / 4
    mode = ValveMode(sec.identified_natural_frequency_hz, sec.damping_ratio, phi,
                     eta * area * phi, "bending")
    omega = 2 * np.pi * sec.identified_natural_frequency_hz
    stress = None if stress_per_lift is None else (stress_per_lift * phi,)
    return (mode,), omega**2 * mass, stress


def _plate_modal_stress(structural, n_modes: int) -> tuple[float, ...] | None:
    """Peak surface von Mises stress per unit modal coordinate of each port mode (FEM)."""
    indices = structural.port_mode_indices(n_modes)
    try:
        return tuple(float(structural.modal_stress(np.eye(len(indices))[i],
                                                   mode_indices=indices).von_mises_pa)
                     for i in range(len(indices)))
    except (AttributeError, TypeError, ValueError):
        return None


def read_pressure_trace(case: Case, line: str):
    """(crank_angle_deg, pressure_pa) from a CSV named by [<line>] pressure_trace_file."""
    name = getattr(case, line).pressure_trace_file
    if name is None:
        return None
    path = case.resolve_path(name)
    try:
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise CaseError(f"{path}: cannot read pressure trace ({exc.strerror})") from None
    if not rows or not {"crank_angle_deg", "pressure_pa"} <= set(rows[0]):
        raise CaseError(f"{path}: expected CSV columns crank_angle_deg, pressure_pa")
    try:
        deg = np.array([float(r["crank_angle_deg"]) for r in rows])
        p = np.array([float(r["pressure_pa"]) for r in rows])
    except (TypeError, ValueError):
        raise CaseError(f"{path}: non-numeric value in crank_angle_deg or pressure_pa") from None
    if deg.size < 4 or np.any(np.diff(deg) <= 0) or np.any(p <= 0) or not np.all(np.isfinite(p)):
        raise CaseError(f"{path}: expected >= 4 rows, increasing crank angles, pressures > 0")
    return deg, p


def _plenum(case: Case, line: str):
    sec = getattr(case, line)
    if sec.plenum_volume_m3 is None:
        return None
    return Plenum(sec.plenum_volume_m3, sec.line_diameter_m, sec.line_length_m,
                  sec.loss_coefficient)


def cycle_inputs(case: Case, *, suction: ValveModel | None = None,
                 discharge: ValveModel | None = None, gas=None) -> CycleInputs:
    """CycleInputs from the case (valves from beam theory and the analytic table by default)."""
    comp, cyl, sol = case.compressor, case.cylinder, case.solver
    kin = Kinematics(comp.bore_m, comp.stroke_m, comp.connecting_rod_m,
                     comp.clearance_volume_m3)
    return CycleInputs(
        kinematics=kin, speed_hz=case.operating_point.speed_hz,
        gas=gas or gas_from_case(case),
        suction=suction or valve_from_case(case, "suction"),
        discharge=discharge or valve_from_case(case, "discharge"),
        mechanical_efficiency=comp.mechanical_efficiency,
        motor_efficiency=comp.motor_efficiency,
        heat_transfer=cyl.heat_transfer == "adair", wall_temperature_k=cyl.wall_temperature_k,
        piston_gap_m=cyl.piston_gap_m, piston_length_m=cyl.piston_length_m,
        suction_plenum=_plenum(case, "suction_line"),
        discharge_plenum=_plenum(case, "discharge_line"),
        suction_pressure_trace=read_pressure_trace(case, "suction_line"),
        discharge_pressure_trace=read_pressure_trace(case, "discharge_line"),
        solver=SolverOptions(sol.periodic_tolerance, sol.max_cycles, sol.relative_tolerance,
                             sol.max_step_deg, sol.output_points))
