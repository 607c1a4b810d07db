"""Helpers shared by the subcommands: case argument, output folder, JSON printing."""

from __future__ import annotations

import json
import logging
import sys
import tempfile
from pathlib import Path

from reedcore.atomic import write_text
from reedcore.jsontools import jsonable
from reedsim.case import Case, CaseError, load

logger = logging.getLogger("reedsim.case")

VALVE_CHOICES = {"suction": "suction_valve", "discharge": "discharge_valve"}


def add_case_argument(parser) -> None:
    parser.add_argument("case", nargs="?", default=None,
                        help="case file (TOML); default: the embedded default case")


def load_case(args) -> Case:
    """The case of ``args.case`` (the default case if absent); its plausibility warnings
    (:mod:`reedsim.case.plausibility`) are logged."""
    case = load(args.case)
    warn_implausible(case)
    return case


def warn_implausible(case: Case) -> list[str]:
    from reedsim.case.plausibility import plausibility_warnings

    messages = plausibility_warnings(case)
    for message in messages:
        logger.warning("%s: %s", case.source, message)
    return messages


def print_json(obj) -> None:
    sys.stdout.write(json.dumps(jsonable(obj), indent=2) + "\n")


def print_report(report: dict, text, *, as_json: bool) -> None:
    """Per-valve reports: one JSON object, or each valve's text and the files it wrote."""
    if as_json:
        print_json(report)
        return
    for name, entry in report.items():
        sys.stdout.write(text(name, entry))
        for f in entry.get("files", []):
            sys.stdout.write(f"  wrote {f}\n")


def output_dir(path: str | None) -> Path | None:
    """Create (or check) an output folder; an unwritable one is a clear error."""
    if path is None:
        return None
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=out, prefix=".write-test-", delete=True)
        probe.close()
    except OSError as exc:
        raise CaseError(f"{out}: output folder is not writable ({exc.strerror})") from None
    return out


def write_atomic(path: Path, text: str) -> None:
    """Write a text file via a temporary file and a rename: never half-written. A folder in
    the way or an unwritable place is a clear error naming the path."""
    path = Path(path)
    if path.is_dir():
        raise CaseError(f"{path}: is a folder; expected a file name (e.g. "
                        f"{path / 'fragment.toml'})")
    try:
        write_text(path, text)
    except OSError as exc:
        raise CaseError(f"{path}: cannot write the file ({exc.strerror or exc})") from None


def save_figure(fig, path: Path) -> None:
    """Write a matplotlib figure as PNG, atomically."""
    from reedcore.atomic import atomic_path

    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
