"""Issue 16's table: where a user waits. Prints one JSON object with every figure.

Run: ``python benchmarks/bench_speed.py [--quick] [--check] [--scheduler ADDRESS]``.

Each figure has its target, a direction (``max``: at most, ``min``: at least) and ``ratio``,
how far it is from its target (> 1 is worse than the target, whichever the direction).
The machine is shared (and CI's is not quiet either): command figures are the CPU time
(user + system) of the child process, min over repeats, with the wall time beside it; the
sweep's points per second are per CPU second of the thread that runs it (the open clusters'
scheduler threads are this process's too; ``serial_process_cpu_s`` has them, with the mean
``revolutions_per_point``); speed-ups are wall-time ratios
of the same sweep in the same run. ``--check`` exits 1 when a checked figure is more than
2x off its target (``ratio > 2``); figures marked ``"checked": false`` are reported only (the
external scheduler, whose workers someone else configures, and the whole sweep command:
docs/pipeline.md "Performance"). Timings are checked only when the machine was not busy
(1-minute load average below the core count at the start and before the sweeps): beside
other jobs even CPU times grow by half, and two workers cannot have two cores. The sweep
tables (in-process, two local workers, external scheduler) must be identical and have no
failed point, always.

``--quick`` (CI): 100 sweep points, 2 repeats, no empty-cache or first-run ``reedsim run``.
The first run (empty numba cache, property cache and stage cache; an editable install, not
a fresh ``pip install .``) and the empty-cache runs are given as CPU time (user + system,
the compile and drawing child processes included: ``os.wait4`` counts the children the
command waited for) and wall time, the figure a user waits for.
``--no-sweep``: the command figures only (with the empty-cache runs unless ``--quick``).
Without it the commands also report ``kernel_cold_compile``: the numba kernels compiled into
an empty cache and one default-case ``simulate`` (the kernels' share of the first run).

A warm ``reedsim cycle`` reads its cycle and entitlement from the stage cache (the one the
warm-up run fills) and imports no numba; its figure is checked on CPU time and on wall time.
``run_empty_cache_no_figures`` (reported only) is the same empty-cache run with
``--no-figures``: the difference is what the report's renders cost. ``bytecode_cache`` says
whether the children could write ``.pyc`` files (``PYTHONDONTWRITEBYTECODE`` unset): with it
set every start compiles the sources again (about 0.1-0.3 s per command).
``--scheduler ADDRESS``: also time the sweep on that dask scheduler (its workers) against
the in-process sweep, and check that the two tables are identical.
The two-worker sweep is what ``reedsim sweep --workers 2`` runs (local worker processes forked
from this process, a new pool per sweep, so the pool's start is in the figure).
``sweep_command_2_workers_speedup`` (full runs only, reported): the whole ``reedsim sweep``
command with ``--workers 1`` against ``--workers 2``, start-up and study folder included.
``sweep_2_workers_cpu_speedup`` (and ``sweep_external_scheduler_cpu_speedup``): the
in-process sweep's CPU over the busiest worker's CPU in the fastest run; on a machine whose
other jobs hold the cores this is the speed-up two free cores would give (reported only).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {  # figure: (target, direction, unit, checked in CI)
    "cli_version_cpu_s": (0.3, "max", "s", True),
    "cli_help_cpu_s": (0.3, "max", "s", True),
    "cycle_warm_cpu_s": (1.0, "max", "s", True),    # cached cycle, no numba: 0.4-0.5 s
    "cycle_warm_wall_s": (1.0, "max", "s", True),   # the figure (wall)
    "run_warm_cpu_s": (2.0, "max", "s", True),
    # within 2x since the report draws without VTK (9.9-12 s CPU, 0.32 GB at load 7-9)
    "run_empty_cache_cpu_s": (10.0, "max", "s", True),
    # the figures are wall times (what the user waits for); since session 6 the
    # kernels compile and the valve figures are drawn in a second process beside the
    # stages, so wall < CPU on two free cores (CPU includes those children)
    "run_empty_cache_wall_s": (10.0, "max", "s", True),
    "run_first_after_install_cpu_s": (20.0, "max", "s", True),
    "run_first_after_install_wall_s": (20.0, "max", "s", True),
    "run_empty_cache_peak_memory_gb": (0.4, "max", "GB", True),
    # session 8, quiet machine: 65.8-72.6 (400 points); checked since: the 2x rule fails it
    # below 30
    "sweep_1_worker_points_per_cpu_s": (60.0, "min", "points/s", True),
    # local worker processes forked warm (session 8): 1.84-1.89x on 400 points, 1.82x on the
    # quick 100 (a LocalCluster gave 0.5-0.9x there); fails below 0.9x
    "sweep_2_workers_speedup": (1.8, "min", "x", True),
    # 1.68-1.78x on 400 points (session 8); reported only: the external workers' settings
    # are whoever started them's
    "sweep_external_scheduler_speedup": (1.7, "min", "x", False),
    # the whole `reedsim sweep` command, 1 against 2 workers: its start-up (imports,
    # CoolProp's 3-4 s fluid library, the reference point) runs once, on one core
    "sweep_command_2_workers_speedup": (1.8, "min", "x", False),
}


def _child(argv, env=None, cwd=None) -> dict:
    """Wall time, CPU time (user + system) and peak RSS of one child process."""
    with tempfile.TemporaryFile() as err:  # a file, not a pipe: a chatty child never blocks
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=err)
        _pid, status, ru = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            err.seek(0)
            text = err.read().decode(errors="replace")
            raise SystemExit(f"{' '.join(argv)}: exit {proc.returncode}: {text[-2000:]}")
    return {"wall_s": wall, "cpu_s": ru.ru_utime + ru.ru_stime,
            "peak_memory_gb": ru.ru_maxrss * 1024 / 1e9}


def _best(argv, repeats, env=None) -> dict:
    runs = [_child(argv, env) for _ in range(repeats)]
    return {"cpu_s": min(r["cpu_s"] for r in runs), "wall_s": min(r["wall_s"] for r in runs),
            "peak_memory_gb": max(r["peak_memory_gb"] for r in runs)}


REEDSIM = [sys.executable, "-m", "reedsim.cli"]
COLD_COMPILE = ("from reedsim import case; from reedsim.pipeline import build; "
                "import rom.cycle as C; C.simulate(build.cycle_inputs(case.load()))")


def command_figures(repeats: int, quick: bool) -> dict:
    fig = {}
    fig["cli_version"] = _best(REEDSIM + ["--version"], repeats + 2)
    fig["cli_help"] = _best(REEDSIM + ["--help"], repeats + 2)
    _child(REEDSIM + ["cycle", "--json"])  # fills the numba and property caches
    fig["cycle_warm"] = _best(REEDSIM + ["cycle", "--json"], repeats)
    with tempfile.TemporaryDirectory(prefix="bench-speed-") as tmp:
        tmp = Path(tmp)
        run = REEDSIM + ["run", "--quiet", "--out"]
        cache = ["--cache", str(tmp / "stages")]
        _child(run + [str(tmp / "out0")] + cache)
        fig["run_warm"] = _best(run + [str(tmp / "out1")] + cache, repeats)
        # where a warm run's time goes (wall seconds per stage, from its provenance; the
        # rest is start-up: imports, the case, the command line)
        results = json.loads((tmp / "out1" / "results.json").read_text(encoding="utf-8"))
        fig["run_warm"]["stage_wall_s"] = {
            st["name"]: round(st["seconds"], 3) for st in results["provenance"]["stages"]}
        fig["run_warm"]["stage_cache"] = {
            st["name"]: st["cache"] for st in results["provenance"]["stages"]}
        if not quick:
            empty = [_child(run + [str(tmp / f"out-e{i}"), "--cache", str(tmp / f"st{i}")])
                     for i in range(repeats)]
            fig["run_empty_cache"] = {k: min(e[k] for e in empty) for k in ("cpu_s", "wall_s")}
            fig["run_empty_cache"]["peak_memory_gb"] = min(e["peak_memory_gb"] for e in empty)
            bare = [_child(run + [str(tmp / f"out-n{i}"), "--cache", str(tmp / f"sn{i}"),
                                  "--no-figures"]) for i in range(repeats)]
            fig["run_empty_cache_no_figures"] = {
                k: min(e[k] for e in bare) for k in ("cpu_s", "wall_s", "peak_memory_gb")}
            # what the report's figures cost (CPU, the same runs' minima)
            fig["run_empty_cache"]["figures_cpu_s"] = (
                fig["run_empty_cache"]["cpu_s"] - fig["run_empty_cache_no_figures"]["cpu_s"])
            env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp / "numba"),
                       REEDSIM_CACHE_DIR=str(tmp / "user-cache"))
            fig["run_first_after_install"] = _child(
                run + [str(tmp / "out-first"), "--cache", str(tmp / "st-first")], env)
            # the kernels' share of it: compile into an empty numba cache and one simulate,
            # property tables warm (reported only; docs/pipeline.md "Kernel compile time")
            fig["kernel_cold_compile"] = _child(
                [sys.executable, "-c", COLD_COMPILE],
                dict(os.environ, NUMBA_CACHE_DIR=str(tmp / "numba-cold")))
    return fig


def _sweep_vary(n: int) -> list[str]:
    """The ``--vary`` texts of the benchmark's ratio grid of about ``n`` points."""
    a = max(2, int(round(n ** 0.5)))
    return [f"suction_valve.mass_ratio=0.8:1.6:{a}",
            f"discharge_valve.stiffness_ratio=0.8:2.0:{max(2, n // a)}"]


def _sweep_params(n: int):
    from reedsim.studies.parameters import parse_sweep

    return [parse_sweep(v) for v in _sweep_vary(n)]


def _table_text(table) -> str:
    return json.dumps([o.row for o in table.outcomes], sort_keys=True)


def sweep_figures(points: int, repeats: int, scheduler: str | None) -> dict:
    from reedsim import case as casemod
    from reedsim.studies.execute import DaskExecutor, SerialExecutor, make_executor
    from reedsim.studies.study import Study
    from reedsim.studies.sweep import run_sweep

    load_before = os.getloadavg()[0]
    case = casemod.load()
    params = _sweep_params(points)
    n = len(params[0].values) * len(params[1].values)
    # "workers2": what `reedsim sweep --workers 2` runs (local worker processes, forked from
    # this process): a new pool for every sweep, so its start is in the figure, as a user
    # waits for it; "external": a dask scheduler and its workers, started beforehand
    execs = {"serial": SerialExecutor, "workers2": lambda: make_executor(workers=2)}
    if scheduler:
        external = DaskExecutor(address=scheduler)
        execs["external"] = lambda: external
    wall = {k: float("inf") for k in execs}
    # the in-process sweep's CPU is this thread's (the process's is reported beside it)
    cpu_serial, cpu_serial_process = float("inf"), float("inf")
    worker_cpu = {}   # the busiest worker's CPU seconds, from the fastest run
    tables = {}
    try:
        run_sweep(Study(case), _sweep_params(8))  # warm-up: numba load, gas tables
        if scheduler:
            run_sweep(Study(case, executor=external), _sweep_params(8))  # worker start
        for _ in range(repeats):  # interleaved: every executor sees the same machine load
            for name, make in execs.items():
                ex = make()
                w0 = _worker_cpu(ex)
                c0, p0, t0 = time.thread_time(), time.process_time(), time.perf_counter()
                tables[name] = run_sweep(Study(case, executor=ex), params)
                elapsed = time.perf_counter() - t0
                if name == "serial":
                    cpu_serial = min(cpu_serial, time.thread_time() - c0)
                    cpu_serial_process = min(cpu_serial_process, time.process_time() - p0)
                elif elapsed < wall[name]:
                    w1 = _worker_cpu(ex)
                    worker_cpu[name] = max(w1[w] - w0.get(w, 0.0) for w in w1)
                wall[name] = min(wall[name], elapsed)
                if name != "external":
                    ex.close()
    finally:
        if scheduler:
            external.close()
    revolutions = [o.row.get("cycles_to_converge") or 0 for o in tables["serial"].outcomes]
    out = {"points": n, "load_average_before": load_before, "serial_wall_s": wall["serial"],
           "serial_cpu_s": cpu_serial, "serial_process_cpu_s": cpu_serial_process,
           "revolutions_per_point": sum(revolutions) / max(len(revolutions), 1),
           "workers_2_wall_s": wall["workers2"],
           "failed_points": sum(t.failed for t in tables.values()),
           "identical_tables": len({_table_text(t) for t in tables.values()}) == 1,
           "sweep_1_worker_points_per_cpu_s": n / cpu_serial,
           "sweep_1_worker_points_per_wall_s": n / wall["serial"],
           "sweep_2_workers_speedup": wall["serial"] / wall["workers2"],
           # in-process CPU over the busiest worker's CPU: the wall-time speed-up two free
           # cores would give (the per-point work is what the workers' CPU is)
           "sweep_2_workers_cpu_speedup": cpu_serial / worker_cpu["workers2"]}
    if scheduler:
        out["external_wall_s"] = wall["external"]
        out["sweep_external_scheduler_speedup"] = wall["serial"] / wall["external"]
        out["sweep_external_scheduler_cpu_speedup"] = cpu_serial / worker_cpu["external"]
    return out


def _worker_cpu(ex) -> dict:
    """CPU seconds (user + system) of each worker process of ``ex`` so far."""
    if hasattr(ex, "client"):   # dask: asked of every worker
        return ex.client.run(time.process_time)
    import psutil  # a dependency of dask.distributed

    out = {}
    for pid in getattr(ex, "worker_pids", list)():
        try:
            t = psutil.Process(pid).cpu_times()
        except psutil.Error:   # already gone
            continue
        out[pid] = t.user + t.system
    return out


def cli_sweep_figures(points: int, repeats: int) -> dict:
    """The same sweep as a user runs it, ``reedsim sweep --workers 1`` against
    ``--workers 2``: wall time of the whole command (start-up, the reference point, the
    points, the study folder and its HTML report, no figures), min over ``repeats``."""
    vary = [arg for v in _sweep_vary(points) for arg in ("--vary", v)]
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            for w in (1, 2):
                folder = os.path.join(tmp, f"w{w}-{time.perf_counter_ns()}")
                r = _child([*REEDSIM, "sweep", *vary, "--workers", str(w), "--no-progress",
                            "--no-plots", "--out", folder])
                key = f"workers_{w}"
                if key not in out or r["wall_s"] < out[key]["wall_s"]:
                    out[key] = {"wall_s": r["wall_s"], "cpu_s": r["cpu_s"]}
    out["points"] = math.prod(len(p.values) for p in _sweep_params(points))
    out["speedup"] = out["workers_1"]["wall_s"] / out["workers_2"]["wall_s"]
    return out


def _entry(name: str, value) -> dict:
    target, direction, unit, checked = TARGETS[name]
    if value is None:
        return {"value": None, "target": target, "direction": direction, "unit": unit,
                "checked": False, "ratio": None}
    ratio = value / target if direction == "max" else target / value
    return {"value": value, "target": target, "direction": direction, "unit": unit,
            "checked": checked, "ratio": ratio}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--points", type=int, default=None)
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--no-sweep", action="store_true")
    args = ap.parse_args(argv)
    repeats = args.repeats or (2 if args.quick else 3)
    points = args.points or (100 if args.quick else 400)
    load_start = os.getloadavg()[0]
    raw = command_figures(repeats, args.quick)
    sweep = {"load_average_before": load_start, "failed_points": 0, "identical_tables": True,
             "skipped": True} if args.no_sweep else sweep_figures(points, repeats,
                                                                    args.scheduler)
    values = {f"{k}_cpu_s": v["cpu_s"] for k, v in raw.items()}
    values["cycle_warm_wall_s"] = raw["cycle_warm"]["wall_s"]
    if "run_empty_cache" in raw:
        values["run_empty_cache_peak_memory_gb"] = raw["run_empty_cache"]["peak_memory_gb"]
        values["run_empty_cache_wall_s"] = raw["run_empty_cache"]["wall_s"]
        values["run_first_after_install_wall_s"] = raw["run_first_after_install"]["wall_s"]
    for k in ("sweep_1_worker_points_per_cpu_s", "sweep_2_workers_speedup",
              "sweep_external_scheduler_speedup"):
        values[k] = sweep.get(k)
    if not (args.quick or args.no_sweep):
        sweep["command"] = cli_sweep_figures(points, repeats)
        values["sweep_command_2_workers_speedup"] = sweep["command"]["speedup"]
    figures = {name: _entry(name, values.get(name)) for name in TARGETS}
    busy = max(load_start, sweep["load_average_before"]) >= (os.cpu_count() or 1)
    for f in figures.values():
        if busy and f["checked"]:
            f["checked"] = False
            f["not_checked_because"] = "machine busy (1-minute load average >= cores)"
    report = {"benchmark": "issue 16: warm commands, pipeline runs, sweeps",
              "cpu_count": os.cpu_count(), "load_average_1min": os.getloadavg()[0],
              "load_average_start": load_start, "quick": args.quick,
              "bytecode_cache": not os.environ.get("PYTHONDONTWRITEBYTECODE"),
              "figures": figures,
              "commands": raw, "sweep": sweep}
    sys.stdout.write(json.dumps(report, indent=2) + "\n")
    if not args.check:
        return 0
    bad = [f"{k}: {f['value']:.3g} {f['unit']} against {f['direction']} {f['target']} "
           f"({f['ratio']:.2f}x)" for k, f in figures.items()
           if f["checked"] and f["ratio"] is not None and f["ratio"] > 2.0]
    if sweep["failed_points"] or not sweep["identical_tables"]:
        bad.append(f"sweep: {sweep['failed_points']} failed points, identical tables "
                   f"{sweep['identical_tables']}")
    for line in bad:
        sys.stderr.write(f"bench_speed: more than 2x off target: {line}\n")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
