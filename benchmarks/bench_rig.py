"""Benchmark of the pressure-pulse rig: 1 s of 8 Hz pulses, and one identification.

Run as ``python benchmarks/bench_rig.py``; prints one JSON object. The first call also
compiles (or loads from cache) the numba kernel; that time is reported separately. Times
are the minimum over repeats (the machine is shared).
"""

import json
import time

import numpy as np

from reedsim import case as casemod
from reedsim.pipeline import build
from rom.identify import identify_response
from rom.rig import RigInputs, SlottedDisc, pulse_metrics, simulate_rig

REPEATS = 5


def main():
    case = casemod.load()
    valve = build.valve_from_case(case, "suction")
    inputs = RigInputs(valve, 1.0e4, SlottedDisc(4, 8.0, 0.010, 0.05, 0.006), 2e-5,
                       duration_s=1.0)
    t0 = time.perf_counter()
    res = simulate_rig(inputs)
    first = time.perf_counter() - t0
    sim = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        res = simulate_rig(inputs)
        sim.append(time.perf_counter() - t0)
    sel = (res.time_s > 0.125) & (res.time_s < 0.16)
    rng = np.random.default_rng(0)
    x = res.lift_m[sel] + rng.normal(0, 2e-6, sel.sum())
    ident = identify_response(res.time_s[sel], x)
    fit = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        ident = identify_response(res.time_s[sel], x)
        fit.append(time.perf_counter() - t0)
    pulses = pulse_metrics(res)
    print(json.dumps({
        "rig_simulation_1s_wall_time_s": min(sim),
        "rig_first_call_including_compile_or_cache_load_s": first,
        "rig_steps": res.figures["steps"],
        "rig_samples": int(res.time_s.size),
        "pulses": len(pulses),
        "flutter_frequency_hz": pulses[0]["flutter_frequency_hz"],
        "natural_frequency_hz": valve.modes[0].frequency_hz,
        "identification_wall_time_s": min(fit),
        "identification_samples": ident.samples,
        "identified_frequency_hz": ident.natural_frequency_hz,
        "target_rig_simulation_1s_s": 1.0,
        "target_identification_s": 0.5,
    }, indent=2))


if __name__ == "__main__":
    main()
