"""``reedsim optimize [CASE] --vary KEY=LOW:HIGH [...] --objective eer [--constraint Q<=V]``.

Bounded, derivative-free, constrained optimisation (a pattern search with rotated poll
directions and a feasibility-first filter; docs/studies.md). Reports the optimum, the change
against the baseline and the history; with ``--out`` every evaluated point is stored as it
finishes (a rerun replays them), with ``history.csv``/``.json``, ``optimum.json`` and
``optimize.html``.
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

NAME = "optimize"
HELP = "bounded derivative-free optimisation of the valves (EER, with stress/impact limits)"


def add_arguments(parser) -> None:
    add_case_argument(parser)
    parser.add_argument("--vary", action="append", default=[], metavar="KEY=LOW:HIGH",
                        help="a design variable and its bounds (repeat)")
    parser.add_argument("--objective", default="eer",
                        help="table column to optimise (default: eer = eer_btu_per_wh)")
    parser.add_argument("--minimize", action="store_true",
                        help="minimise the objective (default: maximise)")
    parser.add_argument("--constraint", action="append", default=[], metavar="Q<=VALUE",
                        help="e.g. max_stress_pa<=5e8, seat_impact_velocity_m_s<=3 (repeat)")
    parser.add_argument("--max-evaluations", type=int, default=60, metavar="N")
    parser.add_argument("--tolerance", type=float, default=1e-3,
                        help="stop when the poll step (fraction of each range) is below this")
    parser.add_argument("--initial-step", type=float, default=0.25,
                        help="first poll step as a fraction of each range")
    parser.add_argument("--initial-samples", type=int, default=0, metavar="N",
                        help="Latin-hypercube points evaluated with the baseline first")
    parser.add_argument("--seed", type=int, default=0, help="seed of the poll rotations")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="study folder (resumable points, history, report)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    add_execution_arguments(parser)


def run(args) -> int:
    from reedsim.studies.evaluate import quantity
    from reedsim.studies.optimize import optimize, parse_constraint
    from reedsim.studies.outputs import summary_text, write_optimization
    from reedsim.studies.parameters import StudyError, check_against_case, parse_bounds
    from reedsim.studies.study import Study

    if not args.vary:
        raise StudyError("give at least one --vary KEY=LOW:HIGH")
    if args.max_evaluations < 1:
        raise StudyError("--max-evaluations: expected an integer >= 1")
    params = [parse_bounds(v) for v in args.vary]
    objective = quantity(args.objective, flag="--objective")
    constraints = tuple(parse_constraint(c) for c in args.constraint)
    case = load_case(args)
    check_against_case(case, params)
    out = output_dir(args.out)
    progress = None if args.no_progress else PointProgress("evaluations of this iteration")
    study = Study(case, out, executor=executor_from_args(args), progress=progress,
                  cache=cache_from_args(args), retry_failed=args.retry_failed)
    with study.executor:
        result = optimize(study, params, objective, maximize=not args.minimize,
                          constraints=constraints, max_evaluations=args.max_evaluations,
                          initial_step=args.initial_step, tolerance=args.tolerance,
                          initial_samples=args.initial_samples, seed=args.seed)
    if out is not None:
        for f in write_optimization(out, result, plots=not args.no_plots):
            sys.stderr.write(f"wrote {f}\n")
    if args.json:
        print_json(result.summary())
    else:
        sys.stdout.write(summary_text(result))
    return 0
