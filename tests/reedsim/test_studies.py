"""Design studies: sweeps, the optimiser, resume, failures and bad input (in-process executor).

References: the ratio mapping follows the mode-table definitions of docs/interfaces.md
(m = 1/phi_port^2, k = omega^2 m, eta = gamma / (A_port phi)); the design-change study
reproduces the mechanism of Bhakta et al. (2012), section 6 and Fig. 12.
"""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from reedsim import case as casemod
from reedsim.case.settings import valve_settings
from reedsim.cli import main
from reedsim.pipeline import build
from reedsim.studies import evaluate as ev
from reedsim.studies import execute as ev_execute
from reedsim.studies.designs import load_study, run_designs
from reedsim.studies.optimize import optimize, parse_constraint
from reedsim.studies.parameters import (
    StudyError,
    check_against_case,
    parse_bounds,
    parse_sweep,
    scale_valve,
)
from reedsim.studies.study import Study
from reedsim.studies.sweep import reference_index, run_sweep, snake_order
from rom.cycle import simulate

ROOT = Path(__file__).resolve().parents[2]
STUDY_FILE = ROOT / "studies" / "bhakta2012_design_change" / "study.toml"


@pytest.fixture(scope="module")
def case():
    return casemod.load()


def _rtol(case):
    # Warm and cold starts stop at different revolutions, each within the periodic
    # tolerance (relative change per revolution); 10x that bounds the difference of the
    # converged figures with margin for the slow contraction of the revolution map.
    return 10 * case.solver.periodic_tolerance


# --------------------------------------------------------------------------- ratios, grid


def test_ratio_mapping_scales_port_mass_and_stiffness_and_keeps_eta(case):
    valve = build.valve_from_case(case, "suction")
    out = scale_valve(valve, stiffness_ratio=2.5, mass_ratio=1.7)
    # exact algebra of the mode-table definitions: rounding only
    assert out.modal_mass_kg == pytest.approx(1.7 * valve.modal_mass_kg, rel=1e-12)
    assert out.modal_stiffness_n_per_m == pytest.approx(2.5 * valve.modal_stiffness_n_per_m,
                                                        rel=1e-12)
    assert out.eta == pytest.approx(valve.eta, rel=1e-12)
    assert out.static_stiffness_n_per_m == pytest.approx(2.5 * valve.static_stiffness_n_per_m,
                                                         rel=1e-12)
    # stress per unit port lift (stress per modal coordinate / phi_port) is kept
    per_lift = valve.stress_per_modal_coordinate_pa[0] / valve.modes[0].phi_port
    assert out.stress_per_modal_coordinate_pa[0] / out.modes[0].phi_port == pytest.approx(
        per_lift, rel=1e-12)


def test_snake_order_visits_every_point_once_by_single_steps():
    params = [parse_sweep("suction_valve.mass_ratio=1:2:3"),
              parse_sweep("discharge_valve.stiffness_ratio=1:2:4")]
    order = snake_order(params)
    assert sorted(order) == list(range(12))
    idx = [divmod(i, 4) for i in order]
    steps = [abs(a[0] - b[0]) + abs(a[1] - b[1]) for a, b in zip(idx, idx[1:], strict=False)]
    assert steps == [1] * 11


# --------------------------------------------------------------------------- sweeps


def test_ratio_sweep_equals_points_run_one_by_one(case):
    param = parse_sweep("suction_valve.stiffness_ratio=0.8:1.4:4")
    table = run_sweep(Study(case), [param])
    assert table.failed == 0
    base = build.cycle_inputs(case)
    for value, out in zip(param.values, table.outcomes, strict=True):
        inputs = replace(base, suction=scale_valve(base.suction, stiffness_ratio=value))
        alone = simulate(inputs).summary()
        for q in ("eer_btu_per_wh", "mass_flow_kg_s", "shaft_power_w"):
            assert out.row[q] == pytest.approx(alone[q], rel=_rtol(case)), (value, q)


def test_geometry_sweep_equals_points_run_one_by_one(case):
    param = parse_sweep("suction_valve.reed.thickness_m=1.4e-4:1.6e-4:3")
    table = run_sweep(Study(case), [param])
    for value, out in zip(param.values, table.outcomes, strict=True):
        c = case.replace({param.key: value})
        alone = simulate(build.cycle_inputs(c)).summary()
        assert out.row["eer_btu_per_wh"] == pytest.approx(alone["eer_btu_per_wh"],
                                                          rel=_rtol(case))
        # the cycle's own peak bending stress over the revolution is the table's
        stress = alone["suction"]["peak_bending_stress_pa"]
        assert out.row["suction_max_stress_pa"] == pytest.approx(stress, rel=_rtol(case))
        sec = c.suction_valve
        assert out.row["suction_fatigue_margin"] == pytest.approx(
            sec.material.endurance_limit_pa / out.row["suction_max_stress_pa"], rel=1e-12)
        # the quasi-static beam estimate sigma = 3 E h x / (2 a^2) at the peak lift (the
        # fallback, docs/studies.md) agrees with the modal stress to 10 %: a point load at
        # the port versus the first mode's curvature at the clamp (Roark, Table 8.1 case 1a)
        per_lift = ev.beam_stress_per_lift(valve_settings(c, "suction"))
        sigma = per_lift * out.row["suction_peak_lift_m"]
        assert sigma == pytest.approx(3 * sec.material.youngs_modulus_pa * value
                                      * out.row["suction_peak_lift_m"]
                                      / (2 * sec.port.center_from_clamp_m ** 2), rel=1e-12)
        assert sigma == pytest.approx(stress, rel=0.1)
    # a thicker reed lifts less: peak lift falls monotonically with thickness
    lifts = [o.row["suction_peak_lift_m"] for o in table.outcomes]
    assert lifts[0] > lifts[1] > lifts[2]


class _ReversedChains(ev_execute.SerialExecutor):
    """In-process, but cut like a 3-worker cluster, chains and points run backwards."""

    workers = 3
    in_process = False

    def run(self, chains, on_done, *, start=None, chained=True):
        back = [list(c)[::-1] for c in chains][::-1]
        super().run(back, on_done, start=start, chained=chained)


def test_sweep_numbers_do_not_depend_on_workers_or_order(case, tmp_path):
    """Issue 17: every point starts from the grid's reference point, so a sweep cut into
    other chains and run in another order gives bit-identical rows; a resumed study reads
    the reference's state from its record and recomputes nothing."""
    params = [parse_sweep("suction_valve.mass_ratio=0.8:1.6:3"),
              parse_sweep("discharge_valve.stiffness_ratio=0.8:2.0:3")]
    one = run_sweep(Study(case, tmp_path), params)
    other = run_sweep(Study(case, executor=_ReversedChains()), params)
    assert one.failed == 0
    for a, b in zip(one.outcomes, other.outcomes, strict=True):
        assert a.point == b.point
        assert json.dumps(a.row, sort_keys=True) == json.dumps(b.row, sort_keys=True)
    # the first point is the cold-started reference; the others start warm from it
    assert reference_index(params) == 0
    cycles = [o.row["cycles_to_converge"] for o in one.outcomes]
    assert cycles[0] == max(cycles) and min(cycles) < cycles[0]
    again = Study(case, tmp_path)
    run_sweep(again, params)
    assert (again.cached, again.computed) == (9, 0)


def test_failing_point_is_recorded_and_the_study_goes_on(case, tmp_path):
    # one revolution can never show a periodic steady state: that point fails (with the
    # default case's shell heat balance the inlet temperature is the first to say so)
    table = run_sweep(Study(case, tmp_path), [parse_sweep("solver.max_cycles=1,40")])
    bad, good = table.outcomes
    assert bad.status == "error" and bad.error.startswith("ConvergenceError")
    assert "periodic steady state" in bad.error or "not converged" in bad.error
    assert good.status == "ok" and good.row["eer_btu_per_wh"] > 0
    records = [json.loads(p.read_text()) for p in (tmp_path / "points").glob("*.json")]
    assert sorted(r["status"] for r in records) == ["error", "ok"]


def test_interrupted_study_resumes_without_recomputing(case, tmp_path, monkeypatch):
    real = ev.EVALUATORS["cycle"]
    calls = []

    def interrupt_after_three(task, start):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(task.point)
        return real(task, start)

    params = [parse_sweep("discharge_valve.stiffness_ratio=1:2:6")]
    monkeypatch.setitem(ev.EVALUATORS, "cycle", interrupt_after_three)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(Study(case, tmp_path), params)
    assert len(list((tmp_path / "points").glob("*.json"))) == 3

    def counting(task, start):
        calls.append(task.point)
        return real(task, start)

    monkeypatch.setitem(ev.EVALUATORS, "cycle", counting)
    study = Study(case, tmp_path)
    table = run_sweep(study, params)
    assert (study.cached, study.computed) == (3, 3)
    assert len(calls) == 6 and len({json.dumps(c) for c in calls}) == 6  # none twice
    assert table.failed == 0


# --------------------------------------------------------------------------- optimiser


def _register(monkeypatch, name, fn):
    def evaluator(task, start):
        x = task.point["suction_valve.stiffness_ratio"]
        y = task.point["discharge_valve.stiffness_ratio"]
        return fn(x, y), None, None

    monkeypatch.setitem(ev.EVALUATORS, name, evaluator)


BOUNDS = ["suction_valve.stiffness_ratio=0.5:3", "discharge_valve.stiffness_ratio=0.5:3"]


def test_optimizer_finds_constrained_optimum_of_a_test_function(case, monkeypatch, tmp_path):
    # maximise -(x-1.3)^2 - (y-2.2)^2 with x + y <= 3: the optimum is the projection of
    # (1.3, 2.2) on the line, (1.05, 1.95), objective -0.125 (closed form); the boundary
    # is oblique to the axes, where a fixed coordinate pattern search stalls.
    _register(monkeypatch, "quadratic", lambda x, y: {
        "eer_btu_per_wh": -((x - 1.3) ** 2 + (y - 2.2) ** 2), "max_stress_pa": x + y})
    study = Study(case, tmp_path, evaluator="quadratic")
    params = [parse_bounds(b) for b in BOUNDS]
    res = optimize(study, params, "eer", constraints=(parse_constraint("max_stress_pa<=3"),),
                   max_evaluations=400, tolerance=1e-4)
    assert res.converged and res.best.feasible
    x = [res.best.point[p.key] for p in params]
    # tolerance: the final poll step is 1e-4 of a 2.5-wide range
    np.testing.assert_allclose(x, [1.05, 1.95], atol=2e-3)
    assert res.best.objective == pytest.approx(-0.125, abs=1e-4)
    # the search is seeded, so a rerun replays every point from the store
    again = Study(case, tmp_path, evaluator="quadratic")
    res2 = optimize(again, params, "eer", constraints=(parse_constraint("max_stress_pa<=3"),),
                    max_evaluations=400, tolerance=1e-4)
    assert again.computed == 0 and res2.best.point == res.best.point


def test_optimizer_finds_optimum_of_a_nonsmooth_function(case, monkeypatch):
    # minimise |x - 0.8| + 2 |y - 2.6| (a kink at the optimum, like an impact threshold)
    _register(monkeypatch, "kink", lambda x, y: {
        "shaft_power_w": abs(x - 0.8) + 2 * abs(y - 2.6)})
    params = [parse_bounds(b) for b in BOUNDS]
    res = optimize(Study(case, evaluator="kink"), params, "shaft_power_w", maximize=False,
                   max_evaluations=300, tolerance=1e-4)
    np.testing.assert_allclose([res.best.point[p.key] for p in params], [0.8, 2.6], atol=2e-3)


@pytest.mark.slow
def test_optimizer_improves_eer_of_a_real_case_within_its_constraints(case):
    study = Study(case)
    params = [parse_bounds("discharge_valve.stiffness_ratio=0.7:2.5"),
              parse_bounds("suction_valve.mass_ratio=0.6:1.6")]
    limits = (parse_constraint("max_stress_pa<=6.5e8"),
              parse_constraint("seat_impact_velocity_m_s<=6.5"))
    res = optimize(study, params, "eer", constraints=limits, max_evaluations=24)
    assert res.baseline.feasible
    assert res.best.feasible and res.best.objective > res.baseline.objective
    assert res.best.row["max_stress_pa"] <= 6.5e8
    assert res.best.row["seat_impact_velocity_m_s"] <= 6.5
    assert len(res.history) <= 24


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("text, words", [
    ("suction_valve.reed.thicknes_m=1e-4:2e-4:3", "unknown key"),
    ("suction_valve.reed.thickness_m=1e-4:2e-4:0", "empty range"),
    ("suction_valve.reed.thickness_m=1e-4:1e-4:3", "empty range"),
    ("suction_valve.reed.thickness_m=1e-4:2e-4", "START:STOP:N"),
    ("operating_point.refrigerant=1:2:3", "not a numeric key"),
    ("suction_valve.mass_ratio=0:2:3", "ratio must be > 0"),
    ("suction_valve.reed.thickness_m=1e-4:abc:3", "not a number"),
])
def test_bad_sweep_ranges_are_clear_errors(text, words):
    with pytest.raises(StudyError, match=words):
        parse_sweep(text)


def test_one_swept_value_is_a_list_of_one():
    assert parse_sweep("suction_valve.reed.thickness_m=2e-4").values == (2e-4,)
    assert parse_sweep("solver.max_cycles=40").values == (40,)
    with pytest.raises(StudyError, match="KEY=START:STOP:N"):
        parse_sweep("suction_valve.reed.thickness_m")


def test_bad_bounds_constraints_and_values_are_clear_errors(case):
    with pytest.raises(StudyError, match="empty range"):
        parse_bounds("suction_valve.mass_ratio=2:1")
    with pytest.raises(StudyError, match="unknown quantity"):
        parse_constraint("max_stres_pa<=1e8")
    with pytest.raises(StudyError, match="QUANTITY<=VALUE"):
        parse_constraint("max_stress_pa<1e8")
    with pytest.raises(StudyError, match="suction_valve.reed.thickness_m"):
        check_against_case(case, [parse_sweep("suction_valve.reed.thickness_m=-1e-4:1e-4:3")])


def test_cli_bad_input_is_one_line_exit_2(capsys):
    assert main(["sweep", "--vary", "suction_valve.reed.nope=1:2:3", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "suction_valve.reed.nope" in err and "unknown key" in err
    assert main(["optimize", "--vary", "suction_valve.mass_ratio=0.5:2", "--constraint",
                 "bogus<=1", "--workers", "1"]) == 2
    assert "bogus" in capsys.readouterr().err


# --------------------------------------------------------------------------- CLI and outputs


@pytest.mark.slow
def test_cli_sweep_writes_table_figures_and_html(tmp_path, capsys):
    args = ["sweep", "--vary", "suction_valve.mass_ratio=1:1.5:2", "--vary",
            "discharge_valve.stiffness_ratio=1:2:2", "--workers", "1", "--out", str(tmp_path),
            "--no-progress"]
    assert main(args) == 0
    assert "4 points, 0 failed" in capsys.readouterr().out
    with (tmp_path / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and all(float(r["eer_btu_per_wh"]) > 0 for r in rows)
    assert len(json.loads((tmp_path / "sweep.json").read_text())) == 4
    assert (tmp_path / "contour_eer_btu_per_wh.png").stat().st_size > 1000
    page = (tmp_path / "sweep.html").read_text()
    assert "data:image/png;base64," in page and "suction_valve.mass_ratio" in page


def test_cli_optimize_reports_optimum_and_history(tmp_path, capsys):
    args = ["optimize", "--vary", "discharge_valve.stiffness_ratio=0.8:2", "--objective",
            "eer", "--constraint", "seat_impact_velocity_m_s<=8", "--max-evaluations", "6",
            "--workers", "1", "--out", str(tmp_path), "--no-progress", "--json"]
    assert main(args) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["evaluations"] <= 6
    assert res["optimum"]["objective"] >= res["baseline"]["objective"]
    assert res["optimum"]["row"]["seat_impact_velocity_m_s"] <= 8
    hist = json.loads((tmp_path / "history.json").read_text())
    assert len(hist) == res["evaluations"] and sum(h["accepted"] for h in hist) >= 1
    assert (tmp_path / "optimize.html").exists()


# --------------------------------------------------------------------------- shipped study


def test_shipped_design_change_reproduces_the_reference_mechanism(tmp_path, capsys):
    """Bhakta et al. (2012), Fig. 12: a heavier suction reed and a stiffer discharge reed
    close the suction valve in time (at BDC), ending suction backflow; they report +5.38 %
    mass flow and +1.34 % EER. The check is the mechanism: closing nearer BDC and less
    backflow than the baseline, and the gains that follow from it: more mass flow and a
    better EER. Ours: +5.3 % mass flow (the paper's +5.38 %: a bound of half to twice it,
    since the compressors differ) and +0.66 % EER (positive; the paper's +1.34 %)."""
    args = ["sweep", "--study", str(STUDY_FILE), "--workers", "1", "--out", str(tmp_path),
            "--no-progress", "--json"]
    assert main(args) == 0
    res = json.loads(capsys.readouterr().out)
    mech = res["mechanism"]["heavier_suction_stiffer_discharge"]
    assert mech["passed"], mech
    c0, c1 = mech["close_angle_deg"]
    assert abs(c1 - 180) < abs(c0 - 180)
    rows = {r["design"]: r for r in res["designs"]}
    modified, base = rows["heavier_suction_stiffer_discharge"], rows["baseline"]
    for key in ("mass_flow_kg_s", "eer_btu_per_wh"):
        change = 100 * (modified[key] / base[key] - 1)
        assert modified[f"{key}_change_percent"] == pytest.approx(change, rel=1e-12)
    assert 0.5 * 5.38 < modified["mass_flow_kg_s_change_percent"] < 2 * 5.38
    assert modified["eer_btu_per_wh_change_percent"] > 0
    assert (tmp_path / "lifts.png").stat().st_size > 1000
    assert "data:image/png;base64," in (tmp_path / "designs.html").read_text()


def test_study_file_errors_name_the_entry(tmp_path):
    bad = tmp_path / "s.toml"
    bad.write_text('[designs.a]\n[designs.b]\n"suction_valve.reed.wdth_m" = 1.0\n')
    with pytest.raises(StudyError, match="designs.b.*wdth_m"):
        load_study(bad)
    one = tmp_path / "one.toml"
    one.write_text("[designs.a]\n")
    with pytest.raises(StudyError, match="at least two designs"):
        load_study(one)


def test_design_runs_use_the_same_point_evaluator(case):
    sf = load_study(STUDY_FILE)
    cmp = run_designs(Study(sf.case), sf)
    assert [o.status for o in cmp.outcomes] == ["ok"] * len(sf.designs)
    assert all(o.traces and len(o.traces["suction_lift_m"]) >= 360 for o in cmp.outcomes)


def test_independent_points_are_cut_into_few_large_tasks():
    """Unchained points, in order: tasks of 4 to 32 points, falling in size (each takes
    1 / (2 workers) of the points left), so that the workers finish together: the points
    after the first task a worker would wait on are at most a few small tasks."""
    tasks = list(range(400))
    for workers, first, count in ((1, 32, 16), (2, 32, 20), (8, 25, 43), (200, 4, 100)):
        chunks = ev_execute.independent_chunks(tasks, workers, 4)
        sizes = [len(c) for c in chunks]
        assert [t for c in chunks for t in c] == tasks
        assert sizes[0] == first and len(chunks) == count
        assert sizes == sorted(sizes, reverse=True) and 4 <= min(sizes[:-1])
        assert max(sizes) <= ev_execute.MAX_POINTS_PER_TASK
        # the tail: the last 2 x workers tasks hold at most 4 points each (equal tasks of 32
        # ended 400 points on two workers with [32, 15])
        assert max(sizes[-2 * workers:]) <= 4
    assert ev_execute.independent_chunks([], 2, 4) == []
    assert ev_execute.independent_chunks(list(range(3)), 2, 4) == [[0, 1, 2]]
