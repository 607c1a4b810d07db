"""Cycle-only sweep throughput (points/s/core) and the speed-up with 2 workers (local worker
processes, dask).

Run: python benchmarks/bench_studies.py [--points N] [--repeats R] [--no-pipeline]
[--scheduler ADDRESS]. Prints one JSON object. Each configuration (in-process, 2 local
worker processes (``--workers 2``), LocalCluster with 1 and 2 workers, an external scheduler)
is opened and warmed up (worker start-up, numba
load, gas tables) before each timed run and closed after it, one cluster at a time; a
ratio-only sweep (suction mass ratio x discharge stiffness ratio: only the cycle reruns) is
timed ``repeats`` times, interleaved; the minimum wall time is reported (the machine is
shared, timings are noisy).

The ``pipeline`` figures (in-process, coarse plate-FEM + potential-flow case) are seconds per
point of the pipeline route: a thickness sweep on an empty stage cache (every geometry's
FEM computed), the same sweep again on the filled cache (stages read back), a speed sweep on
the cached geometry, and that speed sweep with ``--no-cache`` (FEM and flow every point).

CPU accounting (``cpu``, per configuration, from the minimum-wall repeat): CPU seconds of
this process (the client; with a LocalCluster also its scheduler, which runs here), of each
worker process (``client.run(time.process_time)`` before and after) and of an external
scheduler (``run_on_scheduler``). ``points_per_cpu_s`` counts every process; on a shared
machine, where two workers cannot have two cores, ``speedup_if_cores_free`` = in-process CPU
/ the busiest worker's CPU is what the wall-time ratio would be on two free cores (the client's
work overlaps the workers'), and ``framework_cpu_fraction`` is the share of CPU spent outside
the point evaluations (scheduling, serialisation, the client).
``--scheduler ADDRESS`` adds a run on that dask scheduler (its workers) and checks that its
table equals the in-process one.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

from reedsim import case as casemod
from reedsim.studies import evaluate as ev
from reedsim.studies.execute import DaskExecutor, ProcessExecutor, SerialExecutor
from reedsim.studies.parameters import parse_sweep
from reedsim.studies.study import Study
from reedsim.studies.sweep import run_sweep

TARGET_POINTS_PER_S_PER_CORE = 2.0
TARGET_SPEEDUP_2 = 1.7


def _params(n):
    a = max(2, int(round(n ** 0.5)))
    b = max(2, n // a)
    return [parse_sweep(f"suction_valve.mass_ratio=0.8:1.6:{a}"),
            parse_sweep(f"discharge_valve.stiffness_ratio=0.8:2.0:{b}")]


def _process_cpu(ex) -> dict:
    """CPU seconds so far of this process, each worker and an external scheduler."""
    out = {"client": time.process_time()}
    if getattr(ex, "in_process", False):
        return out
    if isinstance(ex, ProcessExecutor):
        import psutil  # a dependency of dask.distributed

        out["workers"] = {}
        for pid in ex.worker_pids():
            t = psutil.Process(pid).cpu_times()
            out["workers"][pid] = t.user + t.system
        return out
    client = ex.client
    out["workers"] = client.run(time.process_time)
    if ex.address is not None:
        out["scheduler"] = client.run_on_scheduler(time.process_time)
    return out


def _once(executor, case, params):
    """(wall time, summed per-point compute time, failed points, CPU seconds by process,
    the table's rows) of one sweep."""
    before = _process_cpu(executor)
    t0 = time.perf_counter()
    table = run_sweep(Study(case, executor=executor), params)
    wall = time.perf_counter() - t0
    after = _process_cpu(executor)
    cpu = {"client_s": after["client"] - before["client"]}
    if "workers" in after:
        cpu["workers_s"] = sorted(after["workers"][w] - before["workers"].get(w, 0.0)
                                  for w in after["workers"])
    if "scheduler" in after:
        cpu["scheduler_s"] = after["scheduler"] - before["scheduler"]
    rows = json.dumps([o.row for o in table.outcomes], sort_keys=True)
    return wall, sum(o.seconds for o in table.outcomes), table.failed, cpu, rows


def _cpu_figures(n: int, wall: float, cpu: dict, serial_cpu: float) -> dict:
    total = cpu["client_s"] + sum(cpu.get("workers_s", ())) + cpu.get("scheduler_s", 0.0)
    out = {**cpu, "wall_s": wall, "total_cpu_s": total, "points_per_cpu_s": n / total,
           "points_per_wall_s": n / wall}
    if cpu.get("workers_s"):
        out["speedup_if_cores_free"] = serial_cpu / max(cpu["workers_s"])
        out["framework_cpu_fraction"] = 1.0 - serial_cpu / total
    return out


def _plate_case():
    changes = {}
    for v in ("suction_valve", "discharge_valve"):
        changes.update({f"{v}.structure": "plate", f"{v}.mesh.element_size_m": 0.001,
                        f"{v}.mesh.refined_size_m": 0.0005, f"{v}.flow.lifts": 5,
                        f"{v}.flow.backend": "potential"})
    return casemod.load().replace(changes)


def _per_point(case, params, cache) -> float:
    ev.clear_memo()
    t0 = time.perf_counter()
    table = run_sweep(Study(case, cache=cache), params)
    if table.failed:
        raise RuntimeError(f"{table.failed} pipeline points failed")
    return (time.perf_counter() - t0) / len(table.outcomes)


def _pipeline_figures(repeats: int, points: int = 4) -> dict:
    """Seconds per point of the pipeline route (module docstring), min over repeats."""
    case = _plate_case()
    thick = [parse_sweep(f"suction_valve.reed.thickness_m=1.4e-4:1.6e-4:{points}")]
    speed = [parse_sweep(f"operating_point.speed_hz=45:55:{points}")]
    best = {k: float("inf") for k in ("geometry_sweep_cold", "geometry_sweep_cached",
                                      "speed_sweep_cached", "speed_sweep_no_cache")}
    for _ in range(repeats):
        with tempfile.TemporaryDirectory(prefix="bench-studies-cache-") as folder:
            cache = ev.CacheSpec(folder)
            figures = {"geometry_sweep_cold": _per_point(case, thick, cache),
                       "geometry_sweep_cached": _per_point(case, thick, cache),
                       "speed_sweep_cached": _per_point(case, speed, cache),
                       "speed_sweep_no_cache": _per_point(case, speed,
                                                          ev.CacheSpec(enabled=False))}
        best = {k: min(best[k], figures[k]) for k in best}
    return {"points_per_sweep": points,
            **{f"{k}_s_per_point": v for k, v in best.items()},
            "speed_sweep_cache_speedup": best["speed_sweep_no_cache"]
            / best["speed_sweep_cached"]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=48)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-pipeline", action="store_true",
                    help="skip the pipeline-route (plate FEM, stage cache) figures")
    ap.add_argument("--scheduler", default=None, help="also run on this dask scheduler")
    args = ap.parse_args()
    case = casemod.load()
    params = _params(args.points)
    n = len(params[0].values) * len(params[1].values)
    out = {"points": n, "repeats": args.repeats, "cores": os.cpu_count(),
           "load_average_start": os.getloadavg()}
    configs = {"serial": SerialExecutor, "processes2": lambda: ProcessExecutor(workers=2),
               "dask1": lambda: DaskExecutor(workers=1), "dask2": lambda: DaskExecutor(workers=2)}
    if args.scheduler:
        configs["external"] = lambda: DaskExecutor(address=args.scheduler)
    best = {k: (float("inf"), 0.0, {}) for k in configs}
    tables, failed = {}, 0
    for _ in range(args.repeats):  # interleaved, so all see the same machine load
        for name, make in configs.items():
            # one cluster open at a time: a LocalCluster's scheduler runs in this process,
            # and an idle one would count in the next configuration's client CPU
            with make() as ex:
                run_sweep(Study(case, executor=ex), _params(8))  # warm-up: workers, numba
                wall, busy, f, cpu, rows = _once(ex, case, params)
            failed += f
            tables[name] = rows
            if wall < best[name][0]:
                best[name] = (wall, busy, cpu)
    t_serial, t1, t2 = best["serial"][0], best["dask1"][0], best["dask2"][0]
    serial_cpu = best["serial"][2]["client_s"]
    out.update({
        "in_process_points_per_s": n / t_serial,
        "in_process_points_per_cpu_s": n / serial_cpu,
        "dask_1_worker_points_per_s_per_core": n / t1,
        "dask_2_workers_points_per_s": n / t2,
        "dask_2_workers_points_per_s_per_core": n / t2 / 2,
        "speedup_2_workers": t1 / t2,
        "speedup_2_workers_over_in_process": t_serial / t2,
        "processes_2_workers_points_per_s": n / best["processes2"][0],
        "speedup_2_processes_over_in_process": t_serial / best["processes2"][0],
        "parallel_efficiency_2_processes": best["processes2"][1] / (2 * best["processes2"][0]),
        # summed per-point compute time over (wall time x workers): the framework's own
        # parallel efficiency, apart from CPU contention on a shared machine
        "parallel_efficiency_2_workers": best["dask2"][1] / (2 * t2),
        "parallel_efficiency_1_worker": best["dask1"][1] / t1,
        "cpu": {k: _cpu_figures(n, v[0], v[2], serial_cpu) for k, v in best.items()},
        "identical_tables": len(set(tables.values())) == 1,
        "load_average_end": os.getloadavg(),
        "failed_points": failed,
        "target_points_per_s_per_core": TARGET_POINTS_PER_S_PER_CORE,
        "target_speedup_2_workers": TARGET_SPEEDUP_2,
    })
    if args.scheduler:
        out["speedup_external_over_in_process"] = t_serial / best["external"][0]
    out["meets_throughput_target"] = (out["dask_1_worker_points_per_s_per_core"]
                                      >= TARGET_POINTS_PER_S_PER_CORE)
    out["meets_speedup_target"] = out["speedup_2_workers"] >= TARGET_SPEEDUP_2
    if not args.no_pipeline:
        out["pipeline"] = _pipeline_figures(max(1, min(args.repeats, 3)))
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
