"""``reedsim modal [CASE] [--valve suction|discharge] [--modes N] [--element E] [--json]
[--out DIR]``: plate modes of the reeds, referred to the port centre.

Meshes each reed with the case's ``[<valve>.mesh]`` settings (the pipeline's stages, as
``reedsim run``), solves the Kirchhoff plate with ``[<valve>.fem] element`` and ``modes``, and
prints per mode the frequency, type, modal mass and stiffness at the port and eta, then the
static stiffnesses (point force and port pressure) beside ``k_1`` and ``k_1 / eta_1``.
``--out`` writes ``<valve>_modes.vtu`` with the mode shapes.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import TYPE_CHECKING

from reedsim.cli._common import (
    VALVE_CHOICES,
    add_case_argument,
    load_case,
    output_dir,
    print_report,
)

if TYPE_CHECKING:  # scipy.sparse and the FEM only when a command runs: the CLI starts fast
    from fem import StructuralModel

NAME = "modal"
HELP = "plate FEM modes of the reeds: frequencies, types, modal mass and stiffness at the port"

#: lift at which the static bending stress is reported [m]
STRESS_REPORT_LIFT_M = 1e-3


def add_arguments(parser) -> None:
    add_case_argument(parser)
    parser.add_argument("--valve", choices=sorted(VALVE_CHOICES), default=None,
                        help="only this valve (default: both)")
    parser.add_argument("--modes", type=int, default=None, metavar="N",
                        help="number of modes (default: [<valve>.fem] modes)")
    parser.add_argument("--element", choices=("morley", "argyris"), default=None,
                        help="plate element (default: [<valve>.fem] element)")
    parser.add_argument("--json", action="store_true", help="print the mode table as JSON")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="write <valve>_modes.vtu (mode shapes) into this folder")


def structural_models(case, valve: str | None, *, n_modes: int | None = None,
                      element: str | None = None) -> dict:
    """``{valve: StructuralModel}`` through the pipeline's geometry, mesh and modes stages (the
    same translation of the case as ``reedsim run``; no cache), with the overrides."""
    from reedsim.case.settings import modal_settings
    from reedsim.pipeline import plate_models

    valves = (valve,) if valve else tuple(VALVE_CHOICES)
    settings = {v: modal_settings(case, v, n_modes=n_modes, element=element) for v in valves}
    return plate_models(case, valves, settings=settings)


def _report(model: StructuralModel) -> dict:
    out = model.to_dict()
    m1 = model.modes[0]
    out["k1_n_per_m"] = m1.modal_stiffness_n_per_m
    out["k1_over_eta1_n_per_m"] = (None if m1.eta_port is None
                                   else m1.modal_stiffness_n_per_m / m1.eta_port)
    peak = model.static_stress(STRESS_REPORT_LIFT_M, load="port")
    out["static_stress_per_mm_lift_pa"] = peak.von_mises_pa
    out["static_stress_location_m"] = list(peak.location_m)
    return out


def _fmt(v, scale=1.0, spec=".4g"):
    return "-" if v is None else format(v * scale, spec)


def _text(name: str, r: dict) -> str:
    lines = [f"{name}: plate FEM ({r['element']}, {r['ndofs']} dofs), port area "
             f"{r['port_area_m2'] * 1e6:.4f} mm^2, mass {r['total_mass_kg'] * 1e3:.4f} g",
             f"  {'mode':>4} {'f [Hz]':>10} {'type':>8} {'m_port [g]':>11} {'k_port [N/m]':>13}"
             f" {'eta':>7}"]
    for k in range(len(r["frequencies_hz"])):
        lines.append(
            f"  {k + 1:>4} {r['frequencies_hz'][k]:>10.2f} {r['mode_types'][k]:>8} "
            f"{_fmt(r['modal_mass_kg'][k], 1e3):>11} {_fmt(r['modal_stiffness_n_per_m'][k]):>13}"
            f" {_fmt(r['eta_port'][k], 1, '.4f'):>7}")
    lines += [
        f"  static stiffness, point force at the port centre: "
        f"{r['static_stiffness_point_n_per_m']:.4g} N/m (k_1 = {_fmt(r['k1_n_per_m'])} N/m)",
        f"  static stiffness, pressure on the port disk:      "
        f"{r['static_stiffness_port_n_per_m']:.4g} N/m (k_1/eta_1 = "
        f"{_fmt(r['k1_over_eta1_n_per_m'])} N/m)",
        f"  peak bending stress per mm of lift (port pressure): "
        f"{r['static_stress_per_mm_lift_pa'] / 1e6:.1f} MPa at "
        f"({r['static_stress_location_m'][0] * 1e3:.2f}, "
        f"{r['static_stress_location_m'][1] * 1e3:.2f}) mm",
        f"  modes entering the port-driven valve model: "
        f"{', '.join(str(i + 1) for i in r['port_modes'])}",
    ]
    return "\n".join(lines) + "\n"


def _warnings(case, valve: str, model) -> list[str]:
    """Modes the mesh does not resolve; a mesh too coarse for the reed."""
    from reedsim.case.settings import geometry_settings, mesh_settings, modal_settings
    from reedsim.pipeline import detail

    mesh, material = mesh_settings(case, valve), modal_settings(case, valve)
    thickness = geometry_settings(case, valve).thickness_m
    out = detail.unresolved_modes(valve, model, element_size_m=mesh.element_size_m,
                                  thickness_m=thickness,
                                  youngs_modulus_pa=material.youngs_modulus_pa,
                                  poisson_ratio=material.poisson_ratio,
                                  density_kg_m3=material.density_kg_m3)
    if model.fields is not None:  # the meshed reed's extent (a CAD reed has no case width)
        points = model.fields.points_m
        span = points.max(axis=0) - points.min(axis=0)
        box = SimpleNamespace(free_length_m=float(span[0]), width_m=float(span[1]))
        out += detail.coarse_mesh(valve, box, element_size_m=mesh.element_size_m)
    return out


def run(args) -> int:
    import sys

    from fem.export import write_modes_vtu

    case = load_case(args)
    out = output_dir(args.out)
    report = {}
    models = structural_models(case, args.valve, n_modes=args.modes, element=args.element)
    for valve, model in models.items():
        name = VALVE_CHOICES[valve]
        report[name] = _report(model)
        report[name]["warnings"] = _warnings(case, valve, model)
        for message in report[name]["warnings"]:
            sys.stderr.write(f"reedsim modal: warning: {message}\n")
        if out is not None:
            report[name]["files"] = [str(write_modes_vtu(model, out / f"{name}_modes.vtu"))]
    print_report(report, _text, as_json=args.json)
    return 0
