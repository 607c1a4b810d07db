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
``settled`` / ``averaged_spread`` per lift.
"""

from __future__ import annotations

import json
import os
import sys
import time

D, W, S = 6.5e-3, 9e-3, 5e-4
RE = 4.0e4
TARGET_LIFT_S = 60.0
TARGET_TABLE_S = 300.0
TARGET_WARM_S = 1.0
INLET = "plenum"


def _one_lift(lift_over_d=0.1):
    from cfd.openfoam import solve
    from geometry.sections import flow_section

    sec = flow_section("axisymmetric", lift_m=lift_over_d * D, port_diameter_m=D,
                       reed_width_m=W, seat_land_width_m=S, inlet=INLET)
    t0 = time.perf_counter()
    res = solve(sec, reynolds_number=RE)
    dt = time.perf_counter() - t0
    a_port = 3.141592653589793 * D**2 / 4.0
    return {"lift_over_d": lift_over_d, "seconds": dt, "target_s": TARGET_LIFT_S,
            "met": dt <= TARGET_LIFT_S, "cells": res.info["cells"],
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

        t0 = time.perf_counter()
        try:
            result = run()
        except FlowConvergenceError as exc:
            return {"converged": False, "seconds": time.perf_counter() - t0,
                    "error": str(exc).split("; case kept")[0]}
        cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        run()
        warm = time.perf_counter() - t0
    table = result.table
    return {"lifts": len(table.lift_m), "seconds": cold, "target_s": TARGET_TABLE_S,
            "met": cold <= TARGET_TABLE_S, "warm_seconds": warm, "warm_target_s": TARGET_WARM_S,
            "warm_met": warm <= TARGET_WARM_S, "workers": os.cpu_count(),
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
    if "--out" in argv:
        from reedcore.atomic import write_text

        write_text(argv[argv.index("--out") + 1], text + "\n")


if __name__ == "__main__":
    main(sys.argv[1:])
