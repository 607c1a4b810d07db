"""Benchmark of the OpenFOAM flow backend (cfd.openfoam); prints one JSON object.

Targets (issue 11): one lift, axisymmetric, default mesh level, RANS k-omega SST: <= 60 s wall
on 2 cores; the default 10-lift table cold (lifts in parallel, one simpleFoam per worker):
<= 5 min. Geometry: the default suction valve (d = 6.5 mm, W = 9 mm, s = 0.5 mm), developed
inlet (the plenum reed section is not in geometry.sections yet), Re 4e4 (the operating port
Reynolds number of the suction valve is 2e4-6e4).

Run: python benchmarks/bench_cfd_openfoam.py [--quick]   (--quick: the single lift only)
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


def _one_lift(lift_over_d=0.1):
    from cfd.openfoam import solve
    from geometry.sections import flow_section

    sec = flow_section("axisymmetric", lift_m=lift_over_d * D, port_diameter_m=D,
                       reed_width_m=W, seat_land_width_m=S)
    t0 = time.perf_counter()
    res = solve(sec, reynolds_number=RE, inlet="developed")
    dt = time.perf_counter() - t0
    a_port = 3.141592653589793 * D**2 / 4.0
    return {"lift_over_d": lift_over_d, "seconds": dt, "target_s": TARGET_LIFT_S,
            "met": dt <= TARGET_LIFT_S, "cells": res.info["cells"],
            "solver_cpu_s": res.info["solver_cpu_time_s"],
            "iterations": res.info["iterations"], "cd_port": res.effective_flow_area / a_port,
            "cf": res.effective_force_area / a_port, "y_plus": res.info.get("y_plus")}


def _table():
    from cfd.errors import FlowConvergenceError
    from cfd.table import flow_table

    t0 = time.perf_counter()
    try:
        table = flow_table("openfoam", port_diameter_m=D, reed_width_m=W, seat_land_width_m=S,
                           section="axisymmetric", reynolds_number=RE, inlet="developed",
                           workers=os.cpu_count() or 1)
    except FlowConvergenceError as exc:
        return {"converged": False, "seconds": time.perf_counter() - t0,
                "error": str(exc).split("; case kept")[0]}
    dt = time.perf_counter() - t0
    return {"lifts": len(table.lift_m), "seconds": dt, "target_s": TARGET_TABLE_S,
            "met": dt <= TARGET_TABLE_S, "workers": os.cpu_count(),
            "cd": [round(float(x), 4) for x in table.cd],
            "cf": [round(float(x), 4) for x in table.cf],
            "iterations": [row["iterations"] for row in table.info],
            "seconds_per_lift": [row["wall_time_s"] for row in table.info],
            "solver_cpu_s_per_lift": [row["solver_cpu_time_s"] for row in table.info]}


def main(argv):
    from cfd.openfoam import openfoam_version

    out = {"backend": "openfoam", "openfoam_version": openfoam_version(),
           "reynolds_number": RE, "cpus": os.cpu_count(),
           "load_average": os.getloadavg()[0], "one_lift": _one_lift()}
    if "--quick" not in argv:
        out["table_cold"] = _table()
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main(sys.argv[1:])
