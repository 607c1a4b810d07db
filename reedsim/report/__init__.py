"""The report stage: report.html (figures embedded), results.json, CSVs, meshes and fields.

:func:`write_outputs` writes everything into one folder (the pipeline's staging folder).
Renders of the meshes, the modes and the flow fields depend only on the cached geometry, FEM
and flow results and are cached with them; the cycle figures are drawn every run.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

from reedsim.build import VALVE_NAMES
from reedsim.cache import stage_key
from reedsim.commands._common import write_atomic

logger = logging.getLogger(__name__)

REPORT_NAME = "report.html"
RESULTS_NAME = "results.json"


def write_outputs(result, folder: Path, *, ctx, figures: bool = True,
                  t_start: float | None = None) -> list[str]:
    """Write every output of ``result`` into ``folder``; returns the file names."""
    from reedsim.report.files import (
        results_dict,
        write_fields,
        write_meshes,
        write_results_json,
        write_tables,
    )
    from reedsim.report.html import build_html

    t_start = time.perf_counter() if t_start is None else t_start
    ctx.begin("report", 4 + (2 * len(VALVE_NAMES) + 5 if figures else 0))
    files = write_tables(result, folder)
    ctx.progress.step("tables")
    files += write_meshes(result, folder, ctx=ctx)
    ctx.progress.step("meshes")
    files += write_fields(result, folder)
    ctx.progress.step("fields")
    images = build_images(result, ctx) if figures else None
    files += [REPORT_NAME, RESULTS_NAME]
    data = results_dict(result, records=ctx.records, figures=figures, files=files,
                        total_seconds=time.perf_counter() - t_start)
    write_atomic(folder / REPORT_NAME, build_html(data, images))
    ctx.end("report")
    data = results_dict(result, records=ctx.records, figures=figures, files=files,
                        total_seconds=time.perf_counter() - t_start)
    write_results_json(folder / RESULTS_NAME, data)
    ctx.progress.step("results.json")
    return files


def build_images(result, ctx) -> dict:
    """Figures by report section: ``{"mesh": [(png, alt, caption)], ...}``."""
    from reedsim.report import plots
    from reedsim.report.render import RENDER_FORMAT

    images = {"mesh": [], "modes": [], "flow": [], "cycle": []}
    for valve in VALVE_NAMES:
        key = stage_key("render", modes=result.modes.keys[valve],
                        flow=result.flows.keys[valve], format=RENDER_FORMAT)
        pngs = ctx.cached("render", f"{valve} renders", key,
                          lambda v=valve: _render_valve(result, v), dict)
        images["mesh"].append((pngs["mesh"], f"{valve} reed mesh",
                               f"{valve} reed: mesh with port disk, seat land and clamp line "
                               "(off-axis view)"))
        ctx.progress.step(f"render {valve} mesh")
        images["modes"].append((pngs["modes"], f"{valve} reed modes",
                                f"{valve} reed: first plate modes, warped (exaggerated) and "
                                "coloured by deflection"))
        ctx.progress.step(f"render {valve} modes")
        for lift, png in pngs.get("fields", ()):
            images["flow"].append((png, f"{valve} flow field at {lift * 1e3:.2f} mm",
                                   f"{valve}: flow field at lift {lift * 1e3:.2f} mm"))
    key = stage_key("flow-plots", flows=dict(result.flows.keys), format=RENDER_FORMAT)
    images["flow"] += ctx.cached("render", "flow plots", key, lambda: _flow_plots(result), list)
    ctx.progress.step("flow plots")
    images["cycle"].append((plots.pv_diagram(result), "p-V diagram",
                            "cylinder pressure against volume, linear and log-log (compression "
                            "and re-expansion are near straight lines on log axes)"))
    ctx.progress.step("p-V")
    images["cycle"].append((plots.lifts(result), "valve lifts",
                            "valve lift against crank angle: opening (^) and closing (v) marks, "
                            "stop height dash-dotted"))
    ctx.progress.step("lifts")
    images["cycle"].append((plots.mass_flow(result), "mass flow",
                            "mass flow through the valves (reverse flow negative)"))
    ctx.progress.step("mass flow")
    return images


def _flow_plots(result) -> list:
    from reedsim.report import plots

    out = [(plots.flow_coefficients(result), "flow coefficients",
            "Cd_port and Cf against lift / d, each backend computed and the analytic table")]
    sections = plots.flow_sections(result)
    if sections is not None:
        out.append((sections, "flow sections",
                    "planar flow sections at a few lifts with the free streamlines of the "
                    "potential solution (the jet boundaries, red)"))
    return out


def _render_valve(result, valve: str) -> dict:
    from reedsim.report.render import render_field, render_mesh, render_modes

    out = {"mesh": render_mesh(result.meshes.valves[valve], title=valve),
           "modes": render_modes(result.modes.valves[valve], title=valve)}
    flow = result.flows.valves[valve]
    if flow.fields:
        half = 0.5 * float(result.geometries.valves[valve].width_m)
        if flow.table.section == "planar":
            half -= 0.25 * flow.table.port_diameter_m        # W_2D = W - d / 2
        picks = sorted({0, len(flow.fields) // 2, len(flow.fields) - 1})
        out["fields"] = []
        for i in picks:
            lift, mesh = flow.fields[i]
            focus = (0.0, 1.7 * half, -0.9 * half, lift + 0.9 * half)
            out["fields"].append((lift, render_field(
                mesh, title=f"{valve}, {flow.table.backend}, lift {lift * 1e3:.2f} mm",
                focus=focus)))
    return out
