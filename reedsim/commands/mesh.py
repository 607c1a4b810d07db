"""``reedsim mesh [CASE] [--valve suction|discharge] [--out DIR] [--json]``: mesh the reeds.

Translates the case's ``[<valve>.reed]``, ``[<valve>.port]`` and ``[<valve>.mesh]`` into
:mod:`geometry` calls (the geometry stage never sees the case), meshes each reed, prints nodes,
elements, area, minimum angle and tags, and with ``--out`` writes ``<valve>.msh`` (gmsh 2.2,
physical tags 1 clamp, 10 plate, 11 port, 12 land) and ``<valve>.vtu``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from reedcore.atomic import atomic_path
from reedsim.case import Case
from reedsim.commands._common import (
    VALVE_CHOICES,
    add_case_argument,
    load_case,
    output_dir,
    print_report,
)

if TYPE_CHECKING:  # heavy imports (gmsh) only when a command runs: the CLI starts fast
    from geometry import ReedGeometry, ReedMesh

NAME = "mesh"
HELP = "mesh the reed planforms (gmsh) and report nodes, elements, area, quality and tags"


def add_arguments(parser) -> None:
    add_case_argument(parser)
    parser.add_argument("--valve", choices=sorted(VALVE_CHOICES), default=None,
                        help="mesh only this valve (default: both)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="write <valve>.msh and <valve>.vtu into this folder")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


def geometry_from_valve(case: Case, valve_name: str) -> ReedGeometry:
    """The :class:`ReedGeometry` of ``valve_name`` ("suction_valve" or "discharge_valve").

    The port centre is ``(center_from_clamp_m, 0)`` in the reed frame: on the reed axis for
    parametric shapes, on the line through the middle of the clamped edge for CAD files.
    """
    from geometry import Port, read_cad, reed_geometry

    valve = getattr(case, valve_name)
    reed, port = valve.reed, valve.port
    p = Port((port.center_from_clamp_m, 0.0), port.diameter_m, port.seat_land_width_m)
    if reed.shape == "file":
        clamp = None
        if reed.clamp_point_1 is not None:
            clamp = (tuple(reed.clamp_point_1), tuple(reed.clamp_point_2))
        return read_cad(case.resolve_path(reed.file), unit=reed.file_unit, clamp_line=clamp,
                        port=p, stop_lift_m=valve.stop_lift_m, thickness_m=reed.thickness_m)
    return reed_geometry(reed.shape, free_length_m=reed.free_length_m, width_m=reed.width_m,
                         thickness_m=reed.thickness_m, port=p, stop_lift_m=valve.stop_lift_m,
                         neck_width_m=reed.neck_width_m, neck_length_m=reed.neck_length_m,
                         fillet_radius_m=reed.fillet_radius_m)


def mesh_from_valve(case: Case, valve_name: str) -> ReedMesh:
    """Geometry and mesh of one valve, with the case's ``[<valve>.mesh]`` sizes and order."""
    from geometry import mesh_reed

    m = getattr(case, valve_name).mesh
    return mesh_reed(geometry_from_valve(case, valve_name), element_size_m=m.element_size_m,
                     refined_size_m=m.refined_size_m, order=m.order)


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


def run(args) -> int:
    case = load_case(args)
    out = output_dir(args.out)
    names = [VALVE_CHOICES[args.valve]] if args.valve else list(VALVE_CHOICES.values())
    report = {}
    for name in names:
        mesh = mesh_from_valve(case, name)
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
