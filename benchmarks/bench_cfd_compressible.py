"""Compressible against incompressible RANS for the default discharge valve (issue 11 item 4).

    python benchmarks/bench_cfd_compressible.py [--ratios 0.8] [--out FILE.json]

The default case's discharge valve (d 4.5 mm, reed 6.5 mm, land 0.5 mm, axisymmetric,
plenum-fed, port d/2 long) at the lift of peak flow (the 1 mm stop), OpenFOAM v1912, mesh
level 1, k-omega SST:

1. simpleFoam (the ``openfoam`` backend) at the plenum Reynolds number of the operating state;
2. the operating pressure ratio of that row: the isentropic jet passing the rating point's
   mean open-valve mass flow through the incompressible A_ef (:mod:`cfd.compressible`);
3. rhoSimpleFoam (:mod:`cfd.openfoam_compressible`, Peng-Robinson R600a from CoolProp at the
   discharge state) at that ratio and at ``--ratios`` (default 0.8: jet Mach 0.6, the peak the
   issue quotes for the discharge side);

and prints / writes one JSON object: A_ef, A_fe, Cd, Cf of each run, the ratios
compressible / incompressible, the mass flow against the isentropic nozzle formula with the
incompressible A_ef, and ``solver_cpu_time_s`` (the load-free cost) of each run.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ratios", default="0.8",
                        help="extra pressure ratios p_out / p0, comma separated ('' for none)")
    parser.add_argument("--eos", default="PengRobinsonGas")
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    from cfd.compressible import GasState, jet_mach, nozzle_mass_flow, pressure_ratio
    from cfd.openfoam import solve
    from cfd.openfoam_compressible import coolprop_gas, solve_compressible
    from geometry.sections import flow_section
    from reedsim.case import default_case_text, from_text
    from reedsim.case.operating import operating_flow

    case = from_text(default_case_text())
    op = operating_flow(case, "discharge")
    valve = case.discharge_valve
    section = flow_section("axisymmetric", lift_m=valve.stop_lift_m,
                           port_diameter_m=valve.port.diameter_m,
                           reed_width_m=valve.reed.width_m,
                           seat_land_width_m=valve.port.seat_land_width_m, inlet="plenum")
    gas = coolprop_gas(case.operating_point.refrigerant, op.pressure_pa, op.temperature_k)
    state = GasState(op.mass_flow_kg_s, op.pressure_pa, op.density_kg_m3, op.kappa)
    out = {"valve": "discharge", "lift_m": section.lift_m, "operating_flow": op.to_dict(),
           "gas": gas.__dict__, "load_average": os.getloadavg()}

    def reynolds(ratio):  # plenum Re on the ideal velocity of the incompressible formula
        dp = (1.0 - ratio) * op.pressure_pa
        return (2.0 * dp * op.density_kg_m3) ** 0.5 * section.port_diameter_m / op.viscosity_pa_s

    mach0 = 0.2  # first guess of the operating row's Mach number (potential table: 0.175)
    inc = solve(section, reynolds_number=reynolds(pressure_ratio(mach0, op.kappa)),
                inlet="plenum", mesher="gmsh")  # the compressible run's mesh
    a_inc = inc.effective_flow_area
    mach_op, choked = jet_mach(op.mass_flow_kg_s / a_inc, state)
    ratio_op = pressure_ratio(mach_op, op.kappa)
    port = 3.141592653589793 * section.port_diameter_m**2 / 4.0
    out["incompressible"] = {"a_ef_m2": a_inc, "a_fe_m2": inc.effective_force_area,
                             "cd_port": a_inc / port, "cf_port": inc.effective_force_area / port,
                             "reynolds_number": inc.reynolds_number,
                             **{k: inc.info[k] for k in ("iterations", "solver_cpu_time_s",
                                                         "cells", "relaxation", "attempts")}}
    out["operating_row"] = {"gap_mach_number": mach_op, "choked": choked,
                            "pressure_ratio": ratio_op}
    ratios = [ratio_op] + [float(r) for r in args.ratios.split(",") if r.strip()]
    out["compressible"] = []
    for ratio in ratios:
        res = solve_compressible(section, gas, pressure_ratio=ratio, equation_of_state=args.eos)
        rho0 = res["info"]["stagnation_density_kg_m3"]
        nozzle = nozzle_mass_flow(a_inc, GasState(1.0, op.pressure_pa, rho0, op.kappa),
                                  ratio * op.pressure_pa)
        from cfd.compressible import mach_from_pressure_ratio

        out["compressible"].append({
            "pressure_ratio": ratio, "jet_mach_number": mach_from_pressure_ratio(ratio, op.kappa),
            "a_ef_m2": res["a_ef_m2"], "a_fe_m2": res["a_fe_m2"], "cd_port": res["cd_port"],
            "cf_port": res["cf_port"], "mass_flow_kg_s": res["mass_flow_kg_s"],
            "a_ef_over_incompressible": res["a_ef_m2"] / a_inc,
            "a_fe_over_incompressible": res["a_fe_m2"] / inc.effective_force_area,
            "mass_flow_over_nozzle_with_incompressible_a_ef": res["mass_flow_kg_s"] / nozzle,
            **{k: res["info"][k] for k in ("iterations", "solver_cpu_time_s", "cells",
                                           "mass_balance", "stagnation_density_kg_m3",
                                           "coolprop_density_kg_m3", "reynolds_number_ideal",
                                           "temperature_min_k", "pressure_min_pa",
                                           "integral_spread")}})
        print(json.dumps(out["compressible"][-1]), file=sys.stderr, flush=True)
    text = json.dumps(out, indent=1, default=float)
    if args.out:
        Path(args.out).write_text(text + "\n")
    sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
