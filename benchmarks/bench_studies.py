"""Cycle-only sweep throughput (points/s/core) and the speed-up with 2 dask workers.

Run: python benchmarks/bench_studies.py [--points N] [--repeats R] [--no-pipeline]. Prints
one JSON object. Each configuration is warmed up first (worker start-up, numba load, gas
tables), then a ratio-only sweep (suction mass ratio x discharge stiffness ratio: only the
cycle reruns) is timed ``repeats`` times; the minimum is reported (the machine is shared,
timings are noisy).

The ``pipeline`` figures (in-process, coarse plate-FEM + potential-flow case) are seconds per
point of the pipeline route: a thickness sweep on an empty stage cache (every geometry's
FEM computed), the same sweep again on the filled cache (stages read back), a speed sweep on
the cached geometry, and that speed sweep with ``--no-cache`` (FEM and flow every point).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

from reedsim import case as casemod
from reedsim.studies import evaluate as ev
from reedsim.studies.execute import DaskExecutor, SerialExecutor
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


def _once(executor, case, params):
    """(wall time, summed per-point compute time, failed points) of one sweep."""
    t0 = time.perf_counter()
    table = run_sweep(Study(case, executor=executor), params)
    return time.perf_counter() - t0, sum(o.seconds for o in table.outcomes), table.failed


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
    args = ap.parse_args()
    case = casemod.load()
    params = _params(args.points)
    n = len(params[0].values) * len(params[1].values)
    out = {"points": n, "repeats": args.repeats, "cores": os.cpu_count()}
    configs = {"serial": SerialExecutor(), "dask1": DaskExecutor(workers=1),
               "dask2": DaskExecutor(workers=2)}
    best = {k: (float("inf"), 0.0) for k in configs}
    failed = 0
    try:
        for ex in configs.values():  # warm-up: worker start, numba load, gas tables
            run_sweep(Study(case, executor=ex), _params(8))
        for _ in range(args.repeats):  # interleaved, so all see the same machine load
            for name, ex in configs.items():
                wall, busy, f = _once(ex, case, params)
                failed += f
                if wall < best[name][0]:
                    best[name] = (wall, busy)
    finally:
        for ex in configs.values():
            ex.close()
    t_serial, t1, t2 = best["serial"][0], best["dask1"][0], best["dask2"][0]
    out.update({
        "in_process_points_per_s": n / t_serial,
        "dask_1_worker_points_per_s_per_core": n / t1,
        "dask_2_workers_points_per_s": n / t2,
        "dask_2_workers_points_per_s_per_core": n / t2 / 2,
        "speedup_2_workers": t1 / t2,
        # summed per-point compute time over (wall time x workers): the framework's own
        # parallel efficiency, apart from CPU contention on a shared machine
        "parallel_efficiency_2_workers": best["dask2"][1] / (2 * t2),
        "parallel_efficiency_1_worker": best["dask1"][1] / t1,
        "load_average_1min": os.getloadavg()[0],
        "failed_points": failed,
        "target_points_per_s_per_core": TARGET_POINTS_PER_S_PER_CORE,
        "target_speedup_2_workers": TARGET_SPEEDUP_2,
    })
    out["meets_throughput_target"] = (out["dask_1_worker_points_per_s_per_core"]
                                      >= TARGET_POINTS_PER_S_PER_CORE)
    out["meets_speedup_target"] = out["speedup_2_workers"] >= TARGET_SPEEDUP_2
    if not args.no_pipeline:
        out["pipeline"] = _pipeline_figures(max(1, min(args.repeats, 3)))
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
