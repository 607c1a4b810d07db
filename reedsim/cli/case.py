"""``reedsim case show | check FILE``: print the default case; validate a case file."""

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
    case = load(args.file)
    sys.stdout.write(f"{args.file}: valid case (hash {case.hash()[:12]})\n")
    return 0
