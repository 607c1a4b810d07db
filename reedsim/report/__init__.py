"""The report stage: report.html (figures embedded), report.txt (its sign-off tables as text),
results.json, CSVs, meshes and fields.

:func:`run` is ``reedsim run``: the pipeline (:func:`reedsim.pipeline.compute`), then
:func:`write_outputs` into a staging folder that replaces the output folder in one rename
(:mod:`reedsim.report.publish`).
Figures of the meshes, the modes and the flow fields (matplotlib, :mod:`reedsim.report.render`)
depend only on the cached geometry, FEM and flow results and are cached with them; the
figures of the cycle are cached under a hash of the exact data they draw
(:func:`reedsim.report.plots.cycle_figure_data`); every figure key holds the matplotlib
version, so a warm run neither imports matplotlib nor draws.
"""

from __future__ import annotations

import logging
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from reedcore import plain as p
from reedcore.atomic import write_text
from reedsim import __version__
from reedsim.case import Case
from reedsim.case.settings import VALVE_NAMES
from reedsim.pipeline import Context, NullProgress, PipelineResult, compute
from reedsim.pipeline.cache import Codec, StageCache, stage_key
from reedsim.pipeline.codecs import png as check_png
from reedsim.report.publish import (
    OUTPUT_MARKER,
    OutputError,
    check_target,
    make_staging,
    publish,
    write_manifest,
)

__all__ = ["OUTPUT_MARKER", "REPORT_NAME", "RESULTS_NAME", "TEXT_REPORT_NAME", "OutputError",
           "run", "write_outputs"]

logger = logging.getLogger(__name__)

REPORT_NAME = "report.html"
TEXT_REPORT_NAME = "report.txt"
RESULTS_NAME = "results.json"
#: how the mode figures are drawn: matplotlib (default, no VTK window) or pyvista (VTK)
RENDERERS = ("matplotlib", "pyvista")


def run(case: Case, out_dir: str | Path, *, cache: StageCache | None = None,
        progress=None, figures: bool = True, overwrite: bool = False,
        renderer: str = "matplotlib") -> PipelineResult:
    """Run the pipeline and write the report folder ``out_dir`` (all or nothing).

    Everything is written into a staging folder beside ``out_dir`` which then replaces it
    (:mod:`reedsim.report.publish`); on any error the staging folder is removed and
    ``out_dir`` is untouched. An existing ``out_dir`` must be empty or an earlier reedsim
    output holding only the files of its manifest, unless ``overwrite``.

    Beside the stages (issue 16, docs/pipeline.md "Performance"): when numba's cache lacks
    the kernels, a second process compiles them (:mod:`reedsim.pipeline.precompile`) while
    this one meshes, solves the plates and flow tables and draws the valve figures; else the
    valve figures are drawn in a second process (:mod:`reedsim.report.draw`) while this one
    solves the cycles. The inlet states the shell balance visits are kept on disk
    (:func:`rom._cache.store_states`), so a later run with warm property tables does not
    import CoolProp. Neither changes a number or a figure byte.
    """
    from reedsim.pipeline import precompile
    from rom import _cache, _compile

    t_start = time.perf_counter()
    out = Path(out_dir).absolute()
    check_target(out, overwrite=overwrite)
    staging = make_staging(out)
    ctx = Context(cache=cache, progress=progress or NullProgress())
    drawn = _Drawn()

    def before_cycle(modes, flows):
        parts = _Parts(modes.meshes.geometries, modes.meshes, modes, flows)
        keys = {v: _render_key(parts, v, renderer) for v in VALVE_NAMES}
        missing = {v: k for v, k in keys.items()
                   if ctx.cache is None or not ctx.cache.path("render", k).exists()}
        if missing and not _compile.running() and renderer == "matplotlib":
            from reedsim.report import draw  # on the other core, beside the cycles

            drawn.drawing = draw.start(parts, missing, renderer)
        if drawn.drawing is None:   # here (the other core compiles the kernels)
            drawn.figures = {k: _render_valve(parts, v, renderer) for v, k in missing.items()}

    precompile.start()   # the kernels compile on the other core while the stages run
    stored = _cache.states_stored()
    _cache.store_states()  # the inlet states the balance visits: no CoolProp import next time
    try:
        result = compute(case, ctx=ctx, before_cycle=before_cycle if figures else None)
        write_outputs(result, staging, ctx=ctx, figures=figures, t_start=t_start,
                      renderer=renderer, drawn=drawn)
        write_manifest(staging, __version__)
        publish(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    finally:
        _compile.stop()   # not needed (a run that found every cycle in the stage cache)
        drawn.close()
        _cache.store_states(stored)
    return PipelineResult(**{**result.__dict__, "records": tuple(ctx.records)})


class _Drawn:
    """Valve figures drawn before the cycles (:func:`run`): in this process, or in the
    drawing process (:mod:`reedsim.report.draw`), read back when first asked for."""

    def __init__(self):
        self.figures: dict = {}     # figure key -> PNGs
        self.drawing = None         # a draw.Drawing not read back yet

    def take(self, key: str):
        """The figures of ``key`` (once), or ``None``: not drawn, or the drawing failed."""
        if key not in self.figures and self.drawing is not None:
            drawing, self.drawing = self.drawing, None
            self.figures.update(drawing.result() or {})
        return self.figures.pop(key, None)

    def close(self) -> None:
        if self.drawing is not None:
            self.drawing.close()
            self.drawing = None


@dataclass(frozen=True)
class _Parts:
    """What the valve figures are drawn from (a run's results before its cycles)."""

    geometries: object
    meshes: object
    modes: object
    flows: object


def _render_key(result, valve: str, renderer: str) -> str:
    """The stage-cache key of one valve's figures (mesh, modes, flow fields)."""
    from reedsim.report.render import RENDER_FORMAT

    extra = {}
    if renderer == "pyvista":       # the default's keys stay as they were
        from reedsim.report.render_vtk import pyvista_version

        extra = {"renderer": renderer, "pyvista": pyvista_version()}
    return stage_key("render", modes=result.modes.keys[valve], flow=result.flows.keys[valve],
                     matplotlib=_matplotlib_version(), format=RENDER_FORMAT, **extra)


def write_outputs(result, folder: Path, *, ctx, figures: bool = True,
                  t_start: float | None = None, renderer: str = "matplotlib",
                  drawn: _Drawn | None = None) -> list[str]:
    """Write every output of ``result`` into ``folder``; returns the file names.
    ``renderer``: one of :data:`RENDERERS` (``"pyvista"`` draws the mode figures with VTK);
    ``drawn``: valve figures drawn already (:func:`run`)."""
    from reedsim.report.files import (
        results_dict,
        write_fields,
        write_meshes,
        write_results_json,
        write_tables,
    )
    from reedsim.report.html import build_html
    from reedsim.report.text import report_text

    t_start = time.perf_counter() if t_start is None else t_start

    def warnings():  # the stages' and the renders' (read when results.json is written)
        return list(ctx.cache.warnings) if ctx.cache is not None else list(result.warnings)

    ctx.begin("report", 4 + (2 * len(VALVE_NAMES) + 5 if figures else 0))
    files = write_tables(result, folder)
    ctx.progress.step("tables")
    files += write_meshes(result, folder, ctx=ctx)
    ctx.progress.step("meshes")
    files += write_fields(result, folder, ctx=ctx)
    ctx.progress.step("fields")
    images = build_images(result, ctx, renderer=renderer, drawn=drawn) if figures else None
    files += [REPORT_NAME, TEXT_REPORT_NAME, RESULTS_NAME]
    data = results_dict(result, records=ctx.records, figures=figures, files=files,
                        total_seconds=time.perf_counter() - t_start,
                        cache_warnings=warnings())
    write_text(folder / REPORT_NAME, build_html(data, images))
    write_text(folder / TEXT_REPORT_NAME, report_text(data))
    ctx.end("report")
    data = results_dict(result, records=ctx.records, figures=figures, files=files,
                        total_seconds=time.perf_counter() - t_start,
                        cache_warnings=warnings())
    write_results_json(folder / RESULTS_NAME, data)
    ctx.progress.step("results.json")
    return files


def build_images(result, ctx, *, renderer: str = "matplotlib",
                 drawn: _Drawn | None = None) -> dict:
    """Figures by report section: ``{"mesh": [(png, alt, caption)], ...}``; ``drawn``: valve
    figures drawn already (used on a cache miss instead of drawing)."""
    from reedsim.report import plots
    from reedsim.report.render import RENDER_FORMAT

    drawn = _Drawn() if drawn is None else drawn
    images = {"mesh": [], "modes": [], "flow": [], "motion": [], "cycle": []}
    for valve in VALVE_NAMES:
        key = _render_key(result, valve, renderer)

        def draw(v=valve, k=key):
            pngs = drawn.take(k)
            return _render_valve(result, v, renderer) if pngs is None else pngs

        pngs = ctx.cached("render", f"{valve} renders", key, draw, RENDERS)
        images["mesh"].append((pngs["mesh"], f"{valve} reed mesh",
                               f"{valve} reed: mesh on the planform with port disk, seat land "
                               "and clamp line"))
        ctx.progress.step(f"render {valve} mesh")
        images["modes"].append((pngs["modes"], f"{valve} reed modes",
                                f"{valve} reed: first plate modes, warped (exaggerated) and "
                                "coloured by deflection (off-axis view), nodal lines black"))
        ctx.progress.step(f"render {valve} modes")
        if "fields" in pngs:
            lifts = ", ".join(f"{lift * 1e3:.2f}" for lift in pngs["fields"]["lifts_m"])
            images["flow"].append((pngs["fields"]["png"], f"{valve} flow fields at {lifts} mm",
                                   f"{valve}: flow field coloured by speed at lifts {lifts} mm "
                                   "(one colour scale)"))
    key = stage_key("flow-plots", flows=dict(result.flows.keys),
                    matplotlib=_matplotlib_version(), format=RENDER_FORMAT)
    images["flow"] += ctx.cached("render", "flow plots", key, lambda: _flow_plots(result),
                                 FLOW_PLOTS)
    ctx.progress.step("flow plots")
    key = stage_key("cycle-figures", data=plots.data_digest(plots.cycle_figure_data(result)),
                    matplotlib=_matplotlib_version(), format=RENDER_FORMAT)
    pngs = ctx.cached("render", "cycle figures", key, lambda: plots.cycle_figures(result),
                      CYCLE_FIGURES)
    images["cycle"].append((pngs["pv_diagram"], "p-V diagram",
                            "cylinder pressure against volume, linear and log-log (compression "
                            "and re-expansion are near straight lines on log axes)"))
    ctx.progress.step("p-V")
    images["motion"].append((pngs["lifts"], "valve lifts and impacts",
                             "valve lift against crank angle: opening (^) and closing (v) marks, "
                             "stop height dash-dotted; impact velocity of every seat (o) and "
                             "stop (s) arrival on the right axis"))
    ctx.progress.step("lifts")
    images["cycle"].append((pngs["mass_flow"], "mass flow",
                            "mass flow through the valves (reverse flow negative)"))
    ctx.progress.step("mass flow")
    return images


def _matplotlib_version() -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("matplotlib")
    except PackageNotFoundError:  # pragma: no cover - a dependency
        return None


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


def _renders_from_plain(tree) -> dict:
    out = {name: check_png(p.field(tree, name, "renders"), f"renders.{name}")
           for name in ("mesh", "modes")}
    if "fields" in tree:
        fields = tree["fields"]
        if not isinstance(fields, dict) or set(fields) != {"lifts_m", "png"}:
            raise p.PlainDataError("renders.fields: expected the fields lifts_m and png")
        out["fields"] = {"lifts_m": list(p.numbers(fields["lifts_m"], "renders.fields.lifts_m")),
                         "png": check_png(fields["png"], "renders.fields.png")}
    if set(tree) - {"mesh", "modes", "fields"}:
        raise p.PlainDataError(f"renders: unexpected fields {sorted(set(tree))}")
    return out


def _cycle_figures_from_plain(tree) -> dict:
    from reedsim.report.plots import CYCLE_FIGURES as names

    if not isinstance(tree, dict) or list(tree) != list(names):
        raise p.PlainDataError(f"cycle figures: expected the fields {list(names)}")
    return {name: check_png(tree[name], f"cycle figures.{name}") for name in names}


def _flow_plots_from_plain(tree) -> list:
    out = []
    for i, item in enumerate(p.sequence(tree, "flow plots")):
        blob, alt, caption = p.sequence(item, f"flow plots[{i}]", length=3)
        out.append((check_png(blob, f"flow plots[{i}]"), p.string(alt, f"flow plots[{i}].alt"),
                    p.string(caption, f"flow plots[{i}].caption")))
    return out


#: how the renders are cached: PNG bytes (checked by signature), lifts, captions
RENDERS = Codec("report.renders", lambda value: value, _renders_from_plain)
FLOW_PLOTS = Codec("report.flow_plots", lambda value: value, _flow_plots_from_plain)
CYCLE_FIGURES = Codec("report.cycle_figures", lambda value: value, _cycle_figures_from_plain)


def _render_valve(result, valve: str, renderer: str = "matplotlib") -> dict:
    from reedsim.report.render import render_fields, render_mesh, render_modes

    if renderer == "pyvista":
        from reedsim.report.render_vtk import render_modes
    out = {"mesh": render_mesh(result.meshes.valves[valve], title=valve),
           "modes": render_modes(result.modes.valves[valve], title=valve)}
    flow = result.flows.valves[valve]
    if flow.fields:
        half = 0.5 * float(result.geometries.valves[valve].width_m)
        if flow.table.section == "planar":
            half -= 0.25 * flow.table.port_diameter_m        # W_2D = W - d / 2
        picks = sorted({0, len(flow.fields) // 2, len(flow.fields) - 1})
        shown = [flow.fields[i] for i in picks]
        out["fields"] = {"lifts_m": [float(lift) for lift, _ in shown],
                         "png": render_fields(
                             shown, title=f"{valve}: {flow.table.backend} flow field, "
                             "speed (section coordinates)",
                             focus=lambda lift: (0.0, 1.7 * half, -0.9 * half,
                                                 lift + 0.9 * half))}
    return out
