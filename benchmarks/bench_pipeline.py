"""Benchmark of ``reedsim run`` on the default case: cold stage cache, then warm after a
speed change, report included; wall time of the whole command (process start, imports,
report) and the per-stage times of its provenance.

Run: ``python benchmarks/bench_pipeline.py [--repeats N]``; prints one JSON object.
Timings are the minimum over repeats (the machine is shared; all runs are listed too).

* ``cold``: an empty stage cache (``--cache`` a new folder); the refrigerant property tables
  of ``rom`` come from the user's cache, as they do after any first use of reedsim.
* ``warm``: the same stage cache, the case changed in ``speed_hz`` only (a new speed for
  every repeat, so the cycle, the entitlement and the report are always recomputed).
* ``first_ever`` (once): also the property tables cold (``REEDSIM_CACHE_DIR`` empty).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from reedsim.case import default_case_text

TARGETS_S = {"cold": 60.0, "warm_after_speed_change": 5.0}


def _case(folder: Path, speed_hz: float) -> Path:
    text = re.sub(r"(?m)^speed_hz = [0-9.]+", f"speed_hz = {speed_hz!r}", default_case_text())
    path = folder / f"case_{speed_hz:g}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _run(case: Path, out: Path, cache: Path, env=None) -> dict:
    argv = [sys.executable, "-m", "reedsim.cli", "run", str(case), "--out", str(out),
            "--cache", str(cache), "--quiet"]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, env=env, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"reedsim run failed: {proc.stderr}")
    res = json.loads((out / "results.json").read_text())
    stages = {s["name"]: {"seconds": round(s["seconds"], 3), "cache": s["cache"]}
              for s in res["provenance"]["stages"]}
    return {"wall_s": round(wall, 3), "in_process_s": round(res["provenance"]["total_seconds"], 3),
            "stages": stages, "eer_btu_per_wh": res["summary"]["eer_btu_per_wh"]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-first-ever", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cold, warm = [], []
        for r in range(args.repeats):
            cache = tmp / f"stages-{r}"
            cold.append(_run(_case(tmp, 50.0), tmp / f"out-cold-{r}", cache))
            warm.append(_run(_case(tmp, 48.0 - r), tmp / f"out-warm-{r}", cache))
        first = None
        if not args.no_first_ever:
            env = {**os.environ, "REEDSIM_CACHE_DIR": str(tmp / "empty-user-cache")}
            first = _run(_case(tmp, 50.0), tmp / "out-first", tmp / "stages-first", env=env)
    best_cold = min(cold, key=lambda x: x["wall_s"])
    best_warm = min(warm, key=lambda x: x["wall_s"])
    report = {
        "benchmark": "reedsim run, default case (both routes, entitlement, report with figures)",
        "machine_load_1min": os.getloadavg()[0],
        "cpu_count": os.cpu_count(),
        "cold_wall_s": best_cold["wall_s"],
        "warm_after_speed_change_wall_s": best_warm["wall_s"],
        "targets_s": TARGETS_S,
        "meets_targets": {"cold": best_cold["wall_s"] <= TARGETS_S["cold"],
                          "warm_after_speed_change":
                              best_warm["wall_s"] <= TARGETS_S["warm_after_speed_change"]},
        "cold_best": best_cold,
        "warm_best": best_warm,
        "cold_all_wall_s": [c["wall_s"] for c in cold],
        "warm_all_wall_s": [w["wall_s"] for w in warm],
        "first_ever": first,
    }
    sys.stdout.write(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
