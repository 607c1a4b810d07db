"""``reedsim map [CASE] (--points MAP.csv | --grid "te=..;tc=..[;rpm=..]") [--json] [--out DIR]``.

Capacity, power, COP, EER, mass flow, volumetric efficiency, discharge temperature and valve
figures at every operating point, run in parallel like ``reedsim sweep`` (local worker processes,
``--workers``, ``--scheduler``). ``--points`` reads a measured-map CSV (docs/calibration.md):
measured values are shown beside the predictions with their error. ``--grid`` takes
evaporating (``te``) and condensing (``tc``) temperatures in C and speeds (``rpm``), each
``START:STOP:N``, ``V1,V2,...`` or one value, e.g.
``--grid "te=-35:0:8;tc=35,45,55;rpm=1000,2000"``.
``--out DIR`` writes ``map.csv``, ``map.json`` and ``map.png``.
"""

from __future__ import annotations

import sys

from reedsim.cli._common import add_case_argument, load_case, output_dir, print_json
from reedsim.cli._progress import PointProgress
from reedsim.cli._study_args import (
    add_execution_arguments,
    cache_from_args,
    executor_from_args,
)

NAME = "map"
HELP = "performance map: capacity, power, COP over evaporating/condensing temperature, speed"

_GRID_KEYS = {"te": "evaporating", "tc": "condensing", "rpm": "speed"}


def add_arguments(parser) -> None:
    add_case_argument(parser)
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--points", metavar="MAP.csv", help="operating points (and measured "
                     "values) from a measured-map CSV")
    src.add_argument("--grid", metavar="SPEC", help='"te=START:STOP:N;tc=V1,V2[;rpm=...]" '
                     "(temperatures in C)")
    parser.add_argument("--convention", choices=("ashrae_lbp", "cecomaf", "custom"),
                        default=None, help="rating convention of the predictions (default: "
                        "the measured file's, else the case's)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="write map.csv, map.json and map.png")
    parser.add_argument("--json", action="store_true", help="print the table as JSON")
    add_execution_arguments(parser)


def parse_grid(text: str):
    """``te=..;tc=..[;rpm=..]`` -> (evaporating C, condensing C, rpm or None)."""
    from reedsim.studies.parameters import StudyError, parse_values

    values = {}
    for part in filter(None, (p.strip() for p in text.split(";"))):
        key, _, rng = part.partition("=")
        key = key.strip()
        if key not in _GRID_KEYS:
            raise StudyError(f"--grid {text!r}: unknown key {key!r} (expected te, tc, rpm)")
        values[key] = list(parse_values(rng, f"--grid {text!r}, {key}"))
    if "te" not in values or "tc" not in values:
        raise StudyError(f"--grid {text!r}: give te=... and tc=... (temperatures in C)")
    return values["te"], values["tc"], values.get("rpm")


def run(args) -> int:
    from reedsim.studies import maps
    from reedsim.studies.study import Study

    case = load_case(args)
    convention = args.convention
    notes = []
    if args.points is not None:
        measured = maps.read_map(args.points)
        points = list(measured.points)
        convention = convention or measured.convention
        from reedsim.case.settings import cycle_settings

        cs = cycle_settings(case)
        note = maps.check_displacement(3.141592653589793 / 4 * cs.bore_m**2 * cs.stroke_m,
                                       measured)
        if note:
            notes.append(note)
    else:
        points = maps.grid(*parse_grid(args.grid))
    case = maps.with_convention(case, convention)
    out = output_dir(args.out)
    progress = None if args.no_progress else PointProgress("points")
    study = Study(case, None, executor=executor_from_args(args), progress=progress,
                  cache=cache_from_args(args), retry_failed=args.retry_failed)
    with study.executor:
        table = maps.run_map(study, points)
    if out is not None:
        for f in maps.write_map(out, table, plots=not args.no_plots):
            sys.stderr.write(f"wrote {f}\n")
    if args.json:
        print_json({"rows": table.rows(), "notes": notes,
                    "errors": {q: table.errors(q) for q in ("cooling_capacity_w",
                                                            "electrical_power_w")}})
    else:
        sys.stdout.write(_text(table, notes))
    return 0


def _text(table, notes) -> str:
    lines = [f"{len(table.outcomes)} points, {table.failed} failed", *notes]
    head = (f"{'te C':>6} {'tc C':>6} {'rpm':>6} {'Q W':>8} {'P W':>7} {'COP':>6} "
            f"{'vol eff':>7} {'T_d K':>6}")
    has_meas = any(p.measured for p in table.points)
    if has_meas:
        head += f" {'Q meas':>7} {'dQ %':>6} {'P meas':>7} {'dP %':>6}"
    lines.append(head)
    for r in table.rows():
        if r["status"] != "ok":
            lines.append(f"{r['evaporating_temperature_c']:6g} {r['condensing_temperature_c']:6g}"
                         f" failed: {r['error']}")
            continue
        rpm = "" if r["speed_rpm"] is None else f"{r['speed_rpm']:.0f}"
        s = (f"{r['evaporating_temperature_c']:6g} {r['condensing_temperature_c']:6g} {rpm:>6} "
             f"{r['cooling_capacity_w']:8.2f} {r['electrical_power_w']:7.2f} {r['cop']:6.3f} "
             f"{r['volumetric_efficiency']:7.3f} {r['discharge_temperature_k']:6.1f}")
        if has_meas and r.get("measured_cooling_capacity_w") is not None:
            s += (f" {r['measured_cooling_capacity_w']:7.1f} "
                  f"{r['cooling_capacity_w_error_percent']:6.1f}"
                  f" {r.get('measured_electrical_power_w') or 0:7.1f} "
                  f"{r.get('electrical_power_w_error_percent') or 0:6.1f}")
        lines.append(s)
    for q in ("cooling_capacity_w", "electrical_power_w"):
        e = table.errors(q)
        if e["points"]:
            lines.append(f"{q}: mean |error| {e['mean_abs_percent']:.2f} %, max "
                         f"{e['max_abs_percent']:.2f} % over {e['points']} points")
    return "\n".join(lines) + "\n"
