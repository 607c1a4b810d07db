"""Writing a finished sweep or optimisation: table, figures, HTML report, summary JSON."""

from __future__ import annotations

from pathlib import Path

from reedsim.studies import report as rp
from reedsim.studies.evaluate import QUANTITIES


def write_sweep(out: Path, table, *, title: str = "reedsim sweep", plots: bool = True,
                notes: str = "") -> list[Path]:
    """``sweep.csv``, ``sweep.json``, figures and ``sweep.html`` in ``out``."""
    rows, cols = table.rows(), table.columns()
    files = rp.write_table(out, "sweep", rows, cols)
    figs = rp.sweep_figures(rows, list(table.keys)) if plots else {}
    files += rp.write_figures(out, figs)
    text = (f"parameters: {', '.join(table.keys)}\npoints: {len(rows)} "
            f"({table.failed} failed)\n" + notes)
    page = rp.html_page(title, [("Study", text)], figs, rows,
                        ["index", "status", *table.keys, "eer_btu_per_wh", "mass_flow_kg_s",
                         "max_stress_pa", "min_fatigue_margin", "seat_impact_velocity_m_s",
                         "error"])
    files.append(rp.write_html(out / "sweep.html", page))
    return files


def history_rows(result) -> list[dict]:
    rows = []
    for e in result.history:
        row = {"evaluation": e.number, "iteration": e.iteration, "step": e.step,
               "status": e.status, "objective": e.objective, "violation": e.violation,
               "feasible": e.feasible, "accepted": e.accepted, "error": e.error}
        row.update({p.key: e.point.get(p.key) for p in result.parameters})
        row.update({q: e.row.get(q) for q in QUANTITIES})
        rows.append(row)
    return rows


def write_optimization(out: Path, result, *, plots: bool = True) -> list[Path]:
    """``history.csv``/``.json``, ``optimum.json``, ``history.png`` and ``optimize.html``."""
    keys = [p.key for p in result.parameters]
    rows = history_rows(result)
    cols = ["evaluation", "iteration", "step", "status", "objective", "violation", "feasible",
            "accepted", *keys, *QUANTITIES, "error"]
    files = rp.write_table(out, "history", rows, cols)
    summary = result.summary()
    path = out / "optimum.json"
    rp.write_json_atomic(path, summary, indent=2)
    files.append(path)
    figs = {"history.png": rp.history_figure(rows, result.objective)} if plots else {}
    files += rp.write_figures(out, figs)
    page = rp.html_page("reedsim optimize", [("Result", summary_text(result))], figs, rows,
                        ["evaluation", "status", *keys, "objective", "feasible", "accepted"])
    files.append(rp.write_html(out / "optimize.html", page))
    return files


def summary_text(result) -> str:
    b, o = result.baseline, result.best
    lines = [f"objective: {'maximise' if result.maximize else 'minimise'} {result.objective}",
             "constraints: " + (", ".join(str(c) for c in result.constraints) or "none"),
             f"baseline: {b.objective:.6g} at {b.point}"
             + ("" if b.feasible else f" (infeasible, violation {b.violation:.3g})"),
             f"optimum:  {o.objective:.6g} at {o.point}"
             + ("" if o.feasible else f" (infeasible, violation {o.violation:.3g})"),
             f"change: {result.improvement:+.6g} ({result.improvement_percent:+.3f} %)",
             f"evaluations: {len(result.history)}; {result.message}"]
    for c in result.constraints:
        lines.append(f"  {c.quantity} at the optimum: {o.row.get(c.quantity)}")
    return "\n".join(lines) + "\n"
