"""``reedsim mesh [CASE] [--valve suction|discharge] [--out DIR] [--json]``: mesh the reeds.

Runs the pipeline's geometry and mesh stages (:mod:`reedsim.pipeline.stages`, the same
translation of the case as ``reedsim run``) for each reed, prints nodes,
elements, area, minimum angle and tags, and with ``--out`` writes ``<valve>.msh`` (gmsh 2.2,
physical tags 1 clamp, 10 plate, 11 port, 12 land) and ``<valve>.vtu``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from reedcore.atomic import atomic_path
from reedsim.cli._common import (
    VALVE_CHOICES,
    add_case_argument,
    load_case,
    output_dir,
    print_report,
)

if TYPE_CHECKING:  # heavy imports (gmsh) only when a command runs: the CLI starts fast
    from geometry import ReedMesh

NAME = "mesh"
HELP = "mesh the reed planforms (gmsh) and report nodes, elements, area, quality and tags"


def add_arguments(parser) -> None:
    add_case_argument(parser)
    parser.add_argument("--valve", choices=sorted(VALVE_CHOICES), default=None,
                        help="mesh only this valve (default: both)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="write <valve>.msh and <valve>.vtu into this folder")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


def _write_mesh(mesh: ReedMesh, out: Path, stem: str) -> list[str]:
    written = []
    msh = mesh.to_meshio()
    for suffix, fmt in ((".msh", "gmsh22"), (".vtu", "vtu")):
        target = out / f"{stem}{suffix}"
        with atomic_path(target) as tmp:
            if fmt == "gmsh22":
                msh.write(tmp, file_format=fmt, binary=False)
            else:
                msh.write(tmp, file_format=fmt)
        written.append(str(target))
    return written


def _text(name: str, s: dict) -> str:
    t = s["tags"]
    return (f"{name}: {s['nodes']} nodes, {s['triangles']} triangles (order {s['order']}), "
            f"area {s['area_m2'] * 1e6:.4f} mm^2 (geometry {s['geometry_area_m2'] * 1e6:.4f}), "
            f"min angle {s['min_angle_deg']:.1f} deg\n"
            f"  tags: clamp {t['clamp']} edges ({s['clamp_length_m'] * 1e3:.3f} mm), "
            f"port {t['port']} triangles ({s['port_area_m2'] * 1e6:.4f} mm^2), "
            f"land {t['land']} triangles ({s['land_area_m2'] * 1e6:.4f} mm^2), "
            f"port centre node {s['port_center_node']}\n")


def meshes(case, valve: str | None):
    """The reed meshes of ``valve`` (``None``: both) through the pipeline's stages (no cache)."""
    from reedsim.pipeline import geometry_stage, mesh_stage

    valves = (valve,) if valve else tuple(VALVE_CHOICES)
    return mesh_stage(case, geometry_stage(case, valves=valves))


def run(args) -> int:
    case = load_case(args)
    out = output_dir(args.out)
    report = {}
    for valve, mesh in meshes(case, args.valve).valves.items():
        name = VALVE_CHOICES[valve]
        summary = mesh.summary()
        g = mesh.geometry
        summary.update(source_file=g.source_file, source_unit=g.source_unit,
                       thickness_m=g.thickness_m, free_length_m=g.free_length_m,
                       width_m=g.width_m)
        if out is not None:
            summary["files"] = _write_mesh(mesh, out, name)
        report[name] = summary
    print_report(report, _text, as_json=args.json)
    return 0
