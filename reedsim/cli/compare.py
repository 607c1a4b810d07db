"""``reedsim compare [CASE.toml] LIFT.csv [MORE.csv ...] [--json] [--out DIR]``: measured lifts
against the model.

Each CSV holds one revolution (or more) of ``crank_angle_*`` with ``suction_lift_*`` and/or
``discharge_lift_*`` (or ``lift_*`` with ``# valve = suction`` in the header), or a strain
gauge signal ``suction_strain_*`` / ``strain_*``, converted to lift by the strain per unit
port lift at the gauge (``# gauge_position_m = [x, y]`` in the reed frame, or
``--gauge-position-m``): the plate FEM's when the valve's structure is 'plate' (or
``--strain-model fem``), else cantilever beam theory. Header lines ``# section.key = value``
set the operating point of that file. The model is the cycle at the case's operating point.

Reported per file and valve: RMS lift error relative to the measured peak lift (the
reference method claims 15 %), opening and closing angle differences, flutter-count
difference (all measured minus model). ``--out`` writes ``compare_table.csv``,
``compare_report.md`` and one overlay plot per file and valve.
"""

from __future__ import annotations

import io
import logging
import sys
from pathlib import Path

import numpy as np

from reedsim.case import CaseError, load
from reedsim.case.settings import valve_settings
from reedsim.cli._common import (
    VALVE_CHOICES,
    output_dir,
    print_json,
    save_figure,
    write_atomic,
)
from reedsim.measured import DataFileError, MeasuredData, beam_strain_per_lift, compare_lift

NAME = "compare"
HELP = "compare measured valve lifts (or strain-gauge signals) with the model's"

logger = logging.getLogger(__name__)

FILE_KEYS = ("valve", "gauge_position_m", "gauge_angle_deg", "gauge_surface", "label")
TABLE_COLUMNS = (
    "file", "valve", "source", "rms_lift_error_fraction", "measured_peak_lift_m",
    "model_peak_lift_m", "open_angle_difference_deg", "close_angle_difference_deg",
    "measured_flutter_oscillations", "model_flutter_oscillations", "flutter_difference")


def add_arguments(parser) -> None:
    parser.add_argument("paths", nargs="+", metavar="[CASE.toml] LIFT.csv",
                        help="optional case file (.toml), then one or more measured CSV files")
    parser.add_argument("--valve", choices=sorted(VALVE_CHOICES), default=None,
                        help="valve of a plain lift_* or strain_* column")
    parser.add_argument("--gauge-position-m", type=float, nargs=2, default=None,
                        metavar=("X", "Y"), help="strain gauge position in the reed frame")
    parser.add_argument("--gauge-angle-deg", type=float, default=None,
                        help="gauge direction from the reed axis (default 0)")
    parser.add_argument("--strain-model", choices=("auto", "beam", "fem"), default="auto",
                        help="strain per lift: 'fem' (plate FEM), 'beam', or 'auto' (the "
                             "valve's structure)")
    parser.add_argument("--json", action="store_true", help="print the table as JSON")
    parser.add_argument("--out", metavar="DIR", help="write table, report and overlay plots")


def _split_paths(paths):
    cases = [p for p in paths if p.lower().endswith(".toml")]
    files = [p for p in paths if not p.lower().endswith(".toml")]
    if len(cases) > 1:
        raise CaseError(f"compare: at most one case file, got {', '.join(cases)}")
    if not files:
        raise DataFileError("compare: expected at least one measured CSV file")
    return (cases[0] if cases else None), files


def _file_case(case, data: MeasuredData):
    changes = {k: v for k, v in data.metadata.items() if "." in k and k not in FILE_KEYS}
    if not changes:
        return case
    try:
        return case.replace(changes)
    except CaseError as exc:
        raise DataFileError(f"{data.path}: header sets the case: {exc}") from None


def _model(case, cache: dict):
    """The cycle at the case's operating point, with the case's own valve models (as
    ``reedsim cycle``: plate FEM and computed flow tables through the cached stages)."""
    key = case.hash()
    if key not in cache:
        from reedsim.pipeline import Context, build, case_valves
        from reedsim.pipeline.cache import StageCache
        from rom.cycle import simulate

        valves = case_valves(case, ctx=Context(cache=StageCache()))
        cache[key] = simulate(build.cycle_inputs(case, **valves))
    return cache[key]


def _structural(case, valve):
    from reedsim.pipeline import plate_models

    return plate_models(case, (valve,))[valve]


def strain_per_lift(case, valve: str, data: MeasuredData, args) -> tuple[float, str]:
    """Surface strain per metre of port lift at the gauge, and the method used."""
    pos = data.metadata.get("gauge_position_m", args.gauge_position_m)
    if pos is None:
        raise DataFileError(f"{data.path}: a strain column needs the gauge position: header "
                            "'# gauge_position_m = [x, y]' (reed frame) or --gauge-position-m")
    if not isinstance(pos, list | tuple) or len(pos) != 2 or not all(
            isinstance(v, float | int) for v in pos):
        raise DataFileError(f"{data.path}: gauge_position_m: expected [x, y] in metres")
    angle = float(data.metadata.get("gauge_angle_deg", args.gauge_angle_deg or 0.0))
    surface = str(data.metadata.get("gauge_surface", "seat"))
    vs = valve_settings(case, valve)
    method = args.strain_model
    if method == "auto":
        method = "fem" if vs.needs_plate else "beam"
    if method == "fem":
        model = _structural(case, valve)
        _, per_lift, _ = model.surface_strain((float(pos[0]), float(pos[1])),
                                              np.radians(angle), surface=surface)
        return float(per_lift), "fem"
    if abs(angle) > 1e-9 or surface != "seat":
        raise DataFileError(f"{data.path}: the beam conversion takes a gauge along the reed "
                            "axis on the seat face; use --strain-model fem")
    return beam_strain_per_lift(gauge_from_clamp_m=float(pos[0]),
                                port_center_m=vs.port_center_from_clamp_m,
                                thickness_m=vs.reed_thickness_m), "beam"


def measured_lifts(case, data: MeasuredData, args) -> dict:
    """{valve: (lift_m, source)} from lift or strain columns."""
    default_valve = data.metadata.get("valve", args.valve)
    if default_valve is not None and default_valve not in VALVE_CHOICES:
        raise DataFileError(f"{data.path}: valve: expected 'suction' or 'discharge', got "
                            f"{default_valve!r}")
    out = {}
    for valve in VALVE_CHOICES:
        for kind in ("lift_m", "strain_1"):
            name = f"{valve}_{kind}"
            generic = kind if default_valve == valve else None
            col = name if data.has(name) else generic if generic and data.has(generic) else None
            if col is None or valve in out:
                continue
            if kind == "lift_m":
                out[valve] = (data[col], "lift")
            else:
                per, method = strain_per_lift(case, valve, data, args)
                out[valve] = (data[col] / per, f"strain ({method}, {per:.5g} per m lift)")
    if not out:
        hint = "" if default_valve else " (a plain lift_*/strain_* column needs '# valve = ...')"
        raise DataFileError(f"{data.path}: no lift or strain column: expected suction_lift_*, "
                            f"discharge_lift_*, suction_strain_* or discharge_strain_*{hint}")
    return out


def compare_files(case, files, args) -> tuple[list[dict], list]:
    from reedsim.measured import read_measured

    rows, overlays, cache = [], [], {}
    for path in files:
        data = read_measured(path)
        data.require("crank_angle_deg")
        data.check_increasing("crank_angle_deg")
        th = data["crank_angle_deg"]
        fcase = _file_case(case, data)
        lifts = measured_lifts(fcase, data, args)
        if th.size < 16 or th[-1] - th[0] < 180.0:
            raise DataFileError(f"{path}: {th.size} rows over {th[-1] - th[0]:.1f} deg: expected "
                                "at least 16 rows covering one revolution")
        result = _model(fcase, cache)
        for valve, (lift, source) in lifts.items():
            model_lift = getattr(result, f"{valve}_lift_m")
            row = {"file": str(path), "valve": valve, "source": source,
                   "label": data.metadata.get("label"), "case_hash": fcase.hash(),
                   **compare_lift(result.theta_deg, model_lift, th, lift)}
            rows.append(row)
            overlays.append((row, th, lift, result.theta_deg, model_lift))
    return rows, overlays


def table_csv(rows) -> str:
    buf = io.StringIO()
    buf.write(",".join(TABLE_COLUMNS) + "\n")
    for r in rows:
        buf.write(",".join("" if r.get(c) is None else str(r[c]) for c in TABLE_COLUMNS) + "\n")
    return buf.getvalue()


def _fmt(v, scale=1.0, spec=".1f"):
    return "-" if v is None else format(v * scale, spec)


def table_text(rows) -> str:
    head = (f"{'file':<28} {'valve':<9} {'RMS/peak':>8} {'peak meas':>9} {'peak model':>10} "
            f"{'d open':>7} {'d close':>7} {'flutter m/s':>11}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{Path(r['file']).name[:28]:<28} {r['valve']:<9} "
            f"{_fmt(r['rms_lift_error_fraction'], 100):>7}% "
            f"{_fmt(r['measured_peak_lift_m'], 1e3, '.3f'):>8}mm "
            f"{_fmt(r['model_peak_lift_m'], 1e3, '.3f'):>8}mm "
            f"{_fmt(r['open_angle_difference_deg']):>7} {_fmt(r['close_angle_difference_deg']):>7} "
            f"{r['measured_flutter_oscillations']:>5}/{r['model_flutter_oscillations']:<5}")
    lines.append("RMS/peak: RMS lift error over the measured peak (reference claim 15 %); "
                 "d open, d close: measured minus model [deg]")
    return "\n".join(lines) + "\n"


def plot_overlay(row, th, lift, th_model, lift_model, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(np.mod(th_model, 360.0), lift_model * 1e3, color="tab:blue", lw=1.2, label="model")
    order = np.argsort(np.mod(th, 360.0))
    ax.plot(np.mod(th, 360.0)[order], lift[order] * 1e3, color="k", lw=0.9, ls="--",
            label=f"measured ({row['source']})")
    ax.set_xlim(0, 360)
    ax.set_xlabel("crank angle [deg]")
    ax.set_ylabel(f"{row['valve']} lift [mm]")
    frac = row["rms_lift_error_fraction"]
    ax.set_title(f"{Path(row['file']).name}: RMS error {_fmt(frac, 100)} % of peak")
    ax.legend(loc="upper right")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def run(args) -> int:
    case_path, files = _split_paths(args.paths)
    case = load(case_path)
    out = output_dir(args.out)
    rows, overlays = compare_files(case, files, args)
    if out is not None:
        write_atomic(out / "compare_table.csv", table_csv(rows))
        report = ["# Measured against model lifts", "", f"Case: `{case.source}`", "",
                  "```", table_text(rows).rstrip(), "```", ""]
        for k, (row, th, lift, thm, xm) in enumerate(overlays):
            name = f"compare_{k + 1:02d}_{Path(row['file']).stem}_{row['valve']}.png"
            plot_overlay(row, th, lift, thm, xm, out / name)
            report += [f"## {Path(row['file']).name}, {row['valve']}", "", f"![overlay]({name})",
                       ""]
        write_atomic(out / "compare_report.md", "\n".join(report))
    if args.json:
        print_json({"case": case.source, "rows": rows})
    else:
        sys.stdout.write(table_text(rows))
    return 0
