"""The numeric outputs of a run: results.json, CSV traces and tables, meshes and fields."""

from __future__ import annotations

import functools
import io
import json
import platform
import tempfile
from pathlib import Path

import numpy as np

from reedcore import plain
from reedcore.atomic import atomic_path, write_bytes
from reedcore.atomic import write_text as write_atomic
from reedcore.jsontools import jsonable
from reedsim import __version__
from reedsim.case.settings import VALVE_NAMES
from reedsim.pipeline.cache import Codec
from reedsim.pipeline.codecs import file_name
from reedsim.report.checks import calibration_header, report_warnings
from reedsim.report.tables import (
    entitlement_rows,
    operating_point,
    port_flow,
    valve_parameters,
    valve_stress,
)
from reedsim.report.text import cycle_traces_csv

VERSION_PACKAGES = ("numpy", "scipy", "numba", "CoolProp", "scikit-fem", "gmsh", "meshio",
                    "matplotlib", "pyvista", "vtk")


@functools.cache
def versions() -> dict:
    """Versions of Python, reedsim and the libraries behind the numbers and figures."""
    from importlib import metadata

    out = {"reedsim": __version__, "python": platform.python_version()}
    for name in VERSION_PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def route_summary(result, route: str) -> dict:
    """The ``reedsim cycle --json`` figures of one route, with its entitlement (flat)."""
    cyc = result.cycles.results[route]
    summary = cyc.summary()
    summary["entitlement"] = result.entitlements.values[route].flat()
    return summary


def results_dict(result, *, records, total_seconds: float, figures: bool, files,
                 cache_warnings=None) -> dict:
    """Everything results.json holds (plain JSON types; NaN becomes null).

    ``cache_warnings``: every cache warning of the run, the report's renders included
    (default: those of the stages, ``result.warnings``)."""
    from reedsim.pipeline import PRIMARY_ROUTE, ROUTES
    from reedsim.pipeline.status import cycle_status

    case = result.case
    routes = {}
    for route in ROUTES:
        routes[route] = {
            "valves": dict(result.valves.descriptions[route]),
            "summary": route_summary(result, route),
            "entitlement": entitlement_rows(result, route),
        }
        status = cycle_status(routes[route]["summary"]).to_dict()
        routes[route].update(status)
        routes[route]["summary"].update(status)   # as in `reedsim cycle --json`
    out = {
        "status": routes[PRIMARY_ROUTE]["status"],
        "status_reason": routes[PRIMARY_ROUTE]["status_reason"],
        "model_warnings": list(getattr(result, "model_warnings", ())),
        "flow_comparison": getattr(result, "flow_comparison", None),
        "reedsim_version": __version__,
        "case": case.source,
        "case_hash": case.hash(),
        "primary_route": PRIMARY_ROUTE,
        "summary": routes[PRIMARY_ROUTE]["summary"],
        "operating_point": operating_point(result),
        "routes": routes,
        "valves": {v: valve_dict(result, v) for v in VALVE_NAMES},
        "provenance": {
            "case": case.source,
            "case_hash": case.hash(),
            "versions": dict(versions()),
            "stages": [r.to_dict() for r in records],
            "cache_dir": result.cache_dir,
            "cache_enabled": result.cache_dir is not None,
            "cache_warnings": list(result.warnings if cache_warnings is None
                                   else cache_warnings),
            "total_seconds": total_seconds,
            "figures": figures,
        },
        "files": sorted(files),
    }
    out = jsonable(out)
    out["report_warnings"] = report_warnings(out, calibration=calibration_header(case.source))
    return out


def valve_dict(result, valve: str) -> dict:
    geo = result.geometries.valves[valve]
    mesh = result.meshes.valves[valve]
    flow = result.flows.valves[valve]
    analytic = result.valves.routes["analytic"][valve].flow
    return {
        "geometry": {"free_length_m": geo.free_length_m, "width_m": geo.width_m,
                     "thickness_m": geo.thickness_m, "area_m2": geo.area_m2,
                     "stop_lift_m": geo.stop_lift_m, "source_file": geo.source_file,
                     "source_unit": geo.source_unit},
        "mesh": mesh.summary(),
        "structure": result.modes.valves[valve].to_dict(),
        "flow": {**flow.table.to_dict(), "notes": list(flow.notes)},
        "analytic_flow": {"lifts_m": analytic.lift_m,
                          "effective_flow_area_m2": analytic.effective_flow_area_m2,
                          "effective_force_area_m2": analytic.effective_force_area_m2,
                          "port_area_m2": analytic.port_area_m2},
        "routes": {route: _valve_model_dict(result.valves.routes[route][valve])
                   for route in result.valves.routes},
        "parameters": valve_parameters(result, valve),
        "stress": valve_stress(result, valve),
        "port_flow": port_flow(result, valve),
    }


def _valve_model_dict(model) -> dict:
    return {"structure": model.structure, "flow_backend": model.flow.backend,
            "modes": [{"frequency_hz": m.frequency_hz, "phi_port": m.phi_port,
                       "gamma_port": m.gamma_port, "mode_type": m.mode_type,
                       "damping_ratio": m.damping_ratio} for m in model.modes],
            "static_stiffness_n_per_m": model.static_stiffness_n_per_m,
            "modal_mass_kg": model.modal_mass_kg,
            "modal_stiffness_n_per_m": model.modal_stiffness_n_per_m}


def write_results_json(path: Path, data: dict) -> None:
    write_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _csv(header: list[str], columns) -> str:
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    np.savetxt(buf, np.column_stack([np.asarray(c, float) for c in columns]), delimiter=",",
               fmt="%.9g")
    return buf.getvalue()


def write_tables(result, folder: Path) -> list[str]:
    """CSV traces of both routes, flow tables and mode tables; returns the names written."""
    from reedsim.pipeline import PRIMARY_ROUTE, ROUTES

    names = []
    for route in ROUTES:
        name = "cycle_traces.csv" if route == PRIMARY_ROUTE else f"cycle_traces_{route}.csv"
        write_atomic(folder / name, cycle_traces_csv(result.cycles.results[route]))
        names.append(name)
    for valve in VALVE_NAMES:
        table = result.flows.valves[valve].table
        name = f"flow_{valve}_{table.backend}.csv"
        table.to_csv(folder / name)
        names.append(name)
        a = result.valves.routes["analytic"][valve].flow
        name = f"flow_{valve}_analytic.csv"
        write_atomic(folder / name, _csv(
            ["lift_m", "effective_flow_area_m2", "effective_force_area_m2", "cd", "cf"],
            [a.lift_m, a.effective_flow_area_m2, a.effective_force_area_m2,
             np.asarray(a.effective_flow_area_m2) / a.port_area_m2,
             np.asarray(a.effective_force_area_m2) / a.port_area_m2]))
        names.append(name)
        names.append(_write_mode_table(result.modes.valves[valve], folder, valve))
    return names


def _write_mode_table(model, folder: Path, valve: str) -> str:
    d = model.to_dict()
    lines = ["mode,frequency_hz,mode_type,phi_port,gamma_port,eta_port,modal_mass_kg,"
             "modal_stiffness_n_per_m,in_valve_model"]
    for k in range(len(d["frequencies_hz"])):
        row = [k + 1, d["frequencies_hz"][k], d["mode_types"][k], d["phi_port"][k],
               d["gamma_port"][k], d["eta_port"][k], d["modal_mass_kg"][k],
               d["modal_stiffness_n_per_m"][k], int(k in d["port_modes"])]
        lines.append(",".join("" if v is None else (f"{v:.9g}" if isinstance(v, float) else str(v))
                              for v in row))
    name = f"modes_{valve}.csv"
    write_atomic(folder / name, "\n".join(lines) + "\n")
    return name


def _cached_files(ctx, item: str, key: str, make) -> dict[str, bytes]:
    """File name -> bytes from ``make()``, cached in the render stage under ``key``."""
    return ctx.cached("render", item, key, make, MESH_FILES) if ctx is not None else make()


def _write_files(folder: Path, sub: str, blobs: dict[str, bytes]) -> list[str]:
    (folder / sub).mkdir(exist_ok=True)
    for name, blob in blobs.items():
        _write_bytes(folder / sub / name, blob)
    return [f"{sub}/{name}" for name in blobs]


def write_meshes(result, folder: Path, *, ctx=None) -> list[str]:
    """``<valve>.msh`` (gmsh 2.2) and ``<valve>.vtu`` meshes, ``<valve>_modes.vtu`` shapes.

    The file contents depend only on the mesh and the modes, so they are cached with them."""
    from reedsim.pipeline.cache import stage_key

    names = []
    for valve in VALVE_NAMES:
        key = stage_key("mesh-files", modes=result.modes.keys[valve], format=1)
        names += _write_files(folder, "meshes", _cached_files(
            ctx, f"{valve} mesh files", key, lambda v=valve: _mesh_files(result, v)))
    return names


def _mesh_files_from_plain(tree) -> dict[str, bytes]:
    if not isinstance(tree, dict) or not tree:
        raise plain.PlainDataError("mesh files: expected a table of file names")
    return {file_name(name, "mesh files"): plain.raw_bytes(blob, f"mesh files.{name}")
            for name, blob in tree.items()}


#: how the mesh and field files are cached: plain file names and their bytes
MESH_FILES = Codec("report.mesh_files", lambda value: value, _mesh_files_from_plain)


def _mesh_files(result, valve: str) -> dict[str, bytes]:
    from fem.export import write_modes_vtu

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        msh = result.meshes.valves[valve].to_meshio()
        _write_meshio(msh, tmp / f"{valve}.msh", "gmsh22")
        _write_meshio(msh, tmp / f"{valve}.vtu", "vtu")
        write_modes_vtu(result.modes.valves[valve], tmp / f"{valve}_modes.vtu")
        return {p.name: p.read_bytes() for p in sorted(tmp.iterdir())}


def _write_bytes(target: Path, blob: bytes) -> None:
    write_bytes(target, blob)


def write_fields(result, folder: Path, *, ctx=None) -> list[str]:
    """Flow fields the backend returned (meshio meshes), one .vtu per valve and lift.

    The file contents depend only on the flow result, so they are cached with it (compressing
    them is most of the time of writing them)."""
    from reedsim.pipeline.cache import stage_key

    names = []
    for valve in VALVE_NAMES:
        if not result.flows.valves[valve].fields:
            continue
        key = stage_key("field-files", flow=result.flows.keys[valve], format=1)
        names += _write_files(folder, "fields", _cached_files(
            ctx, f"{valve} field files", key, lambda v=valve: _field_files(result, v)))
    return names


def _field_files(result, valve: str) -> dict[str, bytes]:
    flow = result.flows.valves[valve]
    with tempfile.TemporaryDirectory() as tmp:
        out = {}
        for lift, mesh in flow.fields:
            target = Path(tmp) / f"{valve}_{flow.table.backend}_lift_{lift * 1e6:.0f}um.vtu"
            _write_meshio(mesh, target, "vtu")
            out[target.name] = target.read_bytes()
        return out


def _write_meshio(mesh, target: Path, fmt: str) -> None:
    with atomic_path(target) as tmp:
        if fmt == "gmsh22":
            mesh.write(tmp, file_format=fmt, binary=False)
        else:
            mesh.write(tmp, file_format=fmt)
