"""Benchmark of the cycle simulator (issue 2). Prints one JSON object.

Figures: wall time of a run to periodic steady state on the default case (real and ideal gas;
median and min of repeats, warm: tables and compiled kernels cached), the cycles it takes, the
one-time costs (CoolProp table build into an empty cache; numba compilation into an empty
cache, in a subprocess), and the warm CLI wall time (``reedsim cycle --json``, process start
to output, entitlement included). Targets on one core: real gas <= 0.5 s, ideal gas <= 0.2 s,
warm CLI <= 1.5 s.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def _time(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return out, min(times), statistics.median(times)


def _subprocess_seconds(code, env=None):
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def main() -> None:
    from reedsim import case as casemod
    from reedsim.pipeline import build
    from rom.cycle import simulate

    case = casemod.load()
    figures = {}
    for kind in ("real", "ideal"):
        inputs = build.cycle_inputs(case.replace({"cylinder.gas_model": kind}))
        simulate(inputs)  # warm the compiled kernels
        result, best, med = _time(lambda inputs=inputs: simulate(inputs))
        figures[f"{kind}_gas_run_s_min"] = best
        figures[f"{kind}_gas_run_s_median"] = med
        figures[f"{kind}_gas_cycles_to_converge"] = result.cycles_to_converge
        figures[f"{kind}_gas_steps_per_cycle"] = result.counters["steps"]
        figures[f"{kind}_gas_eer_btu_per_wh"] = result.eer_btu_per_wh
    inputs = build.cycle_inputs(case)
    result = simulate(inputs)
    from rom.cycle import entitlement

    _e, best, _m = _time(lambda: entitlement(result), repeat=2)
    figures["entitlement_four_reruns_s_min"] = best

    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, REEDSIM_CACHE_DIR=tmp)
        code = ("from reedsim import case, build; build.gas_from_case(case.load())")
        figures["one_time_property_table_build_s"] = _subprocess_seconds(code, env)
        env_numba = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        code = ("from reedsim import case, build; from rom.cycle import simulate; "
                "simulate(build.cycle_inputs(case.load()))")
        figures["one_time_numba_compile_and_run_s"] = _subprocess_seconds(code, env_numba)
    figures["import_reedsim_build_s"] = _subprocess_seconds("import reedsim.pipeline.build")
    cli = [sys.executable, "-m", "reedsim.cli", "cycle", "--json"]
    subprocess.run(cli, check=True, stdout=subprocess.DEVNULL)
    times = []
    for _ in range(3):
        t = time.perf_counter()
        subprocess.run(cli, check=True, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    figures["cli_warm_s_min"] = min(times)
    figures["targets"] = {"real_gas_run_s": 0.5, "ideal_gas_run_s": 0.2, "cli_warm_s": 1.5}
    sys.stdout.write(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
