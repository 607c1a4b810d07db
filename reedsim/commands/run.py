"""``reedsim run [CASE] [--out DIR] [--quiet] [--log FILE] [--no-cache] [--cache DIR]
[--no-figures]``: the whole chain, CAD (or parameters) to EER, with a report.

Parses, loads the case and calls :func:`reedsim.pipeline.run`; shows one progress bar per
stage with its elapsed time on stderr, then a short summary on stdout.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

from reedsim.commands._common import add_case_argument, load_case

NAME = "run"
HELP = ("run the whole pipeline (geometry, mesh, plate modes, flow tables, cycle, entitlement) "
        "and write report.html, results.json, CSVs and meshes")
DEFAULT_OUT = "reedsim-out"


def add_arguments(parser) -> None:
    add_case_argument(parser)
    parser.add_argument("--out", metavar="DIR", default=DEFAULT_OUT,
                        help=f"output folder (default: ./{DEFAULT_OUT}); replaced as a whole")
    parser.add_argument("--quiet", action="store_true", help="no progress bars, no summary")
    parser.add_argument("--log", metavar="FILE", help="also write a detailed log to FILE")
    parser.add_argument("--no-cache", action="store_true",
                        help="recompute every stage and store nothing")
    parser.add_argument("--cache", metavar="DIR",
                        help="stage cache folder (default: $REEDSIM_CACHE_DIR/stages or "
                             "~/.cache/reedsim/stages)")
    parser.add_argument("--no-figures", action="store_true",
                        help="numeric report only (no rendering, no plots)")


class ProgressBar:
    """One bar per stage on ``stream`` with the elapsed time; plain lines when not a TTY."""

    def __init__(self, stream=None, width: int = 24):
        from reedsim.pipeline import STAGES

        self.stream = stream or sys.stderr
        self.width = width
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.stages = STAGES
        self.name, self.total, self.done, self.t0, self.last = "", 1, 0, 0.0, 0.0

    def _line(self, note: str, seconds: float, tail: str = "") -> str:
        i = self.stages.index(self.name) + 1 if self.name in self.stages else 0
        frac = min(self.done / self.total, 1.0) if self.total else 1.0
        bar = "#" * round(frac * self.width)
        return (f"[{i}/{len(self.stages)}] {self.name:<11} [{bar:<{self.width}}] "
                f"{seconds:6.1f} s {tail or note}")

    def stage_started(self, name: str, total: int) -> None:
        self.name, self.total, self.done = name, max(int(total), 1), 0
        self.t0 = self.last = time.perf_counter()
        if self.tty:
            self._write("\r" + self._line("", 0.0))

    def step(self, note: str = "") -> None:
        self.done += 1
        now = time.perf_counter()
        if self.tty and now - self.last > 0.1:
            self.last = now
            self._write("\r\x1b[2K" + self._line(note[:40], now - self.t0))

    def stage_finished(self, record) -> None:
        self.done = self.total
        cache = {"hit": "cached", "partial": "partly cached", "miss": "computed",
                 "off": "computed (no cache)", "n/a": ""}.get(record.cache, record.cache)
        prefix = "\r\x1b[2K" if self.tty else ""
        self._write(prefix + self._line("", record.seconds, cache) + "\n")

    def _write(self, text: str) -> None:
        self.stream.write(text)
        self.stream.flush()


def _open_log(path: str | None):
    if path is None:
        return None
    from reedsim.pipeline import OutputError

    try:
        handler = logging.FileHandler(path, encoding="utf-8")
    except OSError as exc:
        raise OutputError(f"--log {path}: cannot write the log file ({exc.strerror})") from None
    handler.setLevel(logging.DEBUG)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    for h in root.handlers:
        if h.level == logging.NOTSET:
            h.setLevel(root.level)
    root.addHandler(handler)
    root.setLevel(logging.DEBUG)
    return handler


def run(args) -> int:
    from reedsim import pipeline
    from reedsim.cache import StageCache

    handler = _open_log(args.log)
    try:
        case = load_case(args)
        cache = None if args.no_cache else StageCache(Path(args.cache) if args.cache else None)
        progress = pipeline.NullProgress() if args.quiet else ProgressBar()
        t0 = time.perf_counter()
        result = pipeline.run(case, args.out, cache=cache, progress=progress,
                              figures=not args.no_figures)
        if not args.quiet:
            s = result.primary.summary()
            sys.stdout.write(
                f"EER {s['eer_btu_per_wh']:.3f} Btu/(W h), COP {s['cop']:.3f}, capacity "
                f"{s['cooling_capacity_w']:.1f} W, mass flow {s['mass_flow_kg_s'] * 3600:.3f} "
                f"kg/h ({pipeline.PRIMARY_ROUTE} route; {time.perf_counter() - t0:.1f} s)\n"
                f"wrote {Path(args.out) / 'report.html'} and results.json\n")
    finally:
        if handler is not None:
            logging.getLogger().removeHandler(handler)
            handler.close()
    return 0
