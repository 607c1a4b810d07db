"""Benchmark of the potential (free-streamline) flow backend: time per lift and accuracy.

Run: ``python benchmarks/bench_cfd.py``; prints one JSON object (figures and targets).
Timings are the minimum over repeats (the machine is shared). The Navier-Stokes figures are
in ``benchmarks/bench_cfd_ns.py``.
"""

import json
import math
import time

import cfd.potential as pot
from cfd import flow_table
from cfd.canonical import borda_mouthpiece, slot_in_channel, von_mises_slot_cc
from geometry.sections import flow_section

D, W, S = 6.5e-3, 9e-3, 5e-4  # default suction valve


def _cc(section):
    sol = pot.solve_section(section)
    return sol.jet_width * sol.half_factor / section.lift_m


def _best(fn, repeats=3, clock=time.perf_counter):
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return min(times)


def _axisymmetric():
    """Axisymmetric free streamline (cfd.free_streamline_axi): CPU seconds per lift (min of
    2) and the canonical checks."""
    import os

    from cfd.free_streamline_axi import borda_tube, plane_wall_orifice, solve_axisymmetric

    cpu = {}
    cd = {}
    for h in (0.045 * D, 0.1 * D, 0.4 * D):
        sec = flow_section("axisymmetric", lift_m=h, port_diameter_m=D, reed_width_m=W,
                           seat_land_width_m=S)
        cpu[f"{h / D:.3f} d"] = _best(lambda sec=sec: pot.solve(sec), repeats=2,
                                      clock=time.process_time)
        info = pot.solve(sec, fields=False).info
        cd[f"{h * 1e3:.3g} mm"] = {"cd_port": info["cd_port"], "cf": info["cf"]}
    orifice = solve_axisymmetric(plane_wall_orifice(), resolution=2.0, tolerance=1e-5)
    borda = solve_axisymmetric(borda_tube(), resolution=2.0, tolerance=1e-5,
                               max_iterations=80)
    cc_borda = 2.0 * borda.flow / 1.05**2
    return {
        "cpu_seconds_per_lift": cpu,
        "default_tables": _axisymmetric_tables(),
        "load_average_1min": os.getloadavg()[0],
        "default_suction_valve": cd,
        "orifice_cc_reservoir_8": 2.0 * orifice.flow,
        "borda_cc_rel_error_vs_momentum": cc_borda / (0.5 + 0.5 * cc_borda**2 * (1.05 / 8.0)
                                                      ** 2) - 1.0,
    }


def _axisymmetric_tables():
    """Both default valves' whole tables on the axisymmetric section (flow_table with
    ``opt_in_section``) against planar + 2D -> 3D rule: CPU seconds per lift (min of 2 table
    solves), iterations, Cd and Cf per lift."""
    out = {}
    for valve, d, w, stop in (("suction", D, W, None), ("discharge", 4.5e-3, 6.5e-3, 1e-3)):
        kw = dict(port_diameter_m=d, reed_width_m=w, seat_land_width_m=S, stop_lift_m=stop)
        tables = []
        cpu = _best(lambda kw=kw, tables=tables: tables.append(flow_table(
            "potential", section="axisymmetric", opt_in_section=True, **kw)), repeats=2,
            clock=time.process_time)
        axi = tables[-1]
        planar = flow_table("potential", section="planar", **kw)
        out[valve] = {
            "cpu_seconds_per_lift": cpu / (len(axi.lift_m) - 1),
            "lift_mm": [round(x * 1e3, 4) for x in axi.lift_m[1:]],
            "iterations": [row["iterations"] for row in axi.info],
            "cd_axisymmetric": [round(x, 5) for x in axi.cd[1:]],
            "cd_planar_rule": [round(x, 5) for x in planar.cd[1:]],
            "cf_axisymmetric": [round(x, 5) for x in axi.cf[1:]],
            "cf_axisymmetric_pressure_integral": [
                round(row["force_area_pressure_m2"] / axi.port_area_m2, 5) for row in axi.info],
            "cf_planar_rule": [round(x, 5) for x in planar.cf[1:]],
        }
    return out


def main():
    kirchhoff = math.pi / (math.pi + 2.0)
    lifts = [0.005 * D, 0.05 * D, 0.4 * D]
    cold = {f"{h / D:.3f} d": _best(lambda h=h: pot.solve(flow_section(
        "planar", lift_m=h, port_diameter_m=D, reed_width_m=W, seat_land_width_m=S)))
        for h in lifts}
    table_time = _best(lambda: flow_table("potential", port_diameter_m=D, reed_width_m=W,
                                          seat_land_width_m=S, section="planar",
                                          lift_count=10), repeats=2)
    small = pot.solve(flow_section("planar", lift_m=0.005 * D, port_diameter_m=D,
                                   reed_width_m=W, seat_land_width_m=S)).info
    wide = flow_section("planar", lift_m=2 * D, port_diameter_m=D, reed_width_m=10 * D,
                        seat_land_width_m=S)
    large = pot.solve(wide)
    result = {
        "backend": "potential",
        "seconds_per_lift_cold": cold,
        "seconds_per_lift_table_10": table_time / 9.0,
        "target_seconds_per_lift": 1.0,
        "slot_infinite_wall_cc_rel_error": _cc(slot_in_channel(0.005)) / kirchhoff - 1.0,
        "borda_cc_rel_error": _cc(borda_mouthpiece()) / 0.5 - 1.0,
        "von_mises_n0.5_cc_rel_error": _cc(slot_in_channel(0.5)) / von_mises_slot_cc(0.5) - 1.0,
        "target_rel_error": 5e-3,
        "reed_small_lift_cd_curtain_rel_error_h_d_0.005": small["cd_curtain_2d"] / kirchhoff
        - 1.0,
        "reed_large_lift_cd_port_h_2d_w_10d": large.effective_flow_area / wide.port_width_m,
        "reed_large_lift_force_over_flow_area": large.effective_force_area
        / large.effective_flow_area,
        "reed_force_pressure_vs_momentum_rel": small["force_pressure_along_inlet"]
        / small["force_momentum_along_inlet"] - 1.0,
        "unknowns_reed": small["unknowns"],
        "axisymmetric": _axisymmetric(),
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
