"""Study outputs: the table (CSV and JSON), plots (matplotlib, Agg) and a one-file HTML page.

Plots: each headline quantity against the parameter for one parameter; filled contours over
the two parameters for two; against each parameter (scatter) for more. The HTML page embeds
the figures as base64 PNG, so it is one self-contained file.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import logging
import math
from pathlib import Path

import numpy as np

from reedcore.atomic import write_bytes, write_text
from reedsim.studies.store import _jsonable, write_json_atomic

logger = logging.getLogger(__name__)

#: (column, axis label, scale) of the plotted quantities
PLOTTED = (
    ("eer_btu_per_wh", "EER [Btu/(W h)]", 1.0),
    ("cop", "COP [-]", 1.0),
    ("mass_flow_kg_s", "mass flow [g/s]", 1e3),
    ("shaft_power_w", "shaft power [W]", 1.0),
    ("suction_valve_loss_w", "suction valve loss [W]", 1.0),
    ("discharge_valve_loss_w", "discharge valve loss [W]", 1.0),
    ("suction_flutter_oscillations", "suction flutter oscillations [-]", 1.0),
    ("discharge_flutter_oscillations", "discharge flutter oscillations [-]", 1.0),
    ("seat_impact_velocity_m_s", "max seat impact velocity [m/s]", 1.0),
    ("stop_impact_velocity_m_s", "max stop impact velocity [m/s]", 1.0),
    ("max_stress_pa", "peak bending stress [MPa]", 1e-6),
    ("min_fatigue_margin", "fatigue margin [-]", 1.0),
)


def _write_text_atomic(path: Path, text: str) -> None:
    write_text(path, text)


def write_table(out: Path, name: str, rows: list[dict], columns: list[str]) -> list[Path]:
    """``<name>.csv`` and ``<name>.json`` (a list of row objects), written atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in columns})
    csv_path, json_path = out / f"{name}.csv", out / f"{name}.json"
    _write_text_atomic(csv_path, buf.getvalue())
    write_json_atomic(json_path, [{k: r.get(k) for k in columns} for r in rows], indent=1)
    return [csv_path, json_path]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _values(rows, col, scale=1.0):
    return np.array([np.nan if r.get(col) is None else float(r[col]) * scale for r in rows])


def _panels(n):
    cols = 3
    return math.ceil(n / cols), cols


def sweep_figures(rows: list[dict], keys: list[str]) -> dict[str, bytes]:
    """PNG figures of a sweep table: {file name: PNG bytes}."""
    plt = _pyplot()
    ok = [r for r in rows if r.get("status") == "ok"]
    plotted = [p for p in PLOTTED if np.any(np.isfinite(_values(ok, p[0])))]
    if not ok or not plotted:
        return {}
    figs = {}
    if len(keys) == 2:
        for col, label, scale in plotted:
            figs[f"contour_{col}.png"] = _contour(plt, ok, keys, col, label, scale)
        return figs
    for key in keys:
        nr, nc = _panels(len(plotted))
        fig, axes = plt.subplots(nr, nc, figsize=(4.2 * nc, 3.0 * nr), squeeze=False)
        x = _values(ok, key)
        order = np.argsort(x, kind="stable")
        for ax, (col, label, scale) in zip(axes.flat, plotted, strict=False):
            y = _values(ok, col, scale)
            if len(keys) == 1:
                ax.plot(x[order], y[order], "o-", ms=3)
            else:
                ax.plot(x, y, "o", ms=3, alpha=0.6)
            ax.set_xlabel(key, fontsize=8)
            ax.set_ylabel(label, fontsize=8)
            ax.grid(alpha=0.3)
        for ax in list(axes.flat)[len(plotted):]:
            ax.set_visible(False)
        fig.tight_layout()
        figs[f"sweep_{key}.png"] = _png(plt, fig)
    return figs


def _contour(plt, rows, keys, col, label, scale) -> bytes:
    xs = sorted({r[keys[0]] for r in rows})
    ys = sorted({r[keys[1]] for r in rows})
    z = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        v = r.get(col)
        z[ys.index(r[keys[1]]), xs.index(r[keys[0]])] = np.nan if v is None else v * scale
    fig, ax = plt.subplots(figsize=(5.2, 4.0))
    if len(xs) > 1 and len(ys) > 1 and np.isfinite(z).sum() >= 4 and np.nanmax(z) > np.nanmin(z):
        cs = ax.contourf(xs, ys, np.ma.masked_invalid(z), levels=12)
        fig.colorbar(cs, ax=ax, label=label)
    else:
        sc = ax.scatter([r[keys[0]] for r in rows], [r[keys[1]] for r in rows],
                        c=_values(rows, col, scale))
        fig.colorbar(sc, ax=ax, label=label)
    ax.plot([r[keys[0]] for r in rows], [r[keys[1]] for r in rows], "k.", ms=2)
    ax.set_xlabel(keys[0], fontsize=8)
    ax.set_ylabel(keys[1], fontsize=8)
    ax.set_title(label, fontsize=9)
    fig.tight_layout()
    return _png(plt, fig)


def history_figure(history: list[dict], objective: str) -> bytes:
    """Objective per evaluation (feasible dots, infeasible crosses) and the running best."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    n = np.arange(len(history))
    obj = np.array([np.nan if h["objective"] is None else h["objective"] for h in history])
    feas = np.array([h["feasible"] for h in history], bool)
    ax.plot(n[feas], obj[feas], "o", ms=3, label="feasible")
    ax.plot(n[~feas], obj[~feas], "x", ms=4, color="tab:red", label="infeasible")
    acc = [(i, h["objective"]) for i, h in enumerate(history) if h["accepted"]]
    if acc:
        ax.step(*zip(*acc, strict=True), where="post", color="k", lw=1, label="incumbent")
    ax.set_xlabel("evaluation")
    ax.set_ylabel(objective)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(plt, fig)


def lift_figure(traces: dict[str, dict]) -> bytes:
    """Suction and discharge lift against crank angle for named designs."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for name, tr in traces.items():
        th = np.asarray(tr["crank_angle_deg"])
        order = np.argsort(th)
        for ax, key in zip(axes, ("suction_lift_m", "discharge_lift_m"), strict=True):
            ax.plot(th[order], np.asarray(tr[key])[order] * 1e3, label=name, lw=1.2)
    for ax, title in zip(axes, ("suction valve", "discharge valve"), strict=True):
        ax.axvline(180.0, color="0.5", ls="--", lw=0.8)
        ax.set_ylabel("lift [mm]")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[1].set_xlabel("crank angle [deg] (BDC dashed)")
    fig.tight_layout()
    return _png(plt, fig)


def _png(plt, fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return buf.getvalue()


def write_figures(out: Path, figs: dict[str, bytes]) -> list[Path]:
    paths = []
    for name, data in figs.items():
        paths.append(write_bytes(out / name, data))
    return paths


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return html.escape(str(v))


def html_page(title: str, sections: list[tuple[str, str]], figs: dict[str, bytes],
              rows: list[dict] | None = None, columns: list[str] | None = None) -> str:
    """A self-contained HTML page: text sections, embedded figures, the table."""
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
             "</title><style>body{font-family:sans-serif;margin:2em}table{border-collapse:"
             "collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px}"
             "img{max-width:100%}pre{background:#f6f6f6;padding:1em}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>"]
    for head, body in sections:
        parts.append(f"<h2>{html.escape(head)}</h2><pre>{html.escape(body)}</pre>")
    for name, data in figs.items():
        b64 = base64.b64encode(data).decode("ascii")
        parts.append(f"<figure><img alt='{html.escape(name)}' src='data:image/png;base64,"
                     f"{b64}'><figcaption>{html.escape(name)}</figcaption></figure>")
    if rows and columns:
        parts.append("<h2>Table</h2><table><tr>" + "".join(
            f"<th>{html.escape(c)}</th>" for c in columns) + "</tr>")
        for r in rows:
            parts.append("<tr>" + "".join(f"<td>{_fmt(r.get(c))}</td>" for c in columns)
                         + "</tr>")
        parts.append("</table>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_html(path: Path, text: str) -> Path:
    _write_text_atomic(path, text)
    return path


def dumps(obj) -> str:
    return json.dumps(_jsonable(obj), indent=2, allow_nan=False)
