"""The flow-field figure of docs/cfd.md: plenum-fed RANS at two lifts (issue 11, Docs).

    python benchmarks/figure_openfoam_flow_field.py [--out docs/img/openfoam_flow_field.png]

The default suction valve (d 6.5 mm, reed 9 mm, land 0.5 mm), axisymmetric, plenum-fed
(port d/2 long), k-omega SST, plenum Reynolds number 4e4 (``cfd.openfoam.solve``, mesh level
1), at lifts 0.1 d and 0.3 d (the default reed's peak lift, 1.95 mm). Each case is kept, its
last ``U`` is read at the cell centres (the same gmsh mesh rebuilt; the cell count is
checked) and drawn offscreen with matplotlib (Agg): speed over the ideal jet speed
``sqrt(2 dp0 / rho)`` (filled contours on the Delaunay triangles of the cell centres, the
triangles outside the fluid polygon masked), streamlines of the velocity interpolated to a
grid, the walls in grey, and the line ``u_r = 0`` of the gap and land region (dashed: where the
radial flow turns, the edge of the separation bubble over the seat land). The Cd and Cf of
each run are in the panel titles and in the JSON printed on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import re
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

D, W, S = 6.5e-3, 9e-3, 5e-4
LIFTS_D = (0.1, 0.3)
REYNOLDS = 4.0e4


def read_vectors(path: Path, n: int) -> np.ndarray:
    text = path.read_text()
    start = text.index("internalField")
    m = re.compile(r"nonuniform\s+List<vector>\s*(\d+)\s*\(").search(text, start)
    count = int(m.group(1))
    body = text[m.end():text.index("\n)", m.end())]
    values = np.array(re.findall(r"\(([^()]*)\)", body)[:count], dtype=object)
    out = np.array([list(map(float, v.split())) for v in values])
    if out.shape != (n, 3):
        raise SystemExit(f"{path}: {out.shape} vectors for {n} cells")
    return out


def solve_and_read(lift_ratio: float, work: Path) -> dict:
    from cfd.openfoam import build_mesh, reference_length_m, solve
    from geometry.sections import flow_section

    section = flow_section("axisymmetric", lift_m=lift_ratio * D, port_diameter_m=D,
                           reed_width_m=W, seat_land_width_m=S, inlet="plenum")
    result = solve(section, reynolds_number=REYNOLDS, inlet="plenum", keep_case=True,
                   work_dir=work)
    case = Path(result.info["case_dir"])
    scale = reference_length_m(section)
    mesh = build_mesh(section, scale, result.info["mesh_level"])
    last = max((p for p in case.iterdir() if p.is_dir() and p.name.isdigit()),
               key=lambda p: int(p.name))
    u = read_vectors(last / "U", mesh.n_cells)
    info = {k: result.info[k] for k in ("cd_port", "cf_port", "iterations", "cells",
                                        "solver_cpu_time_s", "attempts")}
    shutil.rmtree(case, ignore_errors=True)
    return {"section": section, "scale": scale, "centres": mesh.cell_centres_2d,
            "u": u, "lift_ratio": lift_ratio, **info}


def draw(runs: list, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.path import Path as MPath
    from matplotlib.tri import LinearTriInterpolator, Triangulation

    fig, axes = plt.subplots(1, len(runs), figsize=(10.0, 4.4), constrained_layout=True)
    levels = np.linspace(0.0, 1.1, 23)
    for ax, run in zip(axes, runs, strict=True):
        poly = np.asarray(run["section"].vertices_m) / run["scale"]
        fluid = MPath(poly)
        xy = run["centres"]
        ur, uz = run["u"][:, 0], run["u"][:, 2]
        speed = np.hypot(ur, uz)
        tri = Triangulation(xy[:, 0], xy[:, 1])
        mid = xy[tri.triangles].mean(axis=1)
        tri.set_mask(~fluid.contains_points(mid))
        h = run["lift_ratio"]
        window = (0.0, 1.3, -0.6, h + 0.75)
        filled = ax.tricontourf(tri, np.clip(speed, 0, 1.1), levels=levels, cmap="viridis")
        gr, gz = np.meshgrid(np.linspace(window[0], window[1], 160),
                             np.linspace(window[2], window[3], 160))
        inside = fluid.contains_points(np.c_[gr.ravel(), gz.ravel()]).reshape(gr.shape)
        fr = LinearTriInterpolator(tri, ur)(gr, gz)
        fz = LinearTriInterpolator(tri, uz)(gr, gz)
        fr = np.ma.masked_where(~inside | np.ma.getmaskarray(fr), fr)
        fz = np.ma.masked_where(~inside | np.ma.getmaskarray(fz), fz)
        ax.streamplot(gr, gz, fr.filled(np.nan), fz.filled(np.nan), density=1.4,
                      color="white", linewidth=0.5, arrowsize=0.6)
        near_gap = (gz > -0.05) & (gz < h + 0.01) & (gr > 0.45) & inside
        ax.contour(gr, gz, np.ma.masked_where(~near_gap, fr.filled(np.nan)), levels=[0.0],
                   colors="red", linewidths=1.0, linestyles="--")
        ax.fill(*_solid(poly, window).T, color="0.6", zorder=3)
        ax.set_xlim(window[0], window[1])
        ax.set_ylim(window[2], window[3])
        ax.set_aspect("equal")
        ax.set_xlabel("r / d")
        ax.set_ylabel("z / d")
        ax.set_title(f"h = {h:g} d: Cd {run['cd_port']:.3f}, Cf {run['cf_port']:.3f}",
                     fontsize=10)
    fig.colorbar(filled, ax=axes, shrink=0.85, label="speed / sqrt(2 dp0 / rho)")
    fig.suptitle("Plenum-fed RANS (k-omega SST, OpenFOAM v1912), default suction valve, "
                 f"Re {REYNOLDS:.0e}\nwhite: streamlines; red dashed: u_r = 0 (edge of the "
                 "separated flow over the seat land); grey: reed and valve plate", fontsize=9)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=100)
    os.replace(tmp, out)


def _solid(poly: np.ndarray, window) -> np.ndarray:
    """The solid parts in the window: the window rectangle minus the fluid polygon, drawn as
    one even-odd path (rectangle then the polygon)."""
    x0, x1, z0, z1 = window
    pad = 0.05
    rect = np.array([[x0 - pad, z0 - pad], [x1 + pad, z0 - pad], [x1 + pad, z1 + pad],
                     [x0 - pad, z1 + pad], [x0 - pad, z0 - pad]])
    clipped = np.clip(poly, [x0 - pad, z0 - pad], [x1 + pad, z1 + pad])
    return np.vstack([rect, clipped[::-1], clipped[-1:]])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1]
                                             / "docs" / "img" / "openfoam_flow_field.png"))
    parser.add_argument("--data", default=None,
                        help="a .pkl of the solved fields: read it when it exists (redraw "
                             "without OpenFOAM), else write it after the runs")
    args = parser.parse_args(argv)
    data = Path(args.data) if args.data else None
    if data is not None and data.is_file():
        runs = pickle.loads(data.read_bytes())
    else:
        with tempfile.TemporaryDirectory(prefix="reedsim-figure-") as work:
            runs = [solve_and_read(h, Path(work)) for h in LIFTS_D]
        if data is not None:
            data.write_bytes(pickle.dumps(runs))
    draw(runs, Path(args.out))
    summary = [{k: r[k] for k in ("lift_ratio", "cd_port", "cf_port", "iterations", "cells",
                                  "solver_cpu_time_s", "attempts")} for r in runs]
    sys.stdout.write(json.dumps({"out": args.out, "runs": summary,
                                 "load_average": os.getloadavg()}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
