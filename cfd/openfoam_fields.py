"""Reading the results of an openfoam section solve: A_ef, A_fe and diagnostics from the
integrals the solver printed (:func:`read_results`), the developed inlet's seat-plane pressure
as a cell-weight functional, y+ and OpenFOAM's ASCII field files (split from
:mod:`cfd.openfoam`, session 6).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from cfd.errors import FlowConvergenceError, FlowError
from cfd.openfoam_case import P0


def read_results(case: Path, mesh, section, scale: float, *, inlet: str, rans: bool,
                 values: dict) -> dict:
    """A_ef, A_fe (registry units) and diagnostics from the log's integrals ``values``:
    ``"inlet"`` the inlet flux (``sum(inlet) of phi``), ``"reed"`` the reed pressure force
    (``areaIntegrate(reed) of p``: the reed faces are horizontal with their normal along +z, so
    it is the axial force, the owner-cell pressure times the face area), and for a developed
    inlet ``"seat"`` the seat-plane pressure (the linear functional ``seat_plane_weights``
    printed as ``weightedSum(region0) of p``), each at the decision iteration or averaged
    over the decision window (``ResidualMonitor.record``). The fields the solver wrote when
    it stopped (some iterations later, depending on load) serve only y+."""
    factor = mesh.sector_factor
    q = -float(values["inlet"]) * factor  # inflow is negative flux through the inlet
    if inlet == "plenum":
        dp0 = P0
        seat_pressure = None
    else:
        seat_pressure = float(values["seat"])
        u_port = q / (section_port_area(section, scale))
        dp0 = seat_pressure + 0.5 * u_port**2
    if not dp0 > 0.0:
        raise FlowConvergenceError(f"openfoam, lift {section.lift_m:.6g} m: dp0 = {dp0:g} "
                                   f"<= 0 (case {case})")
    force = 0.0
    if "reed" in mesh.patches:
        a = mesh.face_area_vectors("reed")
        if np.any(np.abs(np.linalg.norm(a, axis=1) - a[:, 2]) > 1e-9 * np.abs(a[:, 2]).max()):
            raise FlowError(f"openfoam, section {section.name!r}: the reed faces are not all "
                            "horizontal with their normal along +z (the log's areaIntegrate "
                            "of p would not be the axial force)")
        force = float(values["reed"]) * factor
    a_ef = q / math.sqrt(2.0 * dp0)
    a_fe = force / dp0
    if section.kind == "planar":  # the half-section per unit depth -> full section
        a_ef, a_fe, q = 2.0 * a_ef, 2.0 * a_fe, 2.0 * q
    length_power = 2 if section.kind == "axisymmetric" else 1
    port = section_port_area(section, scale) * (2.0 if section.kind == "planar" else 1.0)
    info = {"dp0_nondim": dp0, "flow_rate_nondim": q, "cd_port": a_ef / port,
            "cf_port": a_fe / port}
    if seat_pressure is not None:
        info["seat_pressure_nondim"] = seat_pressure
    if rans:
        info["y_plus"] = read_y_plus(case)
    return {"a_ef": a_ef * scale**length_power, "a_fe": a_fe * scale**length_power,
            "info": info}


def section_port_area(section, scale: float) -> float:
    """Port cross-section of the half-section mesh (axisymmetric: 3D; planar: half width)."""
    if section.kind == "axisymmetric":
        return math.pi * (section.port_width_m / scale) ** 2 / 4.0
    return section.port_width_m / scale / 2.0


def seat_plane_weights(mesh, section, scale) -> np.ndarray:
    """Cell weights ``w`` with ``w . p`` = the section-mean pressure of the developed passage,
    fitted linearly in ``z`` and evaluated at ``z = 0``: eight bins from half a diameter above
    the inlet to one diameter below the seat, each bin's area-weighted mean pressure (axisym-
    metric: weighted by the radius too), an unweighted least-squares line through the bins;
    its intercept is linear in the bin means, hence in the cell pressures. Written into the
    case so the solver prints the seat pressure every iteration (cfd.openfoam_case)."""
    v = np.asarray(section.vertices_m) / scale
    z_inlet = float(min(v[[i, (i + 1) % len(v)], 1].min() for i in section.edges_tagged("inlet")))
    half = section.port_width_m / 2.0 / scale
    lo, hi = z_inlet + 0.5, -1.0
    x, z = mesh.cell_centres_2d[:, 0], mesh.cell_centres_2d[:, 1]
    w = mesh.cell_areas_2d * (x if section.kind == "axisymmetric" else 1.0)
    edges = np.linspace(lo, hi, 9)
    bins, zc = [], []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (z >= a) & (z < b) & (x < half)
        if np.any(sel):
            bins.append(np.where(sel, w, 0.0) / np.sum(w[sel]))
            zc.append(np.sum(w[sel] * z[sel]) / np.sum(w[sel]))
    if len(bins) < 2:
        raise FlowError(f"openfoam, section {section.name!r}: fewer than two cell bins in the "
                        "developed passage to fit the seat-plane pressure")
    zc = np.asarray(zc)
    n, sz, szz = len(zc), zc.sum(), float(np.sum(zc * zc))
    lam = (szz - zc * sz) / (n * szz - sz * sz)  # intercept = sum(lam * bin means)
    return np.sum(lam[:, None] * np.asarray(bins), axis=0)


def seat_plane_pressure(mesh, p, section, scale) -> float:
    """Section-mean pressure of the developed passage, fitted linearly in z, at z = 0
    (``seat_plane_weights`` applied to the cell pressures ``p``)."""
    return float(seat_plane_weights(mesh, section, scale) @ np.asarray(p, dtype=float))


def read_y_plus(case: Path) -> dict:
    """``{patch: {min, max, mean}}`` from the yPlus function object's last line per patch."""
    out: dict = {}
    for path in sorted(case.glob("postProcessing/yPlus/*/yPlus.dat")):
        for line in path.read_text().splitlines():
            if line.startswith("#") or not line.strip():
                continue
            parts = line.split()
            if len(parts) >= 5:
                out[parts[1]] = {"min": float(parts[2]), "max": float(parts[3]),
                                 "mean": float(parts[4])}
    return out


def _list_after(text: str, start: int, kind: str, n: int) -> np.ndarray:
    m = re.compile(r"(uniform|nonuniform\s+List<" + kind + r">)\s*").match(text, start)
    if m is None:
        raise FlowError(f"cannot read an OpenFOAM field value at offset {start}")
    pos = m.end()
    if m.group(1) == "uniform":
        value = float(re.match(r"([-+.\deE]+)", text[pos:]).group(1))
        return np.full(n, value)
    count = re.match(r"(\d+)\s*\(", text[pos:])
    body_start = pos + count.end()
    body_end = text.index(")", body_start)
    values = np.array(text[body_start:body_end].split(), dtype=float)
    if len(values) != int(count.group(1)):
        raise FlowError("OpenFOAM field list length mismatch")
    return values


def read_internal_scalar(path: Path, n: int) -> np.ndarray:
    text = path.read_text()
    start = text.index("internalField") + len("internalField")
    while text[start].isspace():
        start += 1
    values = _list_after(text, start, "scalar", n)
    if len(values) != n:
        raise FlowError(f"{path}: {len(values)} values for {n} cells")
    return values


def read_patch_scalar(path: Path, patch: str, n: int) -> np.ndarray:
    text = path.read_text()
    bf = text.index("boundaryField")
    m = re.compile(r"\n\s*" + re.escape(patch) + r"\s*\n\s*\{").search(text, bf)
    if m is None:
        raise FlowError(f"{path}: no patch {patch!r}")
    v = re.compile(r"\bvalue\s+").search(text, m.end())
    return _list_after(text, v.end(), "scalar", n)
