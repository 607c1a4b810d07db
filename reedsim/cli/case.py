"""``reedsim case show | check FILE``: print the default case; validate a case file.

``check`` loads the case (every key, type and cross-key rule), runs every check a stage makes
before it computes (:mod:`reedsim.pipeline.preflight`: mesh sizes and order, material, flow
lifts, valve models, the rating point) and prints the plausibility warnings
(:mod:`reedsim.case.plausibility`) on stderr; it exits 0 for a case every stage accepts.
"""

from __future__ import annotations

import sys

from reedsim.case import default_case_text, load

NAME = "case"
HELP = "print the default case (with comments) or validate a case file"


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    sub.add_parser("show", help="print the embedded default case, with comments")
    check = sub.add_parser("check", help="validate a case file; exit 2 with a message if invalid")
    check.add_argument("file", help="case file (TOML)")


def run(args) -> int:
    if args.action == "show":
        sys.stdout.write(default_case_text())
        return 0
    from reedsim.case.plausibility import plausibility_warnings
    from reedsim.pipeline.preflight import preflight

    case = load(args.file)
    preflight(case)  # every check the stages make before they compute
    for message in plausibility_warnings(case):
        sys.stderr.write(f"reedsim case check: warning: {message}\n")
    sys.stdout.write(f"{args.file}: valid case (hash {case.hash()[:12]})\n")
    return 0
