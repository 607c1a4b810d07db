"""Benchmark of the OpenFOAM flow backend (cfd.openfoam); prints one JSON object.

Targets (issue 11): one lift, axisymmetric, default mesh level, RANS k-omega SST: <= 60 s wall
on 2 cores; the default 10-lift table cold (lifts in parallel, one simpleFoam per worker):
<= 5 min, warm (stage cache) <= 1 s. Geometry: the default suction valve (d = 6.5 mm,
W = 9 mm, s = 0.5 mm), the openfoam default set-up (plenum inlet, plate thickness d / 2,
k-omega SST, mesh level 1), Re 4e4 on the ideal velocity. The table goes through the pipeline's
flow stage (reedsim.pipeline.stages.solve_flow under a StageCache in a temporary folder):
cold, then warm.

Run: python benchmarks/bench_cfd_openfoam.py [--quick | --table-only] [--out FILE.json]
(--quick: the single lift only; --table-only: the table only). Lifts that settle with no
relaxation of the ladder are averaged over their last iterations (cfd.openfoam.AVERAGE_WINDOW):
``settled`` / ``averaged_spread`` per lift. The JSON goes to stdout and to
benchmarks/results_cfd_openfoam.json when the table ran (or to ``--out``); a summary line per
part goes to stderr: wall, total solver CPU (OpenFOAM's ExecutionTime, load-independent),
process CPU (user+sys of this process and its children) and the 1-minute load average at the
start and the end. The load is sampled every 10 s during the table (``load_samples``): on a
shared machine the wall time means little without it.
"""

from __future__ import annotations

import json
import os
import resource
import sys
import threading
import time
from pathlib import Path

D, W, S = 6.5e-3, 9e-3, 5e-4
RE = 4.0e4
TARGET_LIFT_S = 60.0
TARGET_TABLE_S = 300.0
TARGET_WARM_S = 1.0
INLET = "plenum"
RESULTS = Path(__file__).with_name("results_cfd_openfoam.json")


def _cpu_s() -> float:
    """User + system CPU of this process and its waited-for children (simpleFoam, workers)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), \
        resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


class _LoadSampler:
    """The 1-minute load average every ``period`` seconds while the block runs."""

    def __init__(self, period=10.0):
        self.period, self.samples, self._stop = period, [], threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def _loop(self):
        t0 = time.perf_counter()
        while True:
            self.samples.append((round(time.perf_counter() - t0, 1),
                                 round(os.getloadavg()[0], 2)))
            if self._stop.wait(self.period):
                return

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self.samples.append((self.samples[-1][0] if self.samples else 0.0,
                             round(os.getloadavg()[0], 2)))


def _one_lift(lift_over_d=0.1):
    from cfd.openfoam import solve
    from geometry.sections import flow_section

    sec = flow_section("axisymmetric", lift_m=lift_over_d * D, port_diameter_m=D,
                       reed_width_m=W, seat_land_width_m=S, inlet=INLET)
    load0, cpu0, t0 = os.getloadavg()[0], _cpu_s(), time.perf_counter()
    res = solve(sec, reynolds_number=RE)
    dt = time.perf_counter() - t0
    cpu, load1 = _cpu_s() - cpu0, os.getloadavg()[0]
    print(f"one lift {lift_over_d:g} d: wall {dt:.1f} s, solver CPU "
          f"{res.info['solver_cpu_time_s']:.1f} s, process CPU {cpu:.1f} s, "
          f"{res.info['iterations']} iterations, load {load0:.1f} -> {load1:.1f}",
          file=sys.stderr)
    a_port = 3.141592653589793 * D**2 / 4.0
    return {"lift_over_d": lift_over_d, "seconds": dt, "target_s": TARGET_LIFT_S,
            "met": dt <= TARGET_LIFT_S, "cells": res.info["cells"], "process_cpu_s": cpu,
            "load_start_end": [load0, load1],
            "solver_cpu_s": res.info["solver_cpu_time_s"],
            "iterations": res.info["iterations"], "cd_port": res.effective_flow_area / a_port,
            "cf": res.effective_force_area / a_port, "y_plus": res.info.get("y_plus"),
            "settled": res.info["settled"], "averaged": res.info["averaged"],
            "residuals": res.info["residuals"]}


def _table():
    import tempfile

    from cfd.errors import FlowConvergenceError
    from cfd.openfoam import cache_version
    from reedsim.case.settings import FlowSettings
    from reedsim.pipeline import codecs
    from reedsim.pipeline.cache import StageCache
    from reedsim.pipeline.context import Context
    from reedsim.pipeline.stages import flow_key, solve_flow

    settings = FlowSettings(backend="openfoam", section="axisymmetric", port_diameter_m=D,
                            reed_width_m=W, seat_land_width_m=S, stop_lift_m=None,
                            lift_count=10, reynolds_number=RE, inlet=INLET,
                            turbulence="kOmegaSST", mesh_level=1,
                            solver_version=cache_version())
    with tempfile.TemporaryDirectory(prefix="bench-openfoam-cache-") as folder:
        ctx = Context(cache=StageCache(folder))

        def run():
            return ctx.cached("flow", "suction", flow_key(settings),
                              lambda: solve_flow(settings), codecs.FLOW)

        load0, cpu0, t0 = os.getloadavg()[0], _cpu_s(), time.perf_counter()
        try:
            with _LoadSampler() as load:
                result = run()
        except FlowConvergenceError as exc:
            return {"converged": False, "seconds": time.perf_counter() - t0,
                    "error": str(exc).split("; case kept")[0]}
        cold = time.perf_counter() - t0
        cpu = _cpu_s() - cpu0
        t0 = time.perf_counter()
        run()
        warm = time.perf_counter() - t0
    table = result.table
    solver_cpu = sum(row["solver_cpu_time_s"] for row in table.info)
    loads = [x for _, x in load.samples]
    print(f"table ({len(table.lift_m)} lifts, {len(table.info)} computed): cold wall "
          f"{cold:.1f} s (target {TARGET_TABLE_S:g}), warm {warm:.3f} s, solver CPU total "
          f"{solver_cpu:.1f} s (per lift {min(r['solver_cpu_time_s'] for r in table.info):.1f}-"
          f"{max(r['solver_cpu_time_s'] for r in table.info):.1f}), process CPU {cpu:.1f} s, "
          f"load {load0:.1f} at the start, {min(loads):.1f}-{max(loads):.1f} during the run",
          file=sys.stderr)
    return {"lifts": len(table.lift_m), "seconds": cold, "target_s": TARGET_TABLE_S,
            "met": cold <= TARGET_TABLE_S, "warm_seconds": warm, "warm_target_s": TARGET_WARM_S,
            "warm_met": warm <= TARGET_WARM_S, "workers": os.cpu_count(),
            "process_cpu_s": round(cpu, 1), "load_start": load0,
            "load_samples": load.samples,
            "per_lift": [_row(lift, row) for lift, row in zip(table.lift_m[1:], table.info,
                                                               strict=True)],
            "lift_mm": [round(float(x) * 1e3, 4) for x in table.lift_m],
            "cd": [round(float(x), 4) for x in table.cd],
            "cf": [round(float(x), 4) for x in table.cf],
            "iterations": [row["iterations"] for row in table.info],
            "seconds_per_lift": [row["wall_time_s"] for row in table.info],
            "solver_cpu_s_per_lift": [row["solver_cpu_time_s"] for row in table.info],
            "solver_cpu_s_total": round(sum(row["solver_cpu_time_s"] for row in table.info), 1),
            "attempts": [row["attempts"] for row in table.info],
            "settled": [row["settled"] for row in table.info],
            "averaged_spread": [row["averaged"] and row["averaged"]["spread"]
                                for row in table.info],
            "drift": [row["averaged"] and row["averaged"].get("drift") for row in table.info],
            "residuals": [row["residuals"] for row in table.info],
            "y_plus_reed_mean": [round(row["y_plus"]["reed"]["mean"], 2)
                                 for row in table.info],
            "y_plus_reed_max": [round(row["y_plus"]["reed"]["max"], 2) for row in table.info],
            "y_plus_seat_mean": [round(row["y_plus"].get("seat", {}).get("mean", 0.0), 2)
                                 for row in table.info],
            "cells": [row["cells"] for row in table.info]}


def _row(lift_m, info):
    """One computed lift as docs/cfd.md's table has it."""
    averaged = info["averaged"]
    return {"h_over_d": round(float(lift_m) / D, 4), "cells": info["cells"],
            "iterations": info["iterations"],
            "values_at_iteration": info.get("values_at_iteration"),
            "iterations_after_decision": info.get("iterations_after_decision"),
            "state": "settled" if info["settled"] else "averaged",
            "spread": averaged and averaged["spread"], "drift": averaged and averaged["drift"],
            "cd_port": info["cd_port"], "cf_port": info["cf_port"],
            "residuals": info["residuals"], "attempts": info["attempts"],
            "y_plus_reed": info["y_plus"]["reed"], "y_plus_seat": info["y_plus"].get("seat"),
            "solver_cpu_s": info["solver_cpu_time_s"], "wall_s": info["wall_time_s"]}


def main(argv):
    from cfd.openfoam import openfoam_version

    out = {"backend": "openfoam", "openfoam_version": openfoam_version(),
           "reynolds_number": RE, "inlet": INLET, "cpus": os.cpu_count(),
           "load_average_start": os.getloadavg()}
    if "--table-only" not in argv:
        out["one_lift"] = _one_lift()
    if "--quick" not in argv:
        out["table_cold"] = _table()
    out["load_average_end"] = os.getloadavg()
    text = json.dumps(out, indent=2)
    print(text)
    from reedcore.atomic import write_text

    # the results file holds the table: a --quick run writes only where --out says
    target = argv[argv.index("--out") + 1] if "--out" in argv else \
        (RESULTS if "table_cold" in out else None)
    if target is not None:
        write_text(target, text + "\n")
        print(f"written: {target}", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
