"""``reedsim rig simulate|identify``: the pressure-pulse valve rig (Bhakta et al. 2012, sec. 4.2).

``reedsim rig simulate [CASE] [--valve V] [--supply-pressure-pa P] [--pulse-frequency-hz F]
[--slots N] [--constant] [--manifold-volume-m3 V] [--duration-s T] [--json] [--out DIR]``
simulates the rig from the case's ``[rig]`` section (flags override it) and writes
``rig_traces.csv`` and ``rig.png`` (differential pressure and lift against time).

``reedsim rig identify DATA.csv [--kind K] [--static-stiffness-n-per-m K |
--added-mass-kg M --loaded-data LOADED.csv] [--valve V] [--json] [--out FRAGMENT.toml]``
fits the natural frequency and damping ratio of a lift trace (columns ``time_*`` and
``lift_*``, unit in the name), and the modal mass and stiffness from a static stiffness or
an added-mass test; ``--out`` writes them as a case fragment.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from reedsim.case import Case
from reedsim.cli._common import (
    VALVE_CHOICES,
    add_case_argument,
    load_case,
    output_dir,
    print_json,
    save_figure,
    write_atomic,
)

NAME = "rig"
HELP = "pressure-pulse valve rig: simulate it, or identify frequency, damping, mass, stiffness"

logger = logging.getLogger(__name__)

TRACE_COLUMNS = (
    ("time_s", "time_s"), ("dp_pa", "differential_pressure_pa"), ("lift_m", "lift_m"),
    ("velocity_m_s", "velocity_m_s"), ("disc_area_m2", "disc_area_m2"),
    ("disc_mass_flow_kg_s", "disc_mass_flow_kg_s"),
    ("valve_mass_flow_kg_s", "valve_mass_flow_kg_s"),
    ("manifold_temperature_k", "manifold_temperature_k"), ("valve_state", "valve_state"),
)


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="rig_command", metavar="ACTION")
    sim = sub.add_parser("simulate", help="simulate the rig: dp and lift against time")
    add_case_argument(sim)
    sim.add_argument("--valve", choices=sorted(VALVE_CHOICES), default=None,
                     help="valve on the rig (default: [rig] valve)")
    sim.add_argument("--supply-pressure-pa", type=float, default=None, metavar="P",
                     help="supply pressure above the atmosphere (gauge)")
    sim.add_argument("--pulse-frequency-hz", type=float, default=None, metavar="F")
    sim.add_argument("--slots", type=int, default=None, metavar="N")
    sim.add_argument("--constant", action="store_true",
                     help="disc standing open: constant supply (no pulses)")
    sim.add_argument("--manifold-volume-m3", type=float, default=None, metavar="V")
    sim.add_argument("--duration-s", type=float, default=None, metavar="T")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--out", metavar="DIR", help="write rig_traces.csv and rig.png")
    ident = sub.add_parser("identify", help="natural frequency, damping, mass and stiffness "
                           "from a measured lift trace")
    ident.add_argument("data", metavar="DATA.csv", help="CSV with time_* and lift_* columns")
    ident.add_argument("--kind", choices=("auto", "decay", "step", "pulse"), default="auto")
    group = ident.add_mutually_exclusive_group()
    group.add_argument("--static-stiffness-n-per-m", type=float, default=None, metavar="K")
    group.add_argument("--added-mass-kg", type=float, default=None, metavar="M")
    ident.add_argument("--loaded-data", metavar="LOADED.csv", default=None,
                       help="the trace with the added mass (with --added-mass-kg)")
    ident.add_argument("--valve", choices=sorted(VALVE_CHOICES), default="suction",
                       help="valve the fragment refers to (default: suction)")
    ident.add_argument("--json", action="store_true", help="print one JSON object")
    ident.add_argument("--out", metavar="FRAGMENT.toml", help="write the case fragment")


def run(args) -> int:
    from reedsim.case import CaseError

    if args.rig_command == "simulate":
        return _simulate(args)
    if args.rig_command == "identify":
        return _identify(args)
    raise CaseError("rig: expected an action, 'simulate' or 'identify'")


# ---------------------------------------------------------------------------------------
# simulate


def rig_inputs(case: Case, *, constant: bool = False, **overrides):
    """RigInputs from the case's ``[rig]`` section, with optional overrides
    (:func:`reedsim.case.settings.rig_settings`)."""
    from reedsim.case.settings import rig_settings
    from reedsim.pipeline import build

    settings = rig_settings(case, constant=constant, **overrides)
    return build.rig_inputs_from(settings, valve=build.valve_from_case(case, settings.valve))


def traces_csv(result) -> str:
    from reedsim.report.text import traces_csv as table

    return table(result, TRACE_COLUMNS)


def plot_rig(result, path: Path) -> None:
    """dp and lift against time (two axes), written atomically as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5))
    t_ms = result.time_s * 1e3
    ax.plot(t_ms, result.differential_pressure_pa / 1e3, color="tab:red", lw=1.0)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("differential pressure [kPa]", color="tab:red")
    ax2 = ax.twinx()
    ax2.plot(t_ms, result.lift_m * 1e3, color="tab:blue", lw=1.0)
    ax2.set_ylabel("lift [mm]", color="tab:blue")
    stop = result.inputs.valve.stop_lift_m
    if stop is not None:
        ax2.axhline(stop * 1e3, color="tab:blue", ls="--", lw=0.8)
    ax.set_title(f"pressure-pulse rig: {result.inputs.valve.name} valve")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def _simulate(args) -> int:
    from rom.rig import SlottedDisc, oscillation_metrics, pulse_metrics, simulate_rig

    case = load_case(args)
    _check_flags(case, args)
    out = output_dir(args.out)
    inputs = rig_inputs(case, valve=args.valve, supply_pressure_pa=args.supply_pressure_pa,
                        pulse_frequency_hz=args.pulse_frequency_hz, slots=args.slots,
                        constant=args.constant, manifold_volume_m3=args.manifold_volume_m3,
                        duration_s=args.duration_s)
    result = simulate_rig(inputs)
    summary = {"valve": inputs.valve.name, **result.summary(),
               "supply_pressure_pa": inputs.supply_pressure_pa,
               "manifold_volume_m3": inputs.manifold_volume_m3,
               "case": case.source, "case_hash": case.hash()}
    if isinstance(inputs.disc, SlottedDisc):
        summary["pulse_frequency_hz"] = inputs.disc.pulse_frequency_hz
        summary["pulses"] = pulse_metrics(result)
    else:
        summary["oscillation"] = oscillation_metrics(result)
    if out is not None:
        write_atomic(out / "rig_traces.csv", traces_csv(result))
        plot_rig(result, out / "rig.png")
    if args.json:
        print_json(summary)
    else:
        sys.stdout.write(_simulate_text(summary))
    return 0


#: flags of ``rig simulate`` and the [rig] keys they override (validated as those keys)
FLAG_KEYS = {"supply_pressure_pa": "--supply-pressure-pa",
             "pulse_frequency_hz": "--pulse-frequency-hz", "slots": "--slots",
             "manifold_volume_m3": "--manifold-volume-m3", "duration_s": "--duration-s"}


def _check_flags(case: Case, args) -> None:
    """Each override passes the check of the [rig] key it replaces (finite, sign, type)."""
    from reedsim.case import CaseError

    for key, flag in FLAG_KEYS.items():
        value = getattr(args, key)
        if value is None:
            continue
        try:
            case.replace({f"rig.{key}": value})
        except CaseError as exc:
            reason = str(exc).rsplit(f"rig.{key}: ", 1)[-1]
            raise CaseError(f"{flag} {value!r}: {reason}") from None


def _simulate_text(s: dict) -> str:
    lines = [f"rig: {s['valve']} valve, supply {s['supply_pressure_pa'] / 1e3:.3g} kPa (gauge), "
             f"manifold {s['manifold_volume_m3'] * 1e6:.3g} cm^3",
             f"  natural frequency      {s['natural_frequency_hz']:.2f} Hz",
             f"  peak lift              {s['peak_lift_m'] * 1e3:.3f} mm",
             f"  max differential p     {s['max_differential_pressure_pa'] / 1e3:.3f} kPa",
             f"  time on stop           {100 * s['time_on_stop_fraction']:.1f} %",
             f"  seat / stop impacts    {s['seat_impacts']} / {s['stop_impacts']}"]
    for p in s.get("pulses", []):
        f = p["flutter_frequency_hz"]
        lines.append(f"  pulse {p['pulse']}: peak {p['peak_lift_m'] * 1e3:.3f} mm, "
                     f"{p['flutter_peaks']} flutter peaks"
                     + (f" at {f:.1f} Hz" if f else "")
                     + f", {100 * p['open_time_on_stop_fraction']:.0f} % of the pulse on the stop")
    osc = s.get("oscillation")
    if osc:
        lines.append(f"  oscillation {osc['frequency_hz']:.1f} Hz about "
                     f"{osc['mean_lift_m'] * 1e3:.3f} mm, amplitude "
                     f"{osc['lift_amplitude_m'] * 1e3:.4f} mm, dp - lift phase "
                     f"{osc['phase_dp_minus_lift_deg']:.0f} deg")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# identify


def _read_trace(path: str):
    from reedsim.measured import read_measured

    data = read_measured(path)
    data.require("time_s")
    lift = "lift_m"
    if not data.has(lift):
        for name in ("suction_lift_m", "discharge_lift_m"):
            if data.has(name):
                lift = name
                break
    data.require(lift)
    data.check_increasing("time_s")
    return data, data["time_s"], data[lift]


def _identify_file(path: str, kind: str):
    from rom.identify import IdentificationError, identify_response

    _, t, x = _read_trace(path)
    try:
        return identify_response(t, x, kind=kind)
    except IdentificationError as exc:
        raise IdentificationError(f"{path}: {exc}") from None


def _identify(args) -> int:
    from rom.identify import IdentificationError, modal_from_added_mass, modal_from_static_stiffness

    ident = _identify_file(args.data, args.kind)
    out = {"data": args.data, **ident.to_dict()}
    modal = None
    if args.static_stiffness_n_per_m is not None:
        modal = modal_from_static_stiffness(ident, args.static_stiffness_n_per_m)
    elif args.added_mass_kg is not None:
        if args.loaded_data is None:
            raise IdentificationError("--added-mass-kg needs --loaded-data LOADED.csv (the "
                                      "trace measured with the mass added at the port)")
        loaded = _identify_file(args.loaded_data, args.kind)
        out["loaded"] = loaded.to_dict()
        modal = modal_from_added_mass(ident, loaded, args.added_mass_kg)
    elif args.loaded_data is not None:
        raise IdentificationError("--loaded-data needs --added-mass-kg M")
    if modal is not None:
        out.update(modal.to_dict())
    if args.out:
        path = Path(args.out)
        output_dir(str(path.parent) if str(path.parent) else ".")
        write_atomic(path, case_fragment(args.valve, ident, modal, source=args.data))
    if args.json:
        print_json(out)
    else:
        sys.stdout.write(_identify_text(out))
    return 0


def case_fragment(valve: str, ident, modal, *, source: str) -> str:
    """TOML lines to paste into a case: the damping ratio, and the rig-identified values."""
    lines = [f"# identified by `reedsim rig identify` from {source}",
             f"# natural frequency {ident.natural_frequency_hz:.6g} +- "
             f"{ident.natural_frequency_uncertainty_hz:.2g} Hz, damping ratio "
             f"{ident.damping_ratio:.6g} +- {ident.damping_ratio_uncertainty:.2g} "
             f"({ident.kind}, {ident.samples} samples, {ident.cycles:.1f} cycles)",
             f"[{VALVE_CHOICES[valve]}]"]
    if modal is not None:  # the bridge to the compressor model: the cycle uses these values
        lines += ['structure = "identified"',
                  f"identified_natural_frequency_hz = {ident.natural_frequency_hz:.8g}",
                  f"identified_modal_mass_kg = {modal.modal_mass_kg:.8g}"]
    if ident.damping_ratio >= 0:
        lines.append(f"damping_ratio = {ident.damping_ratio:.6g}")
    else:
        logger.warning("negative damping ratio %.4g: a self-excited trace", ident.damping_ratio)
        lines.append(f"# damping_ratio = {ident.damping_ratio:.6g}: negative, the trace grows "
                     "(gas coupling, a self-excited rig); not a structural damping ratio")
    lines += [
             "", "[rig]", f'valve = "{valve}"',
             f"identified_natural_frequency_hz = {ident.natural_frequency_hz:.8g}"]
    if modal is not None:
        lines += [f"identified_modal_mass_kg = {modal.modal_mass_kg:.8g}",
                  f"# modal mass +- {modal.modal_mass_uncertainty_kg:.2g} kg, modal stiffness "
                  f"{modal.modal_stiffness_n_per_m:.6g} +- "
                  f"{modal.modal_stiffness_uncertainty_n_per_m:.2g} N/m ({modal.method})"]
    return "\n".join(lines) + "\n"


def _identify_text(o: dict) -> str:
    lines = [f"{o['data']}: {o['kind']} fit over {o['window_s'][0]:.6g}-{o['window_s'][1]:.6g} s"
             f" ({o['samples']} samples, {o['cycles']:.1f} cycles)",
             f"  natural frequency  {o['natural_frequency_hz']:.4f} +- "
             f"{o['natural_frequency_uncertainty_hz']:.2g} Hz",
             f"  damping ratio      {o['damping_ratio']:.5f} +- "
             f"{o['damping_ratio_uncertainty']:.2g}"]
    if "modal_mass_kg" in o:
        lines += [f"  modal mass         {o['modal_mass_kg'] * 1e6:.4f} +- "
                  f"{o['modal_mass_uncertainty_kg'] * 1e6:.2g} mg ({o['method']})",
                  f"  modal stiffness    {o['modal_stiffness_n_per_m']:.5g} +- "
                  f"{o['modal_stiffness_uncertainty_n_per_m']:.2g} N/m"]
    return "\n".join(lines) + "\n"
