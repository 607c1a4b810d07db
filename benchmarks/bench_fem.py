"""Benchmark of the plate FEM on the default case's suction reed (and the discharge reed).

Target (issue 4): the first 6 modes converged to 0.1 % in <= 1 s on one core (assembly plus
eigensolve, whichever element gets there first). "Converged" extrapolates Argyris on the three
finest meshes to zero area deficit: once Argyris has converged on a mesh, what is left is the
polygonal approximation of the round tip, and the frequencies are linear in the missing area
(f = f_inf + C (1 - A_mesh / A_exact), fitted per mode; the fit residual is reported).
Times are the minimum of repeated ``solve_modes`` calls (assembly,
clamp, eigensolve, port referral, statics, stress sampling; meshing reported apart), with the
BLAS thread pools pinned to one thread.

Run: ``python benchmarks/bench_fem.py [--quick]``; prints one JSON object.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

TARGET_RTOL = 1e-3
TARGET_TIME_S = 1.0
N_MODES = 6

REEDS = {
    "suction_valve": dict(free_length_m=0.020, width_m=0.009, thickness_m=0.15e-3,
                          port=((0.0155, 0.0), 0.0065, 0.0005)),
    "discharge_valve": dict(free_length_m=0.013, width_m=0.0065, thickness_m=0.20e-3,
                            port=((0.010, 0.0), 0.0040, 0.0005)),
}
STEEL = dict(youngs_modulus_pa=2.06e11, poisson_ratio=0.30, density_kg_m3=7850.0)
#: (element_size_mm, refined_size_mm) per element
SWEEP_MM = {"argyris": ((4.0, 2.0), (2.0, 1.0), (2.0, 0.5), (1.0, 0.5), (1.0, 0.35),
                        (0.75, 0.375), (0.5, 0.25)),
            "morley": ((1.0, 0.5), (0.5, 0.25), (0.35, 0.175), (0.25, 0.125))}
REFERENCE_MM = ((0.5, 0.25), (0.35, 0.175), (0.25, 0.125))  # Argyris, for the converged values


def _geometry(reed):
    from geometry import Port, reed_geometry

    center, d, land = reed["port"]
    return reed_geometry("tongue", free_length_m=reed["free_length_m"], width_m=reed["width_m"],
                         thickness_m=reed["thickness_m"],
                         port=Port(center_m=center, diameter_m=d, seat_land_width_m=land))


def _mesh(geometry, sizes_mm):
    from geometry import mesh_reed

    t0 = time.perf_counter()
    mesh = mesh_reed(geometry, element_size_m=sizes_mm[0] * 1e-3,
                     refined_size_m=sizes_mm[1] * 1e-3)
    return mesh, time.perf_counter() - t0


def _deficit(mesh):
    return 1.0 - mesh.area_m2 / mesh.geometry.area_m2


def _solve(mesh, element, repeats):
    from fem import solve_modes

    best, model = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        model = solve_modes(mesh, n_modes=N_MODES, element=element, **STEEL)
        best = min(best, time.perf_counter() - t0)
    return model, best


def _reference(geometry):
    meshes = [_mesh(geometry, s)[0] for s in REFERENCE_MM]
    freqs = np.array([_solve(m, "argyris", 1)[0].frequencies_hz for m in meshes])
    deficit = np.array([_deficit(m) for m in meshes])
    A = np.column_stack([np.ones_like(deficit), deficit])
    coef = np.linalg.lstsq(A, freqs, rcond=None)[0]
    residual = np.abs(A @ coef / freqs - 1).max()
    slope = coef[1] / coef[0]  # relative frequency change per unit area deficit
    return coef[0], residual, slope


def run(quick: bool) -> dict:
    repeats = 3 if quick else 5
    out = {"target": {"modes": N_MODES, "rtol": TARGET_RTOL, "time_s": TARGET_TIME_S},
           "one_core": True, "reeds": {}}
    for name, reed in REEDS.items():
        if quick and name != "suction_valve":
            continue
        geometry = _geometry(reed)
        f_ref, ref_residual, slope = _reference(geometry)
        rows = []
        for element, sizes in SWEEP_MM.items():
            for size in sizes:
                mesh, t_mesh = _mesh(geometry, size)
                model, t = _solve(mesh, element, repeats)
                err = model.frequencies_hz / f_ref - 1
                rows.append({"element": element, "element_size_mm": size[0],
                             "refined_size_mm": size[1], "triangles": int(len(mesh.triangles)),
                             "area_deficit": float(f"{_deficit(mesh):.3g}"),
                             "ndofs": model.ndofs, "time_s": round(t, 4),
                             "mesh_time_s": round(t_mesh, 4),
                             "rel_error": [float(f"{e:.3g}") for e in err],
                             "max_abs_rel_error": float(f"{np.abs(err).max():.3g}")})
        ok = [r for r in rows if r["max_abs_rel_error"] <= TARGET_RTOL]
        fastest = min(ok, key=lambda r: r["time_s"]) if ok else None
        rates = {}
        for element in SWEEP_MM:
            rs = [r for r in rows if r["element"] == element]
            h = np.array([r["refined_size_mm"] for r in rs])
            e = np.array([r["max_abs_rel_error"] for r in rs])
            rates[element] = round(float(np.polyfit(np.log(h), np.log(e), 1)[0]), 2)
        out["reeds"][name] = {
            "reference_frequencies_hz": [round(float(f), 3) for f in f_ref],
            "reference_fit_residual_rel": float(f"{ref_residual:.2g}"),
            "frequency_change_per_area_deficit": [round(float(v), 3) for v in slope],
            "runs": rows, "observed_rate_max_error_vs_refined_size": rates,
            "fastest_within_target": fastest,
            "meets_target": bool(fastest and fastest["time_s"] <= TARGET_TIME_S),
        }
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="suction reed only, 3 repeats")
    args = parser.parse_args(argv)
    sys.stdout.write(json.dumps(run(args.quick), indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
