"""Pieces shared by ``reedsim sweep`` and ``reedsim optimize``: execution flags, progress."""

from __future__ import annotations


def add_execution_arguments(parser) -> None:
    g = parser.add_argument_group("execution")
    g.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: one per core); 1 runs everything "
                        "in this process")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on an existing dask cluster, e.g. tcp://host:8786")
    g.add_argument("--retry-failed", action="store_true",
                   help="recompute points stored as failed (default: keep their error)")
    g.add_argument("--cache", metavar="DIR", default=None,
                   help="stage cache folder of the FEM and flow stages (cases with structure "
                        "= 'plate' or a computed flow backend), shared by all workers; "
                        "default: $REEDSIM_CACHE_DIR/stages or ~/.cache/reedsim/stages")
    g.add_argument("--no-cache", action="store_true",
                   help="recompute the FEM and flow stages of every point, store nothing")
    g.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    g.add_argument("--no-plots", action="store_true", help="skip the figures")


def check_execution_arguments(args) -> None:
    from reedsim.studies.parameters import StudyError

    if args.workers is not None and args.workers < 1:
        raise StudyError(f"--workers {args.workers}: expected an integer >= 1")
    if args.workers is not None and args.scheduler is not None:
        raise StudyError("--workers and --scheduler exclude each other")
    if args.cache is not None and args.no_cache:
        raise StudyError("--cache and --no-cache exclude each other")


def cache_from_args(args):
    """The :class:`~reedsim.studies.evaluate.CacheSpec` of ``--cache DIR``/``--no-cache``.

    The folder is made absolute here (workers may run elsewhere); on a remote cluster it
    must be a path every worker can reach."""
    from pathlib import Path

    from reedsim.studies.evaluate import CacheSpec

    if args.no_cache:
        return CacheSpec(enabled=False)
    return CacheSpec(None if args.cache is None else str(Path(args.cache).absolute()))


def executor_from_args(args):
    from reedsim.studies.execute import make_executor

    check_execution_arguments(args)
    return make_executor(workers=args.workers, scheduler=args.scheduler)
