"""Matplotlib figures of the report (Agg canvas, no pyplot state); each returns PNG bytes."""

from __future__ import annotations

import io
import logging
import math

import numpy as np

from reedsim.case.settings import VALVE_NAMES

logger = logging.getLogger(__name__)

DPI = 110
LAYOUT = "constrained"
ROUTE_STYLE = {"computed": {"color": "C0", "ls": "-"}, "analytic": {"color": "C1", "ls": "--"}}


def _figure(width_in: float, height_in: float, ncols: int = 1, nrows: int = 1, *,
            margins: dict | None = None):
    """A figure and its axes; ``margins`` (subplots_adjust) instead of the constrained layout
    for the figures drawn on every run (the layout engine costs about half their time)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=DPI,
                 layout=None if margins else LAYOUT)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    if margins:
        fig.subplots_adjust(**margins)
    return fig, axes.ravel()


def _png(fig) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _label(route, result):
    return f"{route}: {result.valves.descriptions[route]['suction']}"


#: the figures drawn from the cycles (cached together: :func:`cycle_figure_data`)
CYCLE_FIGURES = ("pv_diagram", "lifts", "mass_flow")


def cycle_figure_data(result) -> dict:
    """Everything :func:`pv_diagram`, :func:`lifts` and :func:`mass_flow` draw, as a plain
    tree (numbers, strings, arrays): the cache key of the three figures hashes it
    (:func:`data_digest`), so a figure is redrawn whenever anything it shows changes."""
    from reedsim.report.tables import impact_events

    cyc = result.primary
    routes = []
    for route, c in result.cycles.results.items():
        item = {"route": route, "descriptions": dict(result.valves.descriptions[route]),
                "theta_deg": c.theta_deg, "volume_m3": c.volume_m3,
                "pressure_pa": c.pressure_pa}
        for valve in VALVE_NAMES:
            ev = getattr(c, f"{valve}_events")
            item[valve] = {"lift_m": getattr(c, f"{valve}_lift_m"),
                           "mass_flow_kg_s": getattr(c, f"{valve}_mass_flow_kg_s"),
                           "open_angle_deg": ev.open_angle_deg,
                           "close_angle_deg": ev.close_angle_deg,
                           "stop_lift_m": getattr(c.inputs, valve).stop_lift_m,
                           "impacts": impact_events(c, valve)}
        routes.append(item)
    return {"routes": routes, "suction_pressure_pa": cyc.inputs.suction_pressure_pa,
            "discharge_pressure_pa": cyc.inputs.discharge_pressure_pa,
            "dpi": DPI, "layout": LAYOUT, "route_style": ROUTE_STYLE}


def data_digest(tree) -> str:
    """SHA-256 of a plain tree: arrays by dtype, shape and bytes, the rest as sorted JSON
    (floats by their repr digits, so any change of a drawn number changes the digest)."""
    import hashlib
    import json

    h = hashlib.sha256()

    def encode(obj):
        if isinstance(obj, np.ndarray):
            a = np.ascontiguousarray(obj)
            return {"__array__": [a.dtype.str, list(a.shape),
                                  hashlib.sha256(a.tobytes()).hexdigest()]}
        if isinstance(obj, dict):
            return {str(k): encode(v) for k, v in obj.items()}
        if isinstance(obj, list | tuple):
            return [encode(v) for v in obj]
        if isinstance(obj, np.generic):
            return obj.item()
        return obj

    h.update(json.dumps(encode(tree), sort_keys=True, allow_nan=True).encode("utf-8"))
    return h.hexdigest()


def cycle_figures(result) -> dict[str, bytes]:
    """``{name: PNG bytes}`` of :data:`CYCLE_FIGURES`."""
    return {"pv_diagram": pv_diagram(result), "lifts": lifts(result),
            "mass_flow": mass_flow(result)}


def pv_diagram(result) -> bytes:
    """Cylinder pressure against volume, both routes: linear (left) and log-log (right)."""
    fig, axes = _figure(11.0, 4.2, ncols=2, margins={"left": 0.06, "right": 0.985,
                                                     "bottom": 0.12, "top": 0.93,
                                                     "wspace": 0.2})
    cyc = result.primary
    for ax, log in zip(axes, (False, True), strict=True):
        for route, c in result.cycles.results.items():
            ax.plot(np.asarray(c.volume_m3) * 1e6, np.asarray(c.pressure_pa) / 1e5,
                    label=f"{route} route", lw=1.3, **ROUTE_STYLE[route])
        for name, p in (("suction", cyc.inputs.suction_pressure_pa),
                        ("discharge", cyc.inputs.discharge_pressure_pa)):
            ax.axhline(p / 1e5, color="0.5", lw=0.8, ls=":")
            ax.text(0.98, p / 1e5, f"{name} {p / 1e5:.2f} bar", ha="right", va="bottom",
                    fontsize=8, color="0.35", transform=ax.get_yaxis_transform())
        if log:
            from matplotlib.ticker import NullFormatter

            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis, data in ((ax.xaxis, cyc.volume_m3 * 1e6), (ax.yaxis, cyc.pressure_pa / 1e5)):
                ticks = _nice_log_ticks(float(np.min(data)), float(np.max(data)))
                axis.set_ticks(ticks, labels=[f"{t:g}" for t in ticks])
                axis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("cylinder volume [cm³]")
        ax.set_ylabel("cylinder pressure [bar]")
        ax.set_title("p-V diagram" + (" (log-log)" if log else ""))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="upper center")
    return _png(fig)


def _nice_log_ticks(lo: float, hi: float) -> list[float]:
    """1-2-5 ticks covering [lo, hi] (log axes label only decades otherwise)."""
    out = []
    for e in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1):
        out += [m * 10.0**e for m in (1, 2, 5) if lo <= m * 10.0**e <= hi]
    return out


def lifts(result) -> bytes:
    """Valve lift against crank angle, opening/closing marks, stop height, and the impact
    velocity of every seat and stop arrival (right axis); both routes."""
    fig, axes = _figure(10.5, 5.6, nrows=2, margins={"left": 0.07, "right": 0.62,
                                                      "bottom": 0.1, "top": 0.97,
                                                      "hspace": 0.22})
    for ax, valve in zip(axes, VALVE_NAMES, strict=True):
        stop = None
        for route, cyc in result.cycles.results.items():
            style = ROUTE_STYLE[route]
            ax.plot(cyc.theta_deg, np.asarray(getattr(cyc, f"{valve}_lift_m")) * 1e3,
                    lw=1.2, label=f"{route}: {result.valves.descriptions[route][valve]}",
                    **style)
            ev = getattr(cyc, f"{valve}_events")
            for angle, marker in ((ev.open_angle_deg, "^"), (ev.close_angle_deg, "v")):
                if angle is not None:
                    ax.axvline(angle, color=style["color"], ls=style["ls"], lw=0.7, alpha=0.7)
                    ax.plot([angle], [0.0], marker=marker, color=style["color"], ms=7,
                            ls="none")
            stop = cyc.inputs.suction.stop_lift_m if valve == "suction" else \
                cyc.inputs.discharge.stop_lift_m
        if stop is not None:
            ax.axhline(stop * 1e3, color="k", lw=1.0, ls="-.", label=f"stop {stop * 1e3:.2f} mm")
        _impacts(ax, result, valve)
        ax.set_xlim(0, 360)
        ax.set_xticks(range(0, 361, 45))
        ax.set_ylabel(f"{valve} lift [mm]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.1, 1.0))
    axes[0].tick_params(labelbottom=False)         # the same crank-angle axis as below
    axes[-1].set_xlabel("crank angle [deg] (0 = top dead centre); ^ opens, v closes")
    return _png(fig)


def _impacts(ax, result, valve: str) -> None:
    """Impact velocity of every seat (o) and stop (s) arrival, both routes in their colours,
    as stems on a right-hand axis of ``ax`` (explained in its label, not the legend: a legend
    entry per kind and route costs more drawing time than the stems)."""
    from reedsim.report.tables import impact_events

    right = ax.twinx()
    for route, cyc in result.cycles.results.items():
        events = impact_events(cyc, valve)
        for kind, marker in (("seat", "o"), ("stop", "s")):
            pts = [(e["crank_angle_deg"], e["velocity_m_s"]) for e in events if e["kind"] == kind]
            if not pts:
                continue
            x, y = np.asarray(pts).T
            color = ROUTE_STYLE[route]["color"]
            right.vlines(x, 0.0, y, color=color, lw=0.6, alpha=0.5)
            right.plot(x, y, ls="none", marker=marker, ms=4, mfc="none", color=color)
    from matplotlib.ticker import MaxNLocator

    right.set_ylim(bottom=0.0)
    right.yaxis.set_major_locator(MaxNLocator(4))
    right.set_ylabel("impact velocity [m/s]\n(o seat, □ stop)", fontsize=9)


def mass_flow(result) -> bytes:
    """Mass flow through each valve against crank angle (positive forward), both routes."""
    fig, (ax,) = _figure(7.6, 3.6, margins={"left": 0.09, "right": 0.98, "bottom": 0.14,
                                            "top": 0.91})
    for route, cyc in result.cycles.results.items():
        style = ROUTE_STYLE[route]
        for valve, lw in (("suction", 1.3), ("discharge", 0.9)):
            ax.plot(cyc.theta_deg, np.asarray(getattr(cyc, f"{valve}_mass_flow_kg_s")) * 1e3,
                    lw=lw, color=style["color"] if valve == "suction" else
                    ("C2" if route == "computed" else "C3"), ls=style["ls"],
                    label=f"{valve}, {route} route")
    ax.axhline(0.0, color="0.4", lw=0.6)
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 45))
    ax.set_xlabel("crank angle [deg]")
    ax.set_ylabel("mass flow [g/s] (forward > 0)")
    ax.set_title("valve mass flow")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    return _png(fig)


def flow_coefficients(result) -> bytes:
    """Cd_port = A_ef / A_port and Cf = A_fe / A_port against lift / d, each backend."""
    fig, axes = _figure(7.6, 3.8, ncols=2, margins={"left": 0.09, "right": 0.99,
                                                    "bottom": 0.13, "top": 0.92,
                                                    "wspace": 0.3})
    for i, valve in enumerate(VALVE_NAMES):
        table = result.flows.valves[valve].table
        analytic = result.valves.routes["analytic"][valve].flow
        d = table.port_diameter_m
        color = f"C{i}"
        rey = "" if table.reynolds_number is None else f", Re {table.reynolds_number:.0f}"
        for t, ls, mk, label in ((table, "-", "o", f"{table.backend} ({table.section}{rey})"),
                                 (analytic, "--", None, "analytic")):
            x = np.asarray(t.lift_m) / d
            axes[0].plot(x, np.asarray(t.effective_flow_area_m2) / t.port_area_m2, ls=ls,
                         marker=mk, ms=3, color=color, label=f"{valve}: {label}")
            axes[1].plot(x, np.asarray(t.effective_force_area_m2) / t.port_area_m2, ls=ls,
                         marker=mk, ms=3, color=color, label=f"{valve}: {label}")
    axes[0].set_ylabel("Cd_port = A_ef / A_port")
    axes[1].set_ylabel("Cf = A_fe / A_port")
    axes[0].set_title("effective flow area")
    axes[1].set_title("effective force area")
    for ax in axes:
        ax.set_xlabel("lift / port diameter")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    return _png(fig)


def flow_sections(result, *, n_lifts: int = 3) -> bytes | None:
    """The solved flow sections at a few lifts, with the free streamlines of the potential
    backend (its 'flow field': the jet boundaries); ``None`` when the backend is not potential.

    The free streamlines are the ones the flow stage kept with its result
    (``FlowResult.curves``); only a flow entry cached before they were kept has them solved
    again here."""
    from matplotlib.collections import LineCollection

    from geometry.sections import flow_section

    valves = [v for v in VALVE_NAMES if result.flows.valves[v].table.backend == "potential"]
    if not valves:
        return None
    fig, axes = _figure(7.6, 2.9 * len(valves), ncols=n_lifts, nrows=len(valves),
                        margins={"left": 0.07, "right": 0.98, "bottom": 0.1, "top": 0.93,
                                 "wspace": 0.3, "hspace": 0.35})
    for row, valve in enumerate(valves):
        flow = result.flows.valves[valve]
        table = flow.table
        settings = result.flows.settings.get(valve)
        if settings is not None:
            geometry = {"port_diameter_m": settings.port_diameter_m,
                        "reed_width_m": settings.reed_width_m,
                        "seat_land_width_m": settings.seat_land_width_m,
                        **(settings.section_options or {})}
        else:
            geometry = {"port_diameter_m": table.port_diameter_m,
                        "reed_width_m": result.geometries.valves[valve].width_m,
                        "seat_land_width_m":
                            result.case.get(f"{valve}_valve.port.seat_land_width_m")}
        kept = dict(flow.curves)
        picks = np.linspace(1, len(table.lift_m) - 1, n_lifts).round().astype(int)
        for col, k in enumerate(picks):
            ax = axes[row * n_lifts + col]
            lift = float(table.lift_m[k])
            s = flow_section(table.section, lift_m=lift, **geometry)
            v = np.vstack([s.vertices_m, s.vertices_m[:1]]) * 1e3
            ax.fill(v[:, 0], v[:, 1], color="#dbe9f6", lw=0)
            # walls black (the reed thicker), open boundaries grey: one collection each
            edges = np.stack([v[:-1], v[1:]], axis=1)
            tags = np.asarray(s.edge_tags)
            ax.add_collection(LineCollection(
                edges, colors=["0.6" if t in ("inlet", "outlet", "symmetry") else "k"
                               for t in tags],
                linewidths=np.where(tags == "reed", 1.2, 0.8)))
            for line in _free_streamlines(kept.get(lift), s, valve, lift):
                ax.plot(line[:, 0] * 1e3, line[:, 1] * 1e3, color="C3", lw=1.0)
            half = 0.5 * s.reed_width_m * 1e3
            ax.set_xlim(0.0, 1.7 * half)
            ax.set_ylim(-0.9 * half, lift * 1e3 + 0.9 * half)
            ax.set_aspect("equal")
            ax.set_title(f"{valve}, lift {lift * 1e3:.2f} mm", fontsize=8)
            ax.tick_params(labelsize=6)
            ax.set_xlabel("x [mm]", fontsize=7)
    return _png(fig)


def _free_streamlines(curves, section, valve: str, lift: float) -> list:
    """The two free streamlines ``(n, 2)`` [m] of a solved section: the flow stage's kept
    curves, else (an older cache entry) solved again here."""
    names = ("free_streamline_a", "free_streamline_b")
    if curves and all(n in curves for n in names):
        return [np.asarray(curves[n]) for n in names]
    from cfd.potential import solve_section

    try:
        sol = solve_section(section)
        return [np.column_stack([z.real, z.imag])
                for z in (sol.free_streamline(side) for side in ("a", "b"))]
    except Exception as exc:  # noqa: BLE001 - a figure, not a number
        logger.info("free streamline of %s at %.3g m not drawn: %s", valve, lift, exc)
        return []


def finite(x) -> bool:
    return x is not None and math.isfinite(float(x))
