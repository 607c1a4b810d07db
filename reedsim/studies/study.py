"""A study: a base case, a results folder and an executor; evaluates lists of points.

:meth:`Study.evaluate` is the one way points get computed, for sweeps, the optimiser and
the design comparisons alike: finished points are read back from the store (so an
interrupted study resumes), the rest go to the executor as warm-start chains, and every
finished point goes to the store as it arrives (written to the folder in batches, and
before :meth:`Study.evaluate` returns or raises: :mod:`reedsim.studies.store`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from pathlib import Path

from reedsim.case import Case
from reedsim.studies import evaluate as ev
from reedsim.studies.execute import SerialExecutor
from reedsim.studies.store import ResultStore, point_key

logger = logging.getLogger(__name__)


class Study:
    """Evaluate design points of ``case`` (see module docstring).

    ``out``: the study folder (None keeps results in memory only); ``executor``: a
    :class:`~reedsim.studies.execute.SerialExecutor` (default) or ``DaskExecutor``;
    ``route``/``evaluator``: names in :data:`evaluate.ROUTES` / :data:`evaluate.EVALUATORS`
    (route ``None``: :func:`evaluate.route_for` the case, i.e. ``"pipeline"`` when a valve
    asks for the plate FEM or a computed flow table, else ``"direct"``); ``cache``: the
    stage cache of the pipeline route (:class:`evaluate.CacheSpec`; default: the workers'
    per-user cache); ``progress(done, total)``: called as points finish; ``retry_failed``:
    recompute points stored as failed.
    """

    def __init__(self, case: Case, out: str | Path | None = None, *, executor=None,
                 route: str | None = None, evaluator: str = "cycle",
                 cache: ev.CacheSpec | None = None, retry_failed: bool = False,
                 progress: Callable[[int, int], None] | None = None):
        self.case = case
        self.out = None if out is None else Path(out)
        self.spec = ev.CaseSpec.of(case)
        self.store = ResultStore(self.out)
        self.executor = executor or SerialExecutor()
        self.route = ev.route_for(case) if route is None else route
        self.evaluator = evaluator
        self.cache = cache or ev.CacheSpec()
        self.retry_failed = retry_failed
        self.progress = progress
        self.computed = 0
        self.cached = 0

    def task(self, point: dict, index: int, *, traces: bool = False) -> ev.PointTask:
        key = point_key(self.spec.text, self.route, self.evaluator, point)
        return ev.PointTask(key, index, dict(point), self.spec, self.route, self.evaluator,
                            traces, self.cache)

    def _stored(self, task: ev.PointTask) -> ev.Outcome | None:
        rec = self.store.get(task.key)
        if rec is None or (rec["status"] != "ok" and self.retry_failed):
            return None
        if task.traces and rec["status"] == "ok" and not rec.get("traces"):
            return None
        return ev.outcome_from_record(rec, index=task.index)

    def _reference_start(self, task: ev.PointTask, results: dict, on_done):
        """The warm start of an unchained run: the reference point's converged state, cold
        started (read from its stored record when there is one; a failed reference leaves
        every point a cold start)."""
        done = results.get(task.index)
        if done is not None and (done.warm is not None or done.status != "ok"):
            return done.warm
        got: list[ev.Outcome] = []
        self.executor.run([[task]], got.append, start=None, chained=False)
        ref = got[0]
        if task.index not in results:
            on_done(ref)
        return ref.warm if ref.status == "ok" else None

    def evaluate(self, points: Sequence[dict], *, chains: Sequence[Sequence[int]] | None = None,
                 start=None, traces: bool = False, reference: int | None = None
                 ) -> list[ev.Outcome]:
        """Outcomes of ``points`` in their order. ``chains``: lists of point indices to run
        in order with warm starts (default: one chain through all points); ``start``: a warm
        start for the first point of every chain, or a list of them (one per chain).

        ``reference``: the index of a reference point, computed first from a cold start;
        every other point then starts from its converged state (not from its chain's
        previous point), so each point's numbers depend on that point and the reference
        alone: identical whatever the executor, its workers or the chains."""
        tasks = [self.task(p, i, traces=traces) for i, p in enumerate(points)]
        results: dict[int, ev.Outcome] = {}
        for t in tasks:
            done = self._stored(t)
            if done is not None:
                results[t.index] = done
        self.cached += len(results)
        chains = [list(range(len(tasks)))] if chains is None else chains
        pending = [[tasks[i] for i in c if i not in results] for c in chains]
        if isinstance(start, list):  # one warm start per chain: keep them aligned
            start = [s for s, c in zip(start, pending, strict=True) if c]
        pending = [c for c in pending if c]
        total, count = len(tasks), [len(results)]
        if self.progress:
            self.progress(count[0], total)

        def on_done(out: ev.Outcome) -> None:
            self.store.put(out.record())
            results[out.index] = out
            self.computed += 1
            count[0] += 1
            if out.status != "ok":
                logger.warning("point %d %s failed: %s", out.index, out.point, out.error)
            if self.progress:
                self.progress(count[0], total)

        try:
            if pending and reference is not None:
                start = self._reference_start(tasks[reference], results, on_done)
                pending = [c for c in ([t for t in c if t.index != reference] for c in pending)
                           if c]
            if pending:
                self.executor.run(pending, on_done, start=start, chained=reference is None)
        finally:  # the finished points reach the folder, also when the study stops early
            self.store.flush()
        return [results[i] for i in range(len(tasks))]
