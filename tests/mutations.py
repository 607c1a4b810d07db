"""Mutation check: does the fast test suite notice small deliberate errors in the physics?

``python -m tests.mutations`` copies the sources to a temporary folder, applies one mutation
at a time (a small error of the kind a real change could bring: 2 % in an energy term, 10 %
in the gas force, a sign slip, a unit slip, ...), runs the fast tests of that stage against
the copy and counts the mutation as caught when a test fails. Regression pins (tests marked
``pin``: comparisons with stored numbers of an earlier run) are deselected, as are the
``slow`` tests: a pin catches any change by design and says nothing about which answer is
right, so every mutation must be caught by a physics test (closed form, conservation law,
symmetry, published value). The exit status is non-zero unless every mutation is caught and
the unmutated copy passes the same tests.

Each mutation is (name, file, exact old snippet, new snippet, what it models, tests to run).
A snippet that is not found exactly once in its file is an error (exit 2): when the sources
change, re-target the snippet rather than drop the mutation.

Isolation: every run gets a fresh copy of the tree and its own ``REEDSIM_CACHE_DIR``
(property tables and stage results are keyed by inputs, not code; the suite's conftest also
points it to a session folder). Numba: its on-disk cache checks the time stamp of the file
that defines a kernel but not of the files it imports, so a mutant of a compiled module or of
anything it imports (found by scanning the copy: files with ``njit`` and their project
imports) gets a fresh ``NUMBA_CACHE_DIR``; every other mutant reuses the cache of its worker
slot, which only ever holds kernels compiled from unmutated sources at the same path (saves
the ~16 s compilation per mutant). ``NUMBA_DISABLE_JIT=1`` is not an option: one default
cycle then takes 10 s instead of 0.03 s.

Options: ``--jobs N`` (default 2), ``--only NAME`` (repeatable), ``--list``, ``--keep``
(keep the copies), ``--no-baseline``, ``--timeout S`` per run (default 600).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from queue import Empty, Queue

ROOT = Path(__file__).resolve().parents[1]
MARKERS = "not pin and not slow"
IGNORE = shutil.ignore_patterns(".git", ".venv", "__pycache__", ".cache*", ".pytest_cache",
                                ".ruff_cache", "reedsim-out", "*.egg-info", "build", "dist")

#: the cycle's tests, quick and discriminating first (the run stops at the first failure)
ROM_CYCLE = ("tests/rom/test_flow_and_beam.py", "tests/rom/test_cycle_physics.py",
             "tests/rom/test_ideal_cycle.py", "tests/rom/test_valve_dynamics.py",
             "tests/rom/test_options.py", "tests/rom/test_events_entitlement.py",
             "tests/rom/test_cycle_cli.py")


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str
    old: str
    new: str
    models: str
    tests: tuple[str, ...] = ROM_CYCLE


MUTATIONS: tuple[Mutation, ...] = (
    # ---- rom/cycle.py: figures, periodic steady state, kernel arrays
    Mutation("capacity_2pct", "rom/cycle.py",
             "capacity = mdot * (rating.suction_enthalpy_j_kg",
             "capacity = 1.02 * mdot * (rating.suction_enthalpy_j_kg",
             "2 % error in the cooling capacity (an energy term of the EER)"),
    Mutation("btu_factor", "rom/cycle.py", "BTU_PER_WH = 3.412142", "BTU_PER_WH = 3.6",
             "unit slip in the EER: kJ/h per W instead of Btu/h per W"),
    Mutation("efficiency_twice", "rom/rating.py",
             "return shaft_power / motor_efficiency + motor_constant_loss_w",
             "return shaft_power / motor_efficiency / motor_efficiency + motor_constant_loss_w",
             "motor efficiency applied twice"),
    Mutation("damping_sign", "rom/cycle.py",
             "modes[k, i] = [m.omega_rad_s, m.damping_ratio, m.phi_port, m.gamma_port]",
             "modes[k, i] = [m.omega_rad_s, -m.damping_ratio, m.phi_port, m.gamma_port]",
             "sign slip in the modal damping"),
    Mutation("discharge_backflow_sign", "rom/cycle.py",
             "        m_cycle = q[K.Q_MD_FWD] - q[K.Q_MD_BACK]\n    w_ind = q[K.Q_WORK] * f",
             "        m_cycle = q[K.Q_MD_FWD] + q[K.Q_MD_BACK]\n    w_ind = q[K.Q_WORK] * f",
             "discharge backflow added to the delivered mass instead of subtracted"),
    Mutation("backflow_valve_swapped", "rom/cycle.py",
             "back = q[K.Q_MS_BACK] if k == 0 else q[K.Q_MD_BACK]",
             "back = q[K.Q_MD_BACK] if k == 0 else q[K.Q_MS_BACK]",
             "swapped valve side: each valve reports the other one's backflow"),
    Mutation("max_cycles_off_by_one", "rom/cycle.py",
             "for cycle in range(1, inputs.solver.max_cycles + 1):",
             "for cycle in range(1, inputs.solver.max_cycles):",
             "off-by-one in the periodic-state loop: one revolution fewer than max_cycles"),
    Mutation("quadrature_not_reset", "rom/cycle.py",
             "y_start[oq:] = 0.0", "y_start[oq + 1:] = 0.0",
             "off-by-one in the per-revolution reset: the work integral carries over"),
    # ---- rom/valve.py
    Mutation("restitution_twice", "rom/valve.py",
             "self.seat_restitution, self.stop_restitution,",
             "self.seat_restitution**2, self.stop_restitution**2,",
             "restitution applied twice (e^2 per impact)"),
    Mutation("beam_inertia", "rom/valve.py",
             "inertia = width_m * thickness_m**3 / 12", "inertia = width_m * thickness_m**3 / 6",
             "wrong second moment of area of the beam reed (b h^3 / 6)"),
    Mutation("port_integral_half", "rom/valve.py",
             "cantilever_shape(xs / length) * 2 * r * np.sqrt(1 - s**2)",
             "cantilever_shape(xs / length) * r * np.sqrt(1 - s**2)",
             "half chord in the port integral gamma_port (gas force on the beam mode halved)"),
    # ---- rom/flow.py
    Mutation("force_area_10pct", "rom/flow.py",
             "afe = a_port * (1 + (aef / a_port) ** 2)",
             "afe = 1.1 * a_port * (1 + (aef / a_port) ** 2)",
             "10 % error in the gas force (analytic force area)"),
    Mutation("contraction", "rom/flow.py",
             "CONTRACTION_SHARP_EDGE = np.pi / (np.pi + 2.0)",
             "CONTRACTION_SHARP_EDGE = np.pi / (np.pi + 1.0)",
             "wrong sharp-edge contraction coefficient (Kirchhoff's free jet)"),
    Mutation("series_rule", "rom/flow.py",
             "1 / np.sqrt(1 / np.maximum(curtain, 1e-300) ** 2 + 1 / a_port**2)",
             "1 / (1 / np.maximum(curtain, 1e-300) + 1 / a_port)",
             "orifices in series combined like resistors (1/A) instead of 1/A^2"),
    Mutation("pchip_weights", "rom/flow.py",
             "    w1 = 2 * h[1:] + h[:-1]\n    w2 = h[1:] + 2 * h[:-1]",
             "    w1 = h[1:] + 2 * h[:-1]\n    w2 = 2 * h[1:] + h[:-1]",
             "swapped interval weights of the monotone (PCHIP) slopes on uneven lifts"),
    # ---- rom/properties.py, rom/kinematics.py
    Mutation("molar_mass_unit", "rom/properties.py",
             'CP.PropsSI("GAS_CONSTANT", fluid) / CP.PropsSI("MOLARMASS", fluid)',
             'CP.PropsSI("GAS_CONSTANT", fluid) / (1000 * CP.PropsSI("MOLARMASS", fluid))',
             "unit slip in a property: molar mass in g/mol where kg/mol is meant"),
    Mutation("cv_sign", "rom/properties.py",
             "params[G_CV] = rating.inlet_cp_j_kg_k - rating.gas_constant_j_kg_k",
             "params[G_CV] = rating.inlet_cp_j_kg_k + rating.gas_constant_j_kg_k",
             "sign slip in Mayer's relation cv = cp - R"),
    Mutation("swept_volume", "rom/kinematics.py",
             "return self.piston_area_m2 * self.stroke_m\n",
             "return self.piston_area_m2 * self.stroke_m / 2\n",
             "crank radius used for the stroke in the swept volume"),
    # ---- the numba kernels (rom/_kernels.py, rom/_dynamics.py: the shared valve core)
    Mutation("stream_enthalpy_2pct", "rom/_dynamics.py",
             "return mf, mf * h_a", "return mf, 1.02 * mf * h_a",
             "2 % error in the forward stream enthalpy through the valves"),
    Mutation("gas_force_10pct", "rom/_kernels.py",
             "return x, xd, mf, hf, (a[0] - b[0]) * afe",
             "return x, xd, mf, hf, 1.1 * (a[0] - b[0]) * afe",
             "10 % error in the gas force on the reed"),
    Mutation("wall_heat_coefficient", "rom/_kernels.py",
             "hcoef = 0.053 * kc", "hcoef = 0.0583 * kc",
             "10 % error in the Adair wall heat-transfer coefficient"),
    Mutation("leak_conductance", "rom/_kernels.py",
             "gap**3 / (12.0 * mu", "gap**3 / (6.0 * mu",
             "factor 2 in the laminar piston-leakage conductance"),
    Mutation("choked_ratio", "rom/_dynamics.py",
             "ln_prc = kappa / (kappa - 1.0) * math.log(2.0 / (kappa + 1.0))",
             "ln_prc = 1.0 / (kappa - 1.0) * math.log(2.0 / (kappa + 1.0))",
             "wrong critical pressure ratio of the choked nozzle (density ratio exponent)"),
    # ---- valve life (rom/impacts.py, rom/stiction.py, rom/events.py, issue 15)
    Mutation("impact_stress_hz", "rom/impacts.py",
             "np.abs(qdot) / omega, axis=1)", "np.abs(qdot) / (omega / (2 * np.pi)), axis=1)",
             "unit slip in the impact stress: the amplitude q'/f with f in Hz",
             ("tests/rom/test_impacts.py",)),
    Mutation("impact_state_after_rebound", "rom/_kernels.py",
             "        _log_modal_state(ev, nev, y, o, n, modes.shape[1])\n"
             "    new, kind, speed = contact_event(side, st, y, o, n, modes, vp, k)\n",
             "        pass\n"
             "    new, kind, speed = contact_event(side, st, y, o, n, modes, vp, k)\n"
             "    if nev < ev.shape[0]:\n"
             "        _log_modal_state(ev, nev, y, o, n, modes.shape[1])\n",
             "the impact stress taken from the rebound (restitution applied to it)",
             ("tests/rom/test_impacts.py",)),
    Mutation("squeeze_film_factor_2", "rom/stiction.py",
             "return 1.5 * math.pi * viscosity_pa_s * bracket",
             "return 3.0 * math.pi * viscosity_pa_s * bracket",
             "factor 2 in the squeeze-film coefficient (Reynolds' equation)",
             ("tests/rom/test_impacts.py",)),
    Mutation("film_cap_one_bar", "rom/cycle.py",
             "_valve_rows(v, prescribed[k], traces[k], 720, (ps, pd)[k])",
             "_valve_rows(v, prescribed[k], traces[k], 720, 1e5)",
             "the former hard-coded 1 bar stiction cap", ("tests/rom/test_impacts.py",)),
    Mutation("bounce_not_a_departure", "rom/events.py",
             "_DEPARTURES = (_SEAT_IMPACT, _SEAT_RELEASE)", "_DEPARTURES = (_SEAT_RELEASE,)",
             "seat bounces not counted as openings in the event-log counts",
             ("tests/rom/test_impacts.py",)),
    Mutation("chatter_counted", "rom/impacts.py",
             "counted = sum(not i.chatter for i in impacts)", "counted = len(impacts)",
             "impacts per cycle counting every chatter hop as an impact",
             ("tests/rom/test_impacts.py",)),
    Mutation("angles_from_samples", "rom/cycle.py",
             "closed = closed if counts.close_angle_deg is None else counts.close_angle_deg",
             "closed = closed",
             "the closing angle taken from the output samples, not the located seat arrival",
             ("tests/rom/test_impacts.py",)),
    # ---- rom/rig.py
    Mutation("rig_gas_constant", "rom/rig.py",
             '"air": (287.05, 1.4)', '"air": (292.8, 1.4)',
             "2 % error in the rig gas's gas constant", ("tests/rom/test_rig.py",
                                                         "tests/rom/test_rig_cli.py")),
    # ---- fem/
    Mutation("plate_D_poisson", "fem/solver.py",
             "(12.0 * (1.0 - self.poisson_ratio**2))", "(12.0 * (1.0 - self.poisson_ratio))",
             "wrong plate stiffness D = E h^3 / (12 (1 - nu))", ("tests/fem",)),
    Mutation("plate_twist_term", "fem/assembly.py",
             "[0.0, 0.0, 2.0 * (1.0 - nu)]", "[0.0, 0.0, (1.0 - nu)]",
             "wrong twisting term of the plate strain energy", ("tests/fem",)),
    Mutation("mass_normalisation", "fem/solver.py",
             "phi = (Tf @ vec) / math.sqrt(mu * scale**2)",
             "phi = (Tf @ vec) / math.sqrt(mu * scale)",
             "unit slip in the mass normalisation of the modes", ("tests/fem",)),
    # ---- cfd/
    Mutation("rule_2d_3d", "cfd/table.py",
             "return float(per_depth) * math.pi * port_diameter_m / 2.0",
             "return float(per_depth) * math.pi * port_diameter_m",
             "2D -> 3D rule: full instead of half port perimeter", ("tests/cfd",)),
    Mutation("pardiso_stale_factors", "cfd/navier_stokes_linear.py",
             "            self._pattern = pattern\n        self._call(22, A,",
             "            self._pattern = pattern\n            self._call(22, A,",
             "PARDISO refactorises only when the pattern changes: later Jacobians of a mesh "
             "are solved with the first one's factors",
             ("tests/cfd/test_navier_stokes_linear.py",)),
    Mutation("ns_backflow_sign", "cfd/navier_stokes_assembly.py",
             'local = -beta * np.einsum("en,cen,lcen->le", neg, val, self.phi)',
             'local = beta * np.einsum("en,cen,lcen->le", neg, val, self.phi)',
             "vectorised outlet backflow term with the wrong sign (feeds energy in where fluid "
             "enters)", ("tests/cfd/test_navier_stokes_core.py",)),
    Mutation("ns_convection_jacobian_block", "cfd/navier_stokes_assembly.py",
             "out[:, 1, :, 1] += c1", "out[:, 1, :, 0] += c1",
             "Newton Jacobian: the (u . grad) du term of the second velocity component put in "
             "the wrong block", ("tests/cfd/test_navier_stokes_core.py",)),
    Mutation("ns_warm_lift_ratio_rule", "cfd/navier_stokes.py",
             "    if ratio > WARM_MAX_LIFT_RATIO:", "    if ratio > 2.0 * WARM_MAX_LIFT_RATIO:",
             "continuation in lift started across lift ratios up to 2.9 (the failed or as-dear "
             "warm starts of the second and third default table lifts come back)",
             ("tests/cfd/test_navier_stokes_warm.py",)),
    Mutation("gap_mach_flux_exponent", "cfd/compressible.py",
             "* (1.0 + 0.5 * (k - 1.0) * mach * mach) ** (-(k + 1.0) / (2.0 * (k - 1.0))))",
             "* (1.0 + 0.5 * (k - 1.0) * mach * mach) ** (-(k + 1.0) / (2.0 * k)))",
             "wrong exponent of the isentropic mass flux (gap Mach numbers of the table rows)",
             ("tests/cfd/test_compressible.py",)),
    Mutation("table_file_flow_scaled", "cfd/table_file.py",
             "        a_ef.append(ef)\n",
             "        a_ef.append(0.9 * ef)\n",
             "a scale slip in the flow areas read from a flow-table file",
             ("tests/cfd/test_table_file.py", "tests/reedsim/test_flow_table_backend.py")),
    Mutation("table_file_keyed_by_name", "reedsim/case/settings.py",
             '"table_file_sha256": digest}',
             '"table_file_sha256": hashlib.sha256(str(path).encode()).hexdigest()}',
             "the flow stage key of a table file follows its path, not its content",
             ("tests/reedsim/test_flow_table_backend.py",)),
    Mutation("plate_thickness_dropped", "reedsim/case/settings.py",
             'if self.plate_thickness_m is not None:\n            options["plate_',
             'if False:\n            options["plate_',
             "the valve-plate thickness key never reaches the flow section",
             ("tests/reedsim/test_plate_thickness.py",)),
    # ---- reliability and security (issue 17): each fix removed again, as a slip would
    Mutation("cache_unpickles", "reedcore/plain.py",
             "np.load(io.BytesIO(blob), allow_pickle=False)",
             "np.load(io.BytesIO(blob), allow_pickle=True)",
             "the stage cache unpickles what it loads (a planted entry runs code)",
             ("tests/integration/test_cache.py::test_plain_unpack_never_unpickles",)),
    Mutation("liquid_bound_slack", "reedsim/case/casefile.py",
             'if liquid is not None and liquid > op["condensing_temperature_k"]:',
             'if liquid is not None and liquid > op["condensing_temperature_k"] + 50.0:',
             "a 'liquid' above the condensing temperature (vapour) accepted",
             ("tests/reedsim/test_reliability.py::test_liquid_above_condensing_is_rejected_naming_both_keys",)),
    Mutation("not_pumping_is_ok", "reedsim/pipeline/status.py",
             'if values["mass_flow_kg_s"] <= 0 or eta_v < MIN_VOLUMETRIC_EFFICIENCY:',
             'if values["mass_flow_kg_s"] < 0:',
             "a cycle that delivers (almost) nothing called a successful result",
             ("tests/reedsim/test_reliability.py::test_cycle_status_never_calls_a_non_pumping_cycle_ok",)),
    Mutation("mm_hint_lost", "reedsim/case/plausibility.py",
             "if _inside(name, value * MM * scale):", "if _inside(name, value * scale):",
             "the 'did you mean mm?' hint of a unit slip never shown",
             ("tests/reedsim/test_reliability.py::test_unit_slips_are_warned_with_a_hint",)),
    Mutation("users_files_replaced", "reedsim/report/publish.py",
             "    foreign = foreign_files(out)\n    if foreign:",
             "    foreign = []\n    if foreign:",
             "an earlier output folder holding the user's files replaced without a word",
             ("tests/reedsim/test_publish.py",)),
    Mutation("stale_staging_kept", "reedsim/report/publish.py",
             'for staging in _stale(out, "staging"):', 'for staging in _stale(out, "stage"):',
             "staging folders of killed runs never removed",
             ("tests/reedsim/test_publish.py",)),
)


@dataclass
class Outcome:
    name: str
    status: str   # caught, survived, error, timeout
    seconds: float
    detail: str = ""


def _apply(src: Path, m: Mutation) -> None:
    path = src / m.file
    text = path.read_text(encoding="utf-8")
    n = text.count(m.old)
    if n != 1:
        raise LookupError(f"mutation {m.name}: snippet found {n} times in {m.file} "
                          f"(expected once): {m.old!r}")
    path.write_text(text.replace(m.old, m.new), encoding="utf-8")


def check_snippets(mutations) -> list[str]:
    errors = []
    for m in mutations:
        text = (ROOT / m.file).read_text(encoding="utf-8")
        if text.count(m.old) != 1:
            errors.append(f"{m.name}: snippet found {text.count(m.old)} times in {m.file}: "
                          f"{m.old!r}")
    return errors


def _env(work: Path, src: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(src)
    env["NUMBA_CACHE_DIR"] = str(work / "numba")
    env["REEDSIM_CACHE_DIR"] = str(work / "reedsim-cache")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.pop("NUMBA_DISABLE_JIT", None)
    return env


def _pytest(src: Path, env: dict, tests, timeout: float, *, first_failure: bool):
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--no-header",
           "-m", MARKERS, *(["-x"] if first_failure else []), *tests]
    return subprocess.run(cmd, cwd=src, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)


def _last_failure(out: str) -> str:
    lines = [ln for ln in out.splitlines() if ln.startswith(("FAILED", "ERROR"))]
    return lines[0] if lines else out.strip().splitlines()[-1] if out.strip() else ""


def jit_files(root: Path) -> set[str]:
    """Compiled modules (``njit``) and the project modules they import, as relative paths."""
    pkgs = ("reedcore", "geometry", "fem", "cfd", "rom", "reedsim")
    found: set[str] = set()
    todo = [p for pkg in pkgs for p in (root / pkg).rglob("*.py")
            if re.search(r"njit|^from rom\._jit import", p.read_text(encoding="utf-8"), re.M)]
    while todo:
        path = todo.pop()
        rel = path.relative_to(root).as_posix()
        if rel in found:
            continue
        found.add(rel)
        text = path.read_text(encoding="utf-8")
        pattern = r"^\s*(?:from|import)\s+((?:" + "|".join(pkgs) + r")(?:\.\w+)*)"
        for mod in re.findall(pattern, text, flags=re.M):
            base = root.joinpath(*mod.split("."))
            for cand in (base.with_suffix(".py"), base / "__init__.py"):
                if cand.is_file():
                    todo.append(cand)
    return found


def run_one(tmp: Path, slot: int, m: Mutation | None, tests, timeout: float,
            jit: set[str]) -> Outcome:
    name = m.name if m else "baseline"
    fresh_numba = m is not None and m.file in jit
    work = tmp / (name if fresh_numba else f"slot{slot}")
    src = work / "src"
    shutil.rmtree(src, ignore_errors=True)
    shutil.copytree(ROOT, src, ignore=IGNORE)
    t0 = time.perf_counter()
    env = _env(work, src)
    env["REEDSIM_CACHE_DIR"] = str(tmp / name / "reedsim-cache")
    if m is not None:
        _apply(src, m)
    else:
        probe = subprocess.run(
            [sys.executable, "-c", "import rom, fem, cfd, reedsim, geometry, reedcore, tests;"
             "print('\\n'.join(m.__file__ for m in (rom, fem, cfd, reedsim, geometry, "
             "reedcore, tests)))"], cwd=src, env=env, capture_output=True, text=True,
            check=False)
        where = probe.stdout.split()
        if probe.returncode or not all(Path(p).is_relative_to(src) for p in where):
            return Outcome(name, "error", 0.0, "the copy is not what gets imported: "
                           f"{where or probe.stderr[-300:]}")
    try:
        proc = _pytest(src, env, tests, timeout, first_failure=m is not None)
    except subprocess.TimeoutExpired:
        return Outcome(name, "timeout", time.perf_counter() - t0, f"no result in {timeout} s")
    dt = time.perf_counter() - t0
    if m is None:
        status = "passed" if proc.returncode == 0 else "error"
    else:
        status = {0: "survived", 1: "caught"}.get(proc.returncode, "error")
    detail = _last_failure(proc.stdout + proc.stderr)
    if fresh_numba:
        detail += " [fresh numba cache]"
    return Outcome(name, status, dt, detail)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tests.mutations", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", action="append", default=[])
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--keep", action="store_true")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--timeout", type=float, default=600.0)
    args = ap.parse_args(argv)
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    unknown = set(args.only) - {m.name for m in MUTATIONS}
    if unknown:
        sys.stderr.write(f"unknown mutation(s): {', '.join(sorted(unknown))}\n")
        return 2
    if args.list:
        for m in chosen:
            sys.stdout.write(f"{m.name:26s} {m.file:18s} {m.models}\n")
        return 0
    errors = check_snippets(chosen)
    if errors:
        sys.stderr.write("mutation snippets not found (re-target them):\n  "
                         + "\n  ".join(errors) + "\n")
        return 2
    tmp = Path(tempfile.mkdtemp(prefix="reedsim-mutations-"))
    jobs: list[tuple[Mutation | None, tuple[str, ...]]] = []
    if not args.no_baseline:
        union = tuple(dict.fromkeys(t for m in chosen for t in m.tests))
        jobs.append((None, union))
    jobs += [(m, m.tests) for m in chosen]
    jit = jit_files(ROOT)
    t0 = time.perf_counter()
    results: list[Outcome] = []
    queue: Queue = Queue()
    for job in jobs:
        queue.put(job)
    lock = threading.Lock()

    def worker(slot: int) -> None:
        while True:
            try:
                m, tests = queue.get_nowait()
            except Empty:
                return
            r = run_one(tmp, slot, m, tests, args.timeout, jit)
            with lock:
                results.append(r)
                sys.stdout.write(f"{r.status:9s} {r.name:26s} {r.seconds:6.1f} s  {r.detail}\n")
                sys.stdout.flush()

    try:
        threads = [threading.Thread(target=worker, args=(k,)) for k in range(max(1, args.jobs))]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    mutants = [r for r in results if r.name != "baseline"]
    caught = [r for r in mutants if r.status in ("caught", "timeout")]
    sys.stdout.write(f"\n{len(caught)} of {len(mutants)} mutations caught "
                     f"({100 * len(caught) / max(len(mutants), 1):.0f} %), "
                     f"{time.perf_counter() - t0:.0f} s wall, {args.jobs} jobs"
                     f"{', copies kept in ' + str(tmp) if args.keep else ''}\n")
    bad = [r for r in results if r.status not in ("caught", "passed", "timeout")]
    for r in bad:
        sys.stdout.write(f"NOT OK: {r.name}: {r.status} {r.detail}\n")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
