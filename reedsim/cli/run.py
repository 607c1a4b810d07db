"""``reedsim run [CASE] [--out DIR] [--quiet] [--log FILE] [--no-cache] [--cache DIR]
[--no-figures] [--overwrite]``: the whole chain, CAD (or parameters) to EER, with a report.

Parses, loads the case and calls :func:`reedsim.report.run`; shows one progress bar per
stage with its elapsed time on stderr, then a short summary on stdout.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

from reedsim.cli._common import add_case_argument, load_case
from reedsim.cli._progress import StageProgress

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
    parser.add_argument("--renderer", choices=("matplotlib", "pyvista"), default="matplotlib",
                        help="how the mode figures are drawn: matplotlib (default) or an "
                             "offscreen pyvista/VTK scene (smooth-shaded; about 1.5 s and "
                             "190 MB more)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the output folder even if it holds files reedsim did "
                             "not write (they are deleted)")


def _open_log(path: str | None):
    if path is None:
        return None
    from reedsim.report.publish import OutputError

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
    from reedsim import pipeline, report
    from reedsim.pipeline.cache import StageCache
    from reedsim.pipeline.status import EXIT_NOT_PUMPING, cycle_status, not_pumping_message

    handler = _open_log(args.log)
    try:
        from reedsim.pipeline import precompile

        precompile.start()   # the kernels compile while the case loads and the stages run
        case = load_case(args)
        cache = None if args.no_cache else StageCache(Path(args.cache) if args.cache else None)
        progress = pipeline.NullProgress() if args.quiet else StageProgress()
        t0 = time.perf_counter()
        result = report.run(case, args.out, cache=cache, progress=progress,
                            figures=not args.no_figures, overwrite=args.overwrite,
                            renderer=args.renderer)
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
    status = cycle_status(result.primary.summary())
    if not status.ok:
        sys.stderr.write(not_pumping_message(NAME, status))
        return EXIT_NOT_PUMPING
    return 0
