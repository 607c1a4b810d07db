"""The vectorised event scans of rom.events give the indices (so the floats) of their
definitions, written out here as the plain loops they replaced (issue 16: a cycle-only sweep
point spent about 4 ms in these loops)."""

import numpy as np
import pytest

from rom import events
from rom.events import prominences, valve_events


def _peaks_by_definition(x):
    """Local maxima, a plateau counting as its last sample (the former scan)."""
    x = list(x)
    n, peaks, i = len(x), [], 1
    while i < n - 1:
        if x[i] > x[i - 1]:
            j = i
            while j + 1 < n and x[j + 1] == x[i]:
                j += 1
            if j + 1 < n and x[j + 1] < x[i]:
                peaks.append(j)
            i = j + 1
        else:
            i += 1
    return peaks


def _prominence_by_walk(x, p):
    """Height of p above the higher of the lowest samples of the walks left and right of p
    that stop before the first strictly higher sample."""
    lo = p
    while lo > 0 and x[lo - 1] <= x[p]:
        lo -= 1
    hi = p
    while hi < len(x) - 1 and x[hi + 1] <= x[p]:
        hi += 1
    return x[p] - max(min(x[lo:p + 1]), min(x[p:hi + 1]))


def _closed_runs_by_loop(closed):
    n = closed.size
    if closed.all():
        return [(0, n)]
    start = int(np.argmin(closed))
    runs, i = [], 0
    while i < n:
        j = (start + i) % n
        if closed[j]:
            k = i
            while k < n and closed[(start + k) % n]:
                k += 1
            runs.append((j, k - i))
            i = k
        else:
            i += 1
    return runs


def _traces():
    rng = np.random.default_rng(16)
    yield rng.integers(0, 4, 300).astype(float)          # many plateaus and ties
    yield rng.normal(size=1440)
    yield np.maximum(np.sin(np.linspace(0, 9 * np.pi, 1440)), 0.0) * 1e-3
    yield np.array([0, 1, 2, 2, 2, 1, 0, 1.5, 0], float)
    yield np.array([3.0, 3.0, 1.0, 3.0, 3.0])           # plateaus at both ends: no peak
    yield np.ones(7)
    yield np.array([1.0, 2.0])
    yield np.array([2.0, 1.0, 0.5, 0.7, 0.6, 3.0, 0.1, 2.9, 1.0])   # higher ends, slopes
    # a fluttering reed: decaying oscillation on a lift hump, clipped at the seat, sampled
    # like the cycle's output (1440 samples), with a bounce plateau at the stop lift
    t = np.linspace(0.0, 1.0, 1440, endpoint=False)
    hump = np.sin(np.pi * np.clip((t - 0.2) / 0.5, 0, 1))
    flutter = 0.4 * np.exp(-6 * t) * np.sin(2 * np.pi * 23 * t)
    yield np.minimum(np.maximum(hump + flutter, 0.0), 1.1) * 2e-3


@pytest.mark.parametrize("x", list(_traces()), ids=lambda x: f"n{x.size}")
def test_prominences_equal_their_definition(x):
    peaks, prom = prominences(x)
    want = _peaks_by_definition(x)
    assert peaks.tolist() == want
    # exact: the same samples are subtracted, so the same floats (no tolerance)
    assert prom.tolist() == [_prominence_by_walk(x.tolist(), p) for p in want]


def test_the_stack_path_for_long_traces_equals_the_matrix_path(monkeypatch):
    x = np.random.default_rng(7).normal(size=4000)   # ~1300 peaks: beyond the matrix cap
    assert len(_peaks_by_definition(x)) * x.size > events._MATRIX_BOUNDS_MAX
    by_stack = prominences(x)
    monkeypatch.setattr(events, "_MATRIX_BOUNDS_MAX", 1 << 40)
    by_matrix = prominences(x)
    assert by_stack[0].tolist() == by_matrix[0].tolist()
    assert by_stack[1].tolist() == by_matrix[1].tolist()


@pytest.mark.parametrize("seed", range(6))
def test_closed_runs_and_openings_equal_the_loops(seed):
    rng = np.random.default_rng(seed)
    closed = rng.random(500) < (0.3 + 0.1 * seed)
    assert events._closed_runs(closed) == _closed_runs_by_loop(closed)
    lift = np.where(closed, 0.0, rng.random(500))
    ev = valve_events(lift)
    # openings by the former loop over the unwrapped window
    xw = np.roll(lift, -ev.window_start)
    cw = np.roll(lift <= events.CLOSED_FRACTION * lift.max(), -ev.window_start)
    openings, i = 0, 0
    while i < cw.size:
        if not cw[i] and (i == 0 or cw[i - 1]):
            j = i
            while j < cw.size and not cw[j]:
                j += 1
            openings += xw[i:j].max() >= events.PROMINENCE_FRACTION * lift.max()
            i = j
        else:
            i += 1
    assert ev.openings_per_cycle == openings and type(ev.openings_per_cycle) is int


def test_all_closed_is_one_run():
    assert events._closed_runs(np.ones(5, bool)) == [(0, 5)]
