"""Benchmark of the Navier-Stokes flow backend (cfd.navier_stokes); prints one JSON object.

Target (issue 5): <= 30 s per lift at Re 500 with A_ef mesh-converged to 1 %, on one core,
with Re and the number of unknowns. Geometry: the default suction valve (d = 6.5 mm,
W = 9 mm, s = 0.5 mm), axisymmetric section (the one the cycle prefers). Mesh convergence:
the default mesh against one twice as fine in every direction (resolution x 2). Also the
potential-vs-Navier-Stokes difference on the planar section at the highest Re reached.

Run: python benchmarks/bench_cfd_ns.py [--quick]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

D, W, S = 6.5e-3, 9e-3, 5e-4
RE = 500.0
TARGET_S = 30.0


def _solve(kind, lift_over_d, re, resolution=None):
    from cfd.navier_stokes import MeshSettings, solve_section
    from geometry.sections import flow_section

    sec = flow_section(kind, lift_m=lift_over_d * D, port_diameter_m=D, reed_width_m=W,
                       seat_land_width_m=S)
    mesh = MeshSettings() if resolution is None else MeshSettings(resolution=resolution)
    t0 = time.perf_counter()
    res = solve_section(sec, reynolds_number=re, mesh=mesh)
    return res, time.perf_counter() - t0


def _lift_row(lift_over_d, repeats):
    from cfd.errors import FlowConvergenceError

    times, res = [], None
    for _ in range(repeats):
        try:
            res, dt = _solve("axisymmetric", lift_over_d, RE)
        except FlowConvergenceError as exc:
            return {"lift_over_d": lift_over_d, "converged": False, "error": str(exc),
                    "reynolds_number_reached": getattr(exc, "reynolds_number_reached", None)}
        times.append(dt)
    return {"lift_over_d": lift_over_d, "lift_m": lift_over_d * D, "converged": True,
            "reynolds_number": RE, "seconds_min": min(times), "seconds_all": times,
            "n_unknowns": res.n_unknowns, "n_triangles": res.n_triangles,
            "mesh_resolution": res.mesh_resolution, "newton_iterations": res.newton_iterations,
            "cd_port": res.cd_port, "cf": res.cf,
            "cf_momentum_balance": res.force_area_momentum_m2 / res.port_area_m2}


def _convergence(lift_over_d):
    from cfd.navier_stokes import MeshSettings

    base, _ = _solve("axisymmetric", lift_over_d, RE)
    fine, dt = _solve("axisymmetric", lift_over_d, RE, MeshSettings().resolution * 2.0)
    return {"lift_over_d": lift_over_d, "a_ef_default_m2": base.effective_flow_area_m2,
            "a_ef_fine_m2": fine.effective_flow_area_m2,
            "relative_difference": abs(base.effective_flow_area_m2 / fine.effective_flow_area_m2
                                       - 1.0),
            "n_unknowns_default": base.n_unknowns, "n_unknowns_fine": fine.n_unknowns,
            "seconds_fine": dt}


def _potential_vs_ns(lift_over_d):
    from cfd.errors import FlowConvergenceError
    from cfd.registry import get_backend
    from geometry.sections import flow_section

    sec = flow_section("planar", lift_m=lift_over_d * D, port_diameter_m=D, reed_width_m=W,
                       seat_land_width_m=S)
    pot = get_backend("potential").solve(sec, fields=False)
    for re in (RE, 300.0, 200.0, 100.0):
        try:
            ns = get_backend("navier_stokes").solve(sec, reynolds_number=re, fields=False)
        except FlowConvergenceError:
            continue
        return {"lift_over_d": lift_over_d, "reynolds_number": re,
                "a_ef_ratio_ns_over_potential": ns.effective_flow_area / pot.effective_flow_area,
                "a_fe_ratio_ns_over_potential":
                    ns.effective_force_area / pot.effective_force_area}
    return {"lift_over_d": lift_over_d, "reynolds_number": None}


def main(argv) -> int:
    quick = "--quick" in argv
    # 0.4 d / 9: the smallest lift of the default table (default_lifts), where the steady
    # branch folds before Re 500 (docs/cfd.md, "Limits")
    lifts = (0.1,) if quick else (0.4 / 9.0, 0.05, 0.1, 0.2, 0.4)
    rows = [_lift_row(x, 1 if quick else 2) for x in lifts]
    conv = _convergence(0.1)
    ok = [r for r in rows if r["converged"]]
    worst = max((r["seconds_min"] for r in ok), default=float("nan"))
    out = {
        "benchmark": "cfd navier_stokes backend, axisymmetric default suction valve",
        "reynolds_number": RE, "cores": 1,
        "lifts": rows,
        "mesh_convergence": conv,
        "potential_vs_navier_stokes_planar": _potential_vs_ns(0.1),
        "figures": {"max_seconds_per_lift": worst,
                    "a_ef_mesh_difference": conv["relative_difference"]},
        "targets": {"max_seconds_per_lift": TARGET_S, "a_ef_mesh_difference": 0.01},
        "met": {"seconds": bool(worst <= TARGET_S and len(ok) == len(rows)),
                "mesh_convergence": bool(conv["relative_difference"] <= 0.01)},
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
