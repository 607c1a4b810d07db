"""Bounded, derivative-free, constrained optimisation of a design.

EER is not smooth in the design (seat impacts and flutter counts jump), so the method uses
no derivatives: a **pattern search with rotated poll directions** (a mesh-adaptive direct
search in the manner of Audet & Dennis, 2006, *SIAM J. Optim.* 17(1) 188-217, with
OrthoMADS-like orthogonal bases, Abramson et al. 2009):

- work in the unit box ``u = (x - low) / (high - low)``; start at the baseline (clipped);
- each iteration polls ``2 n`` points ``u +- step d_i`` along an orthogonal basis ``d`` (the
  coordinate axes first, then a seeded random rotation each iteration), clipped to the box,
  all evaluated at once (in parallel on a cluster), warm-started from the incumbent;
- the best polled point replaces the incumbent if it is better, else the step halves; stop
  when the step is below ``tolerance`` or the evaluation budget is spent.

Constraints are handled by a *filter* of feasibility first: a point with a smaller total
violation ``sum max(g - limit, 0) / |limit|`` is better; among feasible points the objective
decides. A failed point has infinite violation. So the search first reaches the feasible
set (if the baseline is infeasible) and then never leaves it. Rotating the poll basis lets
the search slide along a constraint boundary oblique to the axes, where a fixed coordinate
pattern stalls. The seeded rotations make the search repeatable, so a restarted optimisation
replays its finished points from the store and goes on.
"""

from __future__ import annotations

import logging
import math
import re
from dataclasses import dataclass, field

import numpy as np

from reedsim.studies.evaluate import Outcome, quantity
from reedsim.studies.parameters import Parameter, StudyError, check_against_case

logger = logging.getLogger(__name__)

_CONSTRAINT = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=)\s*"
                         r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*$")


@dataclass(frozen=True)
class Constraint:
    """``quantity <= value`` or ``quantity >= value`` on a table column."""

    quantity: str
    op: str
    value: float

    def violation(self, row: dict) -> float:
        v = row.get(self.quantity)
        if v is None or math.isnan(v):
            return math.inf
        if math.isinf(v):
            return math.inf if (v > 0) == (self.op == "<=") else 0.0
        excess = v - self.value if self.op == "<=" else self.value - v
        return max(excess, 0.0) / max(abs(self.value), 1e-300)

    def __str__(self) -> str:
        return f"{self.quantity}{self.op}{self.value:g}"


def parse_constraint(text: str) -> Constraint:
    m = _CONSTRAINT.match(text)
    if not m:
        raise StudyError(f"--constraint {text!r}: expected QUANTITY<=VALUE or QUANTITY>=VALUE")
    return Constraint(quantity(m.group(1), flag="--constraint"), m.group(2), float(m.group(3)))


@dataclass(frozen=True)
class Evaluation:
    """One evaluated point of the search."""

    number: int
    iteration: int
    step: float
    point: dict
    status: str
    objective: float
    violation: float
    accepted: bool = False
    row: dict = field(default_factory=dict, repr=False)
    error: str | None = None

    @property
    def feasible(self) -> bool:
        return self.violation == 0.0


@dataclass(frozen=True)
class OptimizationResult:
    parameters: tuple[Parameter, ...]
    objective: str
    maximize: bool
    constraints: tuple[Constraint, ...]
    baseline: Evaluation
    best: Evaluation
    history: tuple[Evaluation, ...]
    converged: bool
    message: str

    @property
    def improvement(self) -> float:
        return self.best.objective - self.baseline.objective

    @property
    def improvement_percent(self) -> float:
        b = self.baseline.objective
        return 100.0 * self.improvement / abs(b) if b else math.nan

    def summary(self) -> dict:
        def ev(e):
            return {"point": e.point, "objective": e.objective, "feasible": e.feasible,
                    "violation": e.violation, "status": e.status, "row": e.row}
        return {"objective": self.objective, "sense": "max" if self.maximize else "min",
                "constraints": [str(c) for c in self.constraints],
                "baseline": ev(self.baseline), "optimum": ev(self.best),
                "improvement": self.improvement,
                "improvement_percent": self.improvement_percent,
                "evaluations": len(self.history), "converged": self.converged,
                "message": self.message}


def _better(a: Evaluation, b: Evaluation, maximize: bool) -> bool:
    """Filter order: smaller violation first, then the objective."""
    if a.violation != b.violation:
        return a.violation < b.violation
    if not a.feasible:
        return False
    sa, sb = (a.objective, b.objective) if maximize else (-a.objective, -b.objective)
    return sa > sb + 1e-12 * max(abs(sb), 1.0)


def _basis(n: int, iteration: int, seed: int) -> np.ndarray:
    if iteration == 0:
        return np.eye(n)
    rng = np.random.default_rng([seed, iteration])
    q, r = np.linalg.qr(rng.standard_normal((n, n)))
    return q * np.sign(np.diag(r))


class _Search:
    def __init__(self, study, params, objective, maximize, constraints):
        self.study, self.params = study, list(params)
        self.objective, self.maximize, self.constraints = objective, maximize, constraints
        self.low = np.array([p.lower for p in params], float)
        self.span = np.array([p.upper - p.lower for p in params], float)
        self.history: list[Evaluation] = []
        self.warm: dict[str, object] = {}

    def point(self, u: np.ndarray) -> dict:
        x = self.low + np.clip(u, 0.0, 1.0) * self.span
        return {p.key: p.coerce(float(f"{v:.12g}")) for p, v in zip(self.params, x, strict=True)}

    def unit(self, point: dict) -> np.ndarray:
        x = np.array([point[p.key] for p in self.params], float)
        return np.clip((x - self.low) / self.span, 0.0, 1.0)

    def run(self, points: list[dict], iteration: int, step: float, start=None):
        outs = self.study.evaluate(points, chains=[[i] for i in range(len(points))],
                                   start=start)
        return [self._record(o, iteration, step) for o in outs]

    def _record(self, o: Outcome, iteration: int, step: float) -> Evaluation:
        if o.status == "ok":
            obj = o.row.get(self.objective)
            obj = math.nan if obj is None else float(obj)
            viol = sum(c.violation(o.row) for c in self.constraints)
            if not math.isfinite(obj):
                viol = math.inf
        else:
            obj, viol = math.nan, math.inf
        e = Evaluation(len(self.history), iteration, step, o.point, o.status, obj, viol,
                       row=o.row, error=o.error)
        self.history.append(e)
        if o.warm is not None:
            self.warm[_pkey(o.point)] = o.warm
        return e


def _pkey(point: dict) -> tuple:
    return tuple(sorted(point.items()))


def baseline_point(case, params: list[Parameter]) -> dict:
    """The case's own values (1 for a ratio)."""
    return {p.key: (1.0 if p.is_ratio else p.coerce(case.get(p.key))) for p in params}


def optimize(study, params: list[Parameter], objective: str = "eer", *, maximize: bool = True,
             constraints: tuple[Constraint, ...] = (), max_evaluations: int = 60,
             initial_step: float = 0.25, tolerance: float = 1e-3, initial_samples: int = 0,
             seed: int = 0, patience: int = 1) -> OptimizationResult:
    """Optimise ``objective`` over the boxes of ``params`` (module docstring)."""
    objective = quantity(objective, flag="--objective")
    if not params or any(p.lower is None for p in params):
        raise StudyError("optimize: give at least one --vary KEY=LOW:HIGH")
    for p in params:
        if not p.is_ratio and study.case.get(p.key) is None:
            raise StudyError(f"--vary {p.key}: the case has no value to start from")
    if not 0 < tolerance < initial_step <= 1:
        raise StudyError("optimize: expected 0 < tolerance < initial step <= 1")
    check_against_case(study.case, params)
    s = _Search(study, params, objective, maximize, tuple(constraints))
    base_pt = baseline_point(study.case, params)
    start_pt = s.point(s.unit(base_pt))
    first = [base_pt] + ([start_pt] if start_pt != base_pt else [])
    if initial_samples > 0:
        from scipy.stats import qmc

        lhs = qmc.LatinHypercube(d=len(params), seed=seed).random(initial_samples)
        first += [s.point(u) for u in lhs]
    evals = s.run(first, 0, initial_step)
    baseline = evals[0]
    best = baseline if start_pt == base_pt else evals[1]
    for e in evals[1:]:
        if _better(e, best, maximize):
            best = e
    best = _accept(s, best)
    step, iteration, converged, failures = initial_step, 0, False, 0
    while len(s.history) < max_evaluations:
        if step < tolerance:
            converged = True
            break
        u = s.unit(best.point)
        basis = _basis(len(params), iteration, seed)
        seen, polls = {_pkey(best.point)}, []
        for d in np.concatenate([basis.T, -basis.T]):
            pt = s.point(u + step * d)
            if _pkey(pt) not in seen:
                seen.add(_pkey(pt))
                polls.append(pt)
        polls = polls[:max(1, max_evaluations - len(s.history))]
        iteration += 1
        trial = s.run(polls, iteration, step, start=s.warm.get(_pkey(best.point)))
        winner = _best_of(trial, best, maximize)
        if winner is best and len(s.history) < max_evaluations:
            model = _model_points(s, best, u, basis, step, trial)
            model = [pt for pt in model if _pkey(pt) not in seen][
                :max_evaluations - len(s.history)]
            if model:
                extra = s.run(model, iteration, step, start=s.warm.get(_pkey(best.point)))
                winner = _best_of(extra, best, maximize)
        if winner is best:
            failures += 1
            if failures > patience:
                step /= 2
                failures = 0
        else:
            failures = 0
            best = _accept(s, winner)
        logger.info("iteration %d: step %.3g, best %s = %.6g (violation %.3g)", iteration,
                    step, objective, best.objective, best.violation)
    message = (f"step below tolerance {tolerance:g}" if converged
               else f"evaluation budget of {max_evaluations} spent")
    if not best.feasible:
        message += "; no feasible point found"
    return OptimizationResult(tuple(params), objective, maximize, tuple(constraints), baseline,
                              best, tuple(s.history), converged, message)


def _best_of(trial, best, maximize):
    winner = best
    for e in trial:
        if _better(e, winner, maximize):
            winner = e
    return winner


def _model_points(s: _Search, best: Evaluation, u, basis, step, trial) -> list[dict]:
    """A search step after a failed poll: the objective's ascent direction, estimated by
    central differences over the poll, projected on the tangent of the constraints that the
    poll violated (so the search can slide along an oblique constraint boundary)."""
    n = basis.shape[0]
    if len(trial) != 2 * n or not best.feasible:
        return []
    sign = 1.0 if s.maximize else -1.0

    def grad(values):
        v = np.asarray(values, float)
        if not np.all(np.isfinite(v)):
            return None
        return basis @ ((v[:n] - v[n:]) / (2 * step))

    g = grad([sign * e.objective for e in trial])
    if g is None:
        return []
    for c in s.constraints:
        if not any(c.violation(e.row) > 0 for e in trial):
            continue
        cg = grad([e.row.get(c.quantity, math.nan) if e.status == "ok" else math.nan
                   for e in trial])
        if cg is None or not np.any(cg):
            return []
        cg = cg / np.linalg.norm(cg)
        g = g - (g @ cg) * cg
    norm = np.linalg.norm(g)
    if norm == 0 or not np.isfinite(norm):
        return []
    d = g / norm
    return [s.point(u + f * step * d) for f in (1.0, 0.5)]


def _accept(search: _Search, e: Evaluation) -> Evaluation:
    from dataclasses import replace

    accepted = replace(e, accepted=True)
    search.history[e.number] = accepted
    return accepted
