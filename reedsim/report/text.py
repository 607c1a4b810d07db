"""Plain-text and CSV renderings of cycle results (no plotting dependencies)."""

from __future__ import annotations

import io

import numpy as np

TRACE_COLUMNS = (
    ("crank_angle_deg", "theta_deg"), ("volume_m3", "volume_m3"),
    ("pressure_pa", "pressure_pa"), ("temperature_k", "temperature_k"),
    ("suction_lift_m", "suction_lift_m"), ("discharge_lift_m", "discharge_lift_m"),
    ("suction_mass_flow_kg_s", "suction_mass_flow_kg_s"),
    ("discharge_mass_flow_kg_s", "discharge_mass_flow_kg_s"),
    ("suction_side_pressure_pa", "suction_side_pressure_pa"),
    ("discharge_side_pressure_pa", "discharge_side_pressure_pa"),
)


def traces_csv(result, columns) -> str:
    """CSV of a result's traces: ``columns`` is ``((csv name, attribute), ...)``; 9 digits."""
    cols = [np.asarray(getattr(result, attr), float) for _, attr in columns]
    buf = io.StringIO()
    buf.write(",".join(name for name, _ in columns) + "\n")
    np.savetxt(buf, np.column_stack(cols), delimiter=",", fmt="%.9g")
    return buf.getvalue()


def cycle_traces_csv(result) -> str:
    return traces_csv(result, TRACE_COLUMNS)


def _fmt(value, scale=1.0, digits=3, unit=""):
    if value is None:
        return "n/a"
    return f"{value * scale:.{digits}f}{unit}"


def _rating_line(s: dict) -> list[str]:
    r = s.get("rating")
    if not r:
        return []
    liquid = ("saturated liquid" if r["liquid_saturated"]
              else f"liquid {r['liquid_temperature_k']:.2f} K")
    return [f"rating: {r['convention']} (suction gas {r['suction_temperature_k']:.2f} K, "
            f"{liquid}; suction heating {r['suction_heating']})"]


def cycle_summary_text(s: dict) -> str:
    lines = [
        f"case: {s.get('case', '?')}",
        f"periodic steady state after {s['cycles_to_converge']} revolutions "
        f"(tolerance {s['periodic_tolerance']:.0e})",
        *_rating_line(s),
        "",
        f"  EER                   {_fmt(s['eer_btu_per_wh'], digits=3)} Btu/(W h)",
        f"  COP                   {_fmt(s['cop'], digits=3)}",
        f"  cooling capacity      {_fmt(s['cooling_capacity_w'], digits=1)} W",
        f"  mass flow             {_fmt(s['mass_flow_kg_s'], 3600, 3)} kg/h",
        f"  indicated power       {_fmt(s['indicated_power_w'], digits=2)} W",
        f"  shaft power           {_fmt(s['shaft_power_w'], digits=2)} W",
        f"  electrical power      {_fmt(s['electrical_power_w'], digits=2)} W",
        f"  volumetric efficiency {_fmt(s['volumetric_efficiency'], digits=3)}",
        f"  isentropic efficiency {_fmt(s['isentropic_efficiency'], digits=3)} (shaft)",
        f"  mass / energy balance {s['mass_balance_error']:.1e} / {s['energy_balance_error']:.1e}",
        "",
        "  valve                     suction    discharge",
    ]
    rows = [
        ("openings per cycle", "openings_per_cycle", 1, 0, ""),
        ("flutter oscillations", "flutter_oscillations", 1, 0, ""),
        ("opens at [deg]", "open_angle_deg", 1, 1, ""),
        ("closes at [deg]", "close_angle_deg", 1, 1, ""),
        ("peak lift [mm]", "peak_lift_m", 1e3, 3, ""),
        ("seat impact [m/s]", "seat_impact_velocity_m_s", 1, 2, ""),
        ("stop impact [m/s]", "stop_impact_velocity_m_s", 1, 2, ""),
        ("valve loss [W]", "valve_loss_w", 1, 3, ""),
        ("backflow [mg/cycle]", "backflow_kg", 1e6, 3, ""),
        ("peak stress [MPa]", "peak_bending_stress_pa", 1e-6, 0, ""),
        ("fatigue margin", "fatigue_margin", 1, 2, ""),
    ]
    for label, key, scale, digits, _ in rows:
        a, b = s["suction"][key], s["discharge"][key]
        if isinstance(a, int) and isinstance(b, int):
            lines.append(f"  {label:<24}{a:>9d}    {b:>9d}")
        else:
            lines.append(f"  {label:<24}{_fmt(a, scale, digits):>9}    {_fmt(b, scale, digits):>9}")
    ent = s.get("entitlement")
    if ent:
        lines += ["", "  entitlement (delta EER)    Btu/(W h)        %"]
        for valve in ("suction", "discharge"):
            for kind, label in (("no_flutter", "no flutter"),
                                ("instantaneous_opening", "instantaneous opening")):
                d = ent[f"{valve}_{kind}_delta_eer_btu_per_wh"]
                pc = ent[f"{valve}_{kind}_delta_eer_percent"]
                name = f"{valve} {label}"
                lines.append(f"  {name:<30}{_fmt(d, digits=4):>9}  {_fmt(pc, digits=2):>7}")
    return "\n".join(lines) + "\n"
