"""``reedsim sweep [CASE] --vary KEY=START:STOP:N [...] [--out DIR]``: a grid of designs.

Keys are numeric case keys (``suction_valve.reed.thickness_m``) or valve ratios to the
baseline (``suction_valve.stiffness_ratio``, ``suction_valve.mass_ratio``). A case with
structure = "plate" or a computed flow backend runs its FEM and flow stages through the
stage cache (``--cache DIR``, ``--no-cache``), shared by all workers. Every point is
written to ``DIR/points/`` as it finishes, so rerunning the same command resumes; the table
(``sweep.csv``, ``sweep.json``), figures and ``sweep.html`` follow at the end.
``--study FILE`` compares the named designs of a study file instead (see docs/studies.md).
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

NAME = "sweep"
HELP = "parameter sweep over case keys and valve stiffness/mass ratios, run in parallel"


def add_arguments(parser) -> None:
    add_case_argument(parser)
    parser.add_argument("--vary", action="append", default=[], metavar="KEY=START:STOP:N",
                        help="a swept key: N evenly spaced values from START to STOP, or "
                             "KEY=V1,V2,... or KEY=V (repeat for a grid)")
    parser.add_argument("--study", metavar="FILE", default=None,
                        help="compare the designs of a study file (no CASE or --vary)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="study folder: per-point results (resumable), table, figures, "
                             "HTML report")
    parser.add_argument("--json", action="store_true", help="print the table as JSON")
    add_execution_arguments(parser)


def run(args) -> int:
    from reedsim.studies.parameters import StudyError, check_against_case, parse_sweep

    if args.study is not None:
        if args.vary or args.case:
            raise StudyError("--study takes its case and designs from the study file; "
                             "give no CASE or --vary")
        return _run_study(args)
    if not args.vary:
        raise StudyError("give at least one --vary KEY=START:STOP:N")
    params = [parse_sweep(v) for v in args.vary]
    case = load_case(args)
    check_against_case(case, params)
    out = output_dir(args.out)
    table = _sweep(args, case, params, out)
    if args.json:
        print_json(table.rows())
    else:
        sys.stdout.write(_text(table))
    return 0


def _study(args, case, out, label="points"):
    from reedsim.studies.study import Study

    progress = None if args.no_progress else PointProgress(label)
    return Study(case, out, executor=executor_from_args(args), progress=progress,
                 cache=cache_from_args(args), retry_failed=args.retry_failed)


def _sweep(args, case, params, out):
    from reedsim.studies.outputs import write_sweep
    from reedsim.studies.sweep import run_sweep

    study = _study(args, case, out)
    with study.executor:
        table = run_sweep(study, params)
    if out is not None:
        for f in write_sweep(out, table, plots=not args.no_plots):
            sys.stderr.write(f"wrote {f}\n")
    return table


def _text(table) -> str:
    rows = [r for r in table.rows() if r["status"] == "ok"]
    lines = [f"{len(table.outcomes)} points, {table.failed} failed"]
    if rows:
        best = max(rows, key=lambda r: r["eer_btu_per_wh"])
        lines.append("best EER {:.4f} Btu/(W h) at {}".format(
            best["eer_btu_per_wh"], ", ".join(f"{k} = {best[k]:g}" for k in table.keys)))
    for r in table.rows():
        if r["status"] != "ok":
            lines.append(f"point {r['index']} failed: {r['error']}")
    return "\n".join(lines) + "\n"


def _run_study(args) -> int:
    from reedsim.studies import report as rp
    from reedsim.studies.designs import load_study, run_designs

    sf = load_study(args.study)
    out = output_dir(args.out)
    study = _study(args, sf.case, out, "designs")
    with study.executor:
        cmp = run_designs(study, sf)
    if out is not None:
        rows = cmp.rows()
        cols = ["design", "status", "eer_btu_per_wh", "eer_btu_per_wh_change_percent",
                "mass_flow_kg_s", "mass_flow_kg_s_change_percent", "shaft_power_w",
                "suction_close_angle_deg", "suction_backflow_kg",
                "suction_flutter_oscillations", "discharge_close_angle_deg",
                "discharge_backflow_kg", "max_stress_pa", "min_fatigue_margin", "error"]
        files = rp.write_table(out, "designs", rows, cols)
        traces = {n: o.traces for n, o in zip(cmp.names, cmp.outcomes, strict=True)
                  if o.traces}
        figs = {} if args.no_plots or not traces else {"lifts.png": rp.lift_figure(traces)}
        files += rp.write_figures(out, figs)
        rp.write_json_atomic(out / "mechanism.json", cmp.mechanism(), indent=2)
        page = rp.html_page(sf.title, [("Comparison", cmp.text())], figs, rows, cols)
        files += [out / "mechanism.json", rp.write_html(out / "designs.html", page)]
        for f in files:
            sys.stderr.write(f"wrote {f}\n")
    if args.json:
        print_json({"designs": cmp.rows(), "mechanism": cmp.mechanism()})
    else:
        sys.stdout.write(cmp.text())
    return 0
