"""Design studies on local worker processes (reedsim.studies.execute.ProcessExecutor, the
executor of ``--workers N``).

The workers must give the in-process numbers point by point, bit for bit, in both modes:
unchained (a sweep: every point from the reference point's state) and chained (a map: each
point warm-started from the previous success of its chain, whose next task is submitted when
the previous one returns). A worker that dies must cost only the points it held: they are
recorded as failed with the reason, and the next run starts a new pool.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from reedsim import case as casemod
from reedsim.studies import evaluate as ev
from reedsim.studies.execute import ProcessExecutor, SerialExecutor, make_executor
from reedsim.studies.parameters import parse_sweep
from reedsim.studies.study import Study
from reedsim.studies.sweep import run_sweep

PARAMS = ("suction_valve.mass_ratio=1:2:3", "discharge_valve.stiffness_ratio=1:1.5:3")


def _rows(table):
    return [json.dumps(o.row, sort_keys=True) for o in table.outcomes]


def test_workers_option_picks_the_local_process_pool(monkeypatch):
    assert isinstance(make_executor(workers=1), SerialExecutor)
    monkeypatch.setattr(os, "cpu_count", lambda: 1)
    assert isinstance(make_executor(), SerialExecutor)   # the default on one core
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    assert make_executor().workers == 4
    ex = make_executor(workers=3)
    assert isinstance(ex, ProcessExecutor) and ex.workers == 3 and not ex.in_process
    assert ex.worker_pids() == []   # no pool before the first batch of tasks


@pytest.mark.slow
def test_process_pool_sweep_equals_in_process_sweep(tmp_path):
    case = casemod.load()
    params = [parse_sweep(p) for p in PARAMS]
    seen = []
    with ProcessExecutor(workers=2) as ex:
        study = Study(case, tmp_path, executor=ex, progress=lambda d, t: seen.append((d, t)))
        pooled = run_sweep(study, params)
        pids = ex.worker_pids()
        assert len(pids) == 2 and os.getpid() not in pids
        again = run_sweep(Study(case, executor=ex), params)  # the same pool, reused
        assert ex.worker_pids() == pids
    assert ex.worker_pids() == []   # closed
    assert pooled.failed == 0 and study.computed == 9
    assert seen[-1] == (9, 9) and [d for d, _ in seen] == list(range(10))
    assert len(list((tmp_path / "points").glob("*.json"))) == 9
    local = run_sweep(Study(case), params)
    assert _rows(pooled) == _rows(local) == _rows(again)
    assert [o.point for o in pooled.outcomes] == [o.point for o in local.outcomes]


@pytest.mark.slow
def test_process_pool_chains_equal_in_process_chains():
    """Chained points (a speed map: warm start from the chain's previous point, which moves
    the revolutions a point needs) give the same numbers on two workers as in-process."""
    from reedsim.studies.maps import grid, run_map

    points = grid([-23.3], [54.4], [1800, 2100, 2400, 2700, 3000, 3300])
    case = casemod.load()
    a = run_map(Study(case, executor=SerialExecutor()), points).rows()
    with ProcessExecutor(workers=2, points_per_task=2) as ex:
        b = run_map(Study(case, executor=ex), points).rows()
    for q in ("cooling_capacity_w", "electrical_power_w", "cycles_to_converge"):
        assert [r[q] for r in a] == [r[q] for r in b], q


def _dies_at_high_mass_ratio(task, start):
    if task.point.get("suction_valve.mass_ratio", 0.0) > 1.9:
        os._exit(3)   # a worker killed mid-point (out of memory, a crash in compiled code)
    return _CYCLE(task, start)


_CYCLE = ev.EVALUATORS["cycle"]


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "fork"), reason="the forked workers inherit the patch")
def test_a_dead_worker_fails_its_points_and_the_next_run_gets_a_new_pool(monkeypatch):
    monkeypatch.setitem(ev.EVALUATORS, "cycle", _dies_at_high_mass_ratio)
    case = casemod.load()
    params = [parse_sweep(p) for p in PARAMS]
    with ProcessExecutor(workers=2) as ex:
        table = run_sweep(Study(case, executor=ex), params)
        failed = [o for o in table.outcomes if o.status != "ok"]
        # the three points at mass ratio 2 kill their worker; the pool breaks, so the points
        # not finished by then fail with the same reason (none is lost or left running)
        assert 3 <= len(failed) <= 8
        assert all("worker process died" in o.error for o in failed)
        assert ex.worker_pids() == []
        monkeypatch.setitem(ev.EVALUATORS, "cycle", _CYCLE)
        retry = run_sweep(Study(case, executor=ex), params)
        assert retry.failed == 0 and len(ex.worker_pids()) == 2


@pytest.mark.slow
def test_process_pool_runs_the_pipeline_route(tmp_path):
    """Plate FEM and computed flow tables in forked workers (gmsh and the FEM were already
    used by the study's process for the reference point): each thickness is meshed and
    solved once, in a worker, and the rows equal the in-process ones."""
    from tests.reedsim.test_studies_pipeline import _coarse_changes

    case = casemod.load().replace(_coarse_changes())
    params = [parse_sweep("suction_valve.reed.thickness_m=0.00018,0.0002,0.00022")]
    cache = ev.CacheSpec(str(tmp_path / "stages"))
    ev.clear_memo()
    with ProcessExecutor(workers=2) as ex:
        pooled = run_sweep(Study(case, executor=ex, route="pipeline", cache=cache), params)
    assert pooled.failed == 0, [o.error for o in pooled.outcomes]
    ev.clear_memo()
    local = run_sweep(Study(case, route="pipeline", cache=ev.CacheSpec(enabled=False)), params)
    assert _rows(pooled) == _rows(local)
    assert len(list((tmp_path / "stages" / "modes").glob("*.npz"))) == 4  # 3 suction + 1


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_exit_when_the_study_process_is_killed():
    """A study killed with SIGKILL cannot stop its pool; its workers, whose copy of the task
    pipe keeps it open, must notice and exit (not wait for tasks forever)."""
    code = ("import time; from reedsim.studies.execute import ProcessExecutor; "
            "ex = ProcessExecutor(workers=2); ex._get_pool(); "
            "print(*ex.worker_pids(), flush=True); time.sleep(60)")
    with subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                          text=True) as proc:
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert len(pids) == 2 and all(_alive(p) for p in pids)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and any(_alive(p) for p in pids):
        time.sleep(0.1)
    assert not any(_alive(p) for p in pids)


def _alive(pid: int) -> bool:
    """Running (a zombie, dead but not yet reaped by init, counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _dies_at_mass_ratio_1_4(task, start):
    if abs(task.point.get("suction_valve.mass_ratio", 0.0) - 1.4) < 1e-9:
        os._exit(3)
    return _CYCLE(task, start)


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "fork"), reason="the forked workers inherit the patch")
def test_a_dead_worker_in_a_chain_fails_the_rest_of_its_chains(monkeypatch):
    """Chains of one point per task: after a worker dies, the next task of a chain is never
    submitted to the broken pool; every point not returned fails with the reason, the study
    itself does not raise."""
    monkeypatch.setitem(ev.EVALUATORS, "cycle", _dies_at_mass_ratio_1_4)
    points = [{"suction_valve.mass_ratio": m} for m in (1.0, 1.1, 1.2, 1.3, 1.4, 1.5)]
    with ProcessExecutor(workers=2, points_per_task=1) as ex:
        outs = Study(casemod.load(), executor=ex).evaluate(points, chains=[[0, 1, 2],
                                                                           [3, 4, 5]])
    status = [o.status for o in outs]
    assert status[3] == "ok" and status[4] == "error" and status[5] == "error"
    failed = [o for o in outs if o.status != "ok"]
    assert all("worker process died" in o.error for o in failed)
