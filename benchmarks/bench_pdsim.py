"""reedsim against PDSim's reciprocating-compressor example: solve time and results (issue 16).

Run: ``python benchmarks/bench_pdsim.py [--pdsim-python PY] [--no-leakage] [--repeats R]
[--stored]``. Prints one JSON object.

PDSim (github.com/ibell/pdsim) runs in its own interpreter, ``--pdsim-python`` or
``$PDSIM_PYTHON`` (default: this one): ``benchmarks/pdsim/run_pdsim_recip.py`` builds its
example ``examples/recip_compressor.py`` unchanged and solves it to its periodic steady state
(RK45, its tolerances 0.03). reedsim solves the same compressor,
``benchmarks/pdsim/recip_case.toml``, from a cold start to its periodic steady state
(``rom.cycle.simulate``, periodic tolerance 1e-4), min CPU over ``repeats``. Both times are
CPU seconds (user + system) of the solve alone, measured in the same run. When no interpreter
has PDSim, the benchmark says so and exits 0 (CI does not install PDSim); ``--stored``
compares with the PDSim results recorded in ``benchmarks/pdsim/pdsim_results.json``
instead (their CPU times come from another run: the ratio is then only indicative).

``--no-leakage`` leaves out the piston leakage on both sides (PDSim: no leakage flow path;
reedsim: piston_gap_m = 0): the two leakage models differ most (docs/studies.md "PDSim
comparison"), so this isolates the valves and the cylinder.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent / "pdsim"
CASE = HERE / "recip_case.toml"
STORED = HERE / "pdsim_results.json"
TARGET_RATIO = 500.0
TARGET_MASS_FLOW_PERCENT = 3.0


def _pdsim(python: str, *, leakage: bool) -> dict | None:
    """PDSim's result, or None when ``python`` has no PDSim."""
    probe = subprocess.run([python, "-c", "import PDSim.recip.core"], capture_output=True,
                           cwd="/", check=False)
    if probe.returncode != 0:
        return None
    argv = [python, str(HERE / "run_pdsim_recip.py")] + ([] if leakage else ["--no-leakage"])
    # run outside the source tree: a PDSim checkout in the working folder would shadow the
    # installed, compiled package
    proc = subprocess.run(argv, capture_output=True, text=True, cwd="/", check=False)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("PDSIM_RESULT ")]
    if proc.returncode != 0 or not lines:
        raise SystemExit(f"PDSim run failed (exit {proc.returncode}): {proc.stderr[-2000:]}")
    return json.loads(lines[-1].removeprefix("PDSIM_RESULT "))


def _reedsim(*, leakage: bool, repeats: int) -> dict:
    """reedsim's cold-start periodic solve of the case: min CPU, and its figures."""
    from reedsim import case as casemod
    from reedsim.pipeline import build
    from rom.cycle import simulate

    case = casemod.load(CASE)
    if not leakage:
        case = case.replace({"cylinder.piston_gap_m": 0.0})
    inputs = build.cycle_inputs(case)
    simulate(inputs)  # compiled kernels and property tables loaded
    cpu, wall = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        result = simulate(inputs)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
    perf = result.performance
    figures = {"mass_flow_kg_s": perf.mass_flow_kg_s, "indicated_power_w": perf.indicated_power_w,
               "volumetric_efficiency": perf.volumetric_efficiency,
               "piston_leakage_kg_s": perf.piston_leakage_kg_s,
               "suction_valve_inlet_temperature_k": perf.cylinder_inlet_temperature_k,
               "suction_peak_lift_m": result.suction.peak_lift_m,
               "discharge_peak_lift_m": result.discharge.peak_lift_m,
               "max_cylinder_pressure_pa": result.pressure_pa.max(),
               "suction_pressure_pa": perf.suction_pressure_pa,
               "discharge_pressure_pa": perf.discharge_pressure_pa}
    return {"cpu_s": min(cpu), "wall_s": min(wall), "leakage": leakage,
            "cycles_to_converge": int(result.cycles_to_converge),
            **{k: float(v) for k, v in figures.items()}}


def _compare(pd: dict, rs: dict) -> dict:
    def pct(key):
        return 100.0 * (rs[key] / pd[key] - 1.0)

    out = {f"{k}_difference_percent": pct(k)
           for k in ("mass_flow_kg_s", "indicated_power_w", "volumetric_efficiency",
                     "suction_peak_lift_m", "discharge_peak_lift_m",
                     "max_cylinder_pressure_pa")}
    out["suction_pressure_difference_percent"] = pct("suction_pressure_pa")
    out["discharge_pressure_difference_percent"] = pct("discharge_pressure_pa")
    out["cpu_time_ratio"] = pd["cpu_s"] / rs["cpu_s"]
    out = {k: float(v) for k, v in out.items()}
    out["meets_ratio_target"] = bool(out["cpu_time_ratio"] >= TARGET_RATIO)
    out["meets_mass_flow_target"] = bool(abs(out["mass_flow_kg_s_difference_percent"])
                                         <= TARGET_MASS_FLOW_PERCENT)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pdsim-python", default=os.environ.get("PDSIM_PYTHON", sys.executable))
    ap.add_argument("--no-leakage", action="store_true")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--stored", action="store_true",
                    help="compare with benchmarks/pdsim/pdsim_results.json, not a new run")
    args = ap.parse_args(argv)
    leakage = not args.no_leakage
    report = {"benchmark": "issue 16: periodic solve against PDSim's recip example",
              "load_average_start": os.getloadavg(), "cpu_count": os.cpu_count(),
              "targets": {"cpu_time_ratio_min": TARGET_RATIO,
                          "mass_flow_difference_percent_max": TARGET_MASS_FLOW_PERCENT}}
    if args.stored:
        stored = json.loads(STORED.read_text(encoding="utf-8"))
        pd = stored["with_leakage" if leakage else "no_leakage"]
        report["pdsim_source"] = f"stored: {STORED.name} ({stored['note']})"
    else:
        pd = _pdsim(args.pdsim_python, leakage=leakage)
        if pd is None:
            report["skipped"] = (f"PDSim is not installed for {args.pdsim_python} (build it from "
                                 "github.com/ibell/pdsim and give --pdsim-python, or use "
                                 "--stored)")
            sys.stdout.write(json.dumps(report, indent=2) + "\n")
            return 0
        report["pdsim_source"] = f"run now with {args.pdsim_python}"
    rs = _reedsim(leakage=leakage, repeats=args.repeats)
    report.update({"pdsim": pd, "reedsim": rs, "comparison": _compare(pd, rs),
                   "load_average_end": os.getloadavg()})
    sys.stdout.write(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
