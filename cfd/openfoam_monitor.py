"""The convergence monitor of the openfoam backend: reads a simpleFoam (or rhoSimpleFoam) log
while the solver runs and decides when a lift has settled, or is a bounded limit cycle to be
averaged (split from :mod:`cfd.openfoam`, session 6).

The record (:meth:`ResidualMonitor.record`) is cut at the decision: the values, means, spreads
and residuals come from the iterations up to it, so they do not depend on how many iterations
the solver runs before the asynchronous stop takes effect (that number depends on the load).
"""

from __future__ import annotations

import math
import re

import numpy as np

STEADY_WINDOW = 200
STEADY_TOLERANCE = {"inlet": 2e-3, "reed": 5e-3}
#: an integral (inlet flux, reed force) this many times its size over the first iterations
DIVERGENCE_FACTOR = 1e3
#: a lift that settles with no relaxation of the ladder (a SIMPLE limit cycle or a physically
#: unsteady jet) is accepted as the mean over its last AVERAGE_WINDOW iterations when the inlet
#: flux and the reed force stay within AVERAGE_TOLERANCE ((max - min) / mean) there AND the
#: means of the two halves of the window agree to STEADY_TOLERANCE (a cycle about a fixed
#: mean, no drift): the mean is then known to the steady tolerance, whatever the swing (the
#: spread and the drift are in the lift's info); wider swings or a drifting mean raise
#: FlowConvergenceError. Session 5: 4 % / 8 % (before 2 % / 4 %, without the drift check): on
#: the structured meshes the default level-1 reed section at h = 0.1 d swings by 2.6 % (flux)
#: and 6.8 % (force) with a drift of 3e-6 / 2e-4 between the halves. The reed-force bound is
#: 12 % since the default 10-lift table (session 5): its lift 0.089 d swings by 9.3 % about a
#: mean steady to 5e-4; the drift check, not the swing, is what bounds the error of the mean.
#: Measured limit cycles: docs/cfd.md, "Limits (openfoam)".
AVERAGE_WINDOW = 500
AVERAGE_TOLERANCE = {"inlet": 0.04, "reed": 0.12}
#: a run that has not settled by this iteration is stopped early and averaged when its last
#: AVERAGE_WINDOW iterations are within AVERAGE_TOLERANCE and the means of the two halves of
#: that window agree to STEADY_TOLERANCE (a bounded limit cycle about a fixed mean, no
#: drift): the mean is then as good as after max_iterations, at half the cost (session 5;
#: before, such lifts always ran max_iterations). 800 since session 6 (was 1000): on the
#: default table's lifts 0.089 d, 0.222 d and 0.356 d (2000 / 1500 iterations run) the
#: monitor's rule stops at 800 / 867 / 800 with window means within 2.9e-4 / 9.7e-4 / 2.3e-4
#: (flux) and 2.1e-4 / 4.2e-5 / 1.3e-3 (reed force) of the mean of iterations 1000 to the end
#: (at 1000: 6.7e-4 / 1.3e-5 / 3.6e-4 and 7.4e-4 / 7.5e-4 / 4.7e-4), all inside the steady
#: tolerance the drift check certifies; at 700 the 0.356 d force mean was 2.6e-3 off, at 600
#: 4.0e-3 (docs/cfd.md, "Limits (openfoam)")
AVERAGE_AFTER = 800

_RESIDUAL = re.compile(r"Solving for (\w+), Initial residual = ([-+.\deE]+)")
_TIME = re.compile(r"^Time = (\d+)")
_INTEGRAL = re.compile(r"^\s+(?:sum|areaIntegrate)\((\w+)\) of \w+ = ([-+.\deE]+)")
#: recorded every iteration but not part of the convergence decision: the developed inlet's
#: seat-plane pressure (cfd.openfoam_case.SEAT_WEIGHT)
_SEAT = re.compile(r"^\s+weightedSum\(\w+\) of p = ([-+.\deE]+)")


class ResidualMonitor:
    """Reads a simpleFoam log incrementally and decides convergence (see RESIDUAL_TARGETS)."""

    def __init__(self, targets: dict, *, window: int = STEADY_WINDOW,
                 tolerance: float | dict = STEADY_TOLERANCE, average_after: int | None = None):
        self.targets = dict(targets)
        self.window, self.tolerance = window, tolerance
        self.average_after = average_after
        self.averaged_at: int | None = None
        self.buffer = ""
        self.current: dict = {}
        self.last: dict = {}
        self.integrals: dict = {}  # name -> list of values, one per iteration
        self.recorded: dict = {}  # name -> values, one per iteration, not in the decision
        #: the iteration of each value of integrals (the "Time = N" block it was printed in)
        self.value_iterations: list = []
        #: the state when the monitor decided (converged or averaged): the number of
        #: integral values then, the residuals, the spreads; the reported values come from
        #: these iterations only, not from the ones the solver runs until it stops
        self.decision: dict | None = None
        self.iteration = 0
        self.spread: dict = {}
        self.converged_at: int | None = None
        self.stop_requested = False
        self.diverged = False
        self.cpu_time_s = 0.0

    def feed(self, text: str) -> bool:
        self.buffer += text
        *lines, self.buffer = self.buffer.split("\n")
        for line in lines:
            m = _TIME.match(line)
            if m:
                self._close()
                self.iteration = int(m.group(1))
                continue
            r = _RESIDUAL.search(line)
            if r:
                self.current.setdefault(r.group(1), float(r.group(2)))
                continue
            v = _INTEGRAL.match(line)
            if v:
                values = self.integrals.setdefault(v.group(1), [])
                values.append(float(v.group(2)))
                if len(values) > len(self.value_iterations):
                    self.value_iterations.append(self.iteration)
                start = max(abs(x) for x in values[:10])
                if not math.isfinite(values[-1]) or (
                        start > 0.0 and abs(values[-1]) > DIVERGENCE_FACTOR * start):
                    self.diverged = True
            elif line.startswith("ExecutionTime"):
                self.cpu_time_s = float(line.split()[2])
                self._close()
            else:
                s = _SEAT.match(line)
                if s:
                    self.recorded.setdefault("seat", []).append(float(s.group(1)))
        return self.converged_at is not None or self.averaged_at is not None

    def _close(self):
        if not self.current:
            return
        self.last = self.current
        self.current = {}
        if self.decision is not None:  # decided: what the solver prints until it stops is moot
            return
        self.spread = {name: _spread(values[-self.window:])
                       for name, values in self.integrals.items()}
        if (self.converged_at is None and self._below(self.last)
                and min((len(v) for v in self.integrals.values()), default=0) >= self.window
                and all(s <= self._tolerance(name) for name, s in self.spread.items())):
            self.converged_at = self.iteration
        if (self.converged_at is None and self.averaged_at is None and self.average_after
                and self.iteration >= self.average_after and self._steady_mean()):
            self.averaged_at = self.iteration
        if self.decision is None and (self.converged_at or self.averaged_at):
            self.decision = {"count": min(len(v) for v in self.integrals.values()),
                             "residuals": dict(self.last), "spread": dict(self.spread)}

    def _steady_mean(self) -> bool:
        """A bounded limit cycle about a fixed mean over the last AVERAGE_WINDOW iterations
        (see AVERAGE_AFTER)."""
        for name, values in self.integrals.items():
            window = np.asarray(values[-AVERAGE_WINDOW:], dtype=float)
            if window.size < AVERAGE_WINDOW:
                return False
            limit = AVERAGE_TOLERANCE.get(name, min(AVERAGE_TOLERANCE.values()))
            if not (_spread(window) <= limit and _drift(window) <= self._tolerance(name)):
                return False
        return bool(self.integrals)

    def _tolerance(self, name: str) -> float:
        if isinstance(self.tolerance, dict):
            return self.tolerance.get(name, min(self.tolerance.values()))
        return float(self.tolerance)

    def _below(self, res: dict) -> bool:
        for name, target in self.targets.items():
            if name == "U":
                values = [v for c, v in res.items() if c in ("Ux", "Uz")]
            else:
                values = [res[name]] if name in res else []
            if not values or max(values) > target:
                return False
        return True

    def record(self) -> dict:
        """The run's record, from the iterations up to the decision (converged or averaged;
        without one, all iterations run): the values, means, spreads and residuals do not
        depend on how many iterations the solver ran after it (the stop is asynchronous, so
        that number depends on the machine's load); only ``solver_cpu_time_s`` and
        ``iterations_after_decision`` are about the whole run."""
        self._close()
        count = min((len(v) for v in self.integrals.values()), default=0)
        decided = self.decision or {"count": count, "residuals": self.last,
                                    "spread": self.spread}
        k = decided["count"]
        window = {name: values[:k][-AVERAGE_WINDOW:] for name, values in self.integrals.items()}
        recorded = {name: values[:k][-AVERAGE_WINDOW:] for name, values in self.recorded.items()
                    if values[:k]}
        return {"iterations": self.converged_at or self.averaged_at or self.iteration,
                "iterations_run": k,
                "iterations_after_decision": count - k,
                "values_at": self.value_iterations[k - 1] if k else 0,
                "average_mean": {n: float(np.mean(v)) for n, v in (window | recorded).items()},
                "average_spread": {n: float(f"{_spread(v):.3g}") for n, v in window.items()},
                "average_drift": {n: float(f"{_drift(v):.3g}") for n, v in window.items()},
                "last_value": {n: v[-1] for n, v in (window | recorded).items()},
                "residuals": decided["residuals"], "converged": self.converged_at is not None,
                "averaged_at": self.averaged_at,
                "integral_spread": {n: float(f"{v:.3g}") for n, v in decided["spread"].items()},
                "solver_cpu_time_s": self.cpu_time_s}


def _drift(values) -> float:
    """|mean(first half) - mean(second half)| / |mean| (inf for an empty or zero window)."""
    a = np.asarray(values, dtype=float)
    mean = abs(float(a.mean())) if a.size >= 2 else 0.0
    if mean == 0.0:
        return float("inf")
    half = a.size // 2
    return abs(float(a[:half].mean() - a[half:].mean())) / mean


def _spread(values) -> float:
    a = np.asarray(values, dtype=float)
    scale = abs(float(a.mean())) if a.size else 0.0
    return float((a.max() - a.min()) / scale) if scale > 0.0 else float("inf")
