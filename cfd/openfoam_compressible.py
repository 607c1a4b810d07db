"""One compressible steady RANS run of a plenum-fed valve section (rhoSimpleFoam, issue 11
item 4): how much the incompressible A_ef and A_fe change at the operating pressure ratio.

The flow tables are incompressible. This module solves one section with OpenFOAM's
``rhoSimpleFoam`` (steady, compressible, k-omega SST) on the mesh of the incompressible
backend (:func:`cfd.openfoam.build_mesh`, scaled to
metres), with the same patches and turbulence set-up, in SI units:

* **gas**: Peng-Robinson equation of state (``PengRobinsonGas``, critical temperature,
  pressure, volume and acentric factor of the fluid), ideal-gas ``cp`` at the upstream
  temperature (``hConst``; OpenFOAM adds the Peng-Robinson departure), constant viscosity and
  conductivity (``polynomialTransport`` with one coefficient), all from CoolProp by the caller
  (:class:`CompressibleGas`); or ``equation_of_state="perfectGas"`` (molecular weight and
  ``cp`` only);
* **inlet** (far boundary of the upstream plenum): total pressure ``p0``, total temperature
  ``T0``; **outlet**: static pressure ``p_out = ratio p0`` (``totalPressure`` with ``p0 =
  p_out``: entrained fluid enters at rest, as the incompressible outlet); walls adiabatic;
* **read back**: the mass flow ``mdot`` (the inlet's ``phi``, kg/s) and the reed force
  ``F = integral (p - p_out) dA``; then, as the cycle uses ``A_ef``
  (``docs/interfaces.md``, "Use in the cycle"),
  ``A_ef = mdot / nozzle_mass_flow(1 m^2, p0, rho0, kappa, p_out)`` (the isentropic nozzle
  formula of :mod:`cfd.compressible`, ``rho0`` the solved gas's stagnation density read on the
  upstream plenum's far boundary, ``kappa = cp / cv`` of the upstream CoolProp state) and
  ``A_fe = F / (p0 - p_out)``.

At a pressure ratio near 1 both reduce to the incompressible definitions
(``A_ef = mdot / sqrt(2 rho0 dp0)``), which is the test of the set-up.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from cfd.compressible import GasState, nozzle_mass_flow
from cfd.errors import FlowConvergenceError, FlowError
from cfd.openfoam import (
    DEFAULT_MAX_ITERATIONS,
    RESIDUAL_TARGETS,
    _run,
    build_mesh,
    find_openfoam,
    reference_length_m,
)
from cfd.openfoam_case import MIXING_LENGTH, TURBULENT_INTENSITY, ambient_turbulence
from cfd.openfoam_fields import read_internal_scalar, read_patch_scalar, read_y_plus
from cfd.openfoam_mesh import WALL_TAGS, foam_header, write_polymesh
from cfd.openfoam_monitor import STEADY_TOLERANCE, STEADY_WINDOW, ResidualMonitor

EQUATIONS_OF_STATE = ("PengRobinsonGas", "perfectGas")
#: residual ceilings: the incompressible ones plus the enthalpy
COMPRESSIBLE_TARGETS = {**RESIDUAL_TARGETS, "h": 1e-2}
#: under-relaxation (SIMPLE, not SIMPLEC: the compressible pressure equation with
#: ``transonic no``): p 0.3, rho 0.05, U 0.5, h, k, omega 0.5
RELAXATION = {"p": 0.3, "rho": 0.05, "U": 0.5, "h": 0.5, "turbulence": 0.5}


@dataclass(frozen=True)
class CompressibleGas:
    """The gas of a compressible run (SI): upstream stagnation state and properties.

    ``density_kg_m3`` and ``kappa`` (``cp / cv``) of the real gas at ``(p0, T0)`` define the
    isentropic nozzle against which ``A_ef`` is measured; ``cp_ideal_j_kg_k`` is the ideal-gas
    heat capacity (OpenFOAM's ``hConst`` ``Cp``); ``critical_*`` and ``acentric_factor`` are
    the Peng-Robinson parameters."""

    stagnation_pressure_pa: float
    stagnation_temperature_k: float
    density_kg_m3: float
    kappa: float
    molar_mass_kg_mol: float
    cp_ideal_j_kg_k: float
    viscosity_pa_s: float
    conductivity_w_m_k: float
    critical_temperature_k: float
    critical_pressure_pa: float
    critical_molar_volume_m3_mol: float
    acentric_factor: float

    def state(self) -> GasState:
        return GasState(1.0, self.stagnation_pressure_pa, self.density_kg_m3, self.kappa)


def coolprop_gas(fluid: str, pressure_pa: float, temperature_k: float) -> CompressibleGas:
    """:class:`CompressibleGas` of ``fluid`` at ``(p, T)`` from CoolProp (HEOS)."""
    from CoolProp import CoolProp as CP

    st = CP.AbstractState("HEOS", fluid)
    st.update(CP.PT_INPUTS, float(pressure_pa), float(temperature_k))
    return CompressibleGas(
        stagnation_pressure_pa=float(pressure_pa), stagnation_temperature_k=float(temperature_k),
        density_kg_m3=st.rhomass(), kappa=st.cpmass() / st.cvmass(),
        molar_mass_kg_mol=st.molar_mass(), cp_ideal_j_kg_k=st.cp0mass(),
        viscosity_pa_s=st.viscosity(), conductivity_w_m_k=st.conductivity(),
        critical_temperature_k=st.T_critical(), critical_pressure_pa=st.p_critical(),
        critical_molar_volume_m3_mol=1.0 / st.rhomolar_critical(),
        acentric_factor=st.acentric_factor())


def solve_compressible(section, gas: CompressibleGas, *, pressure_ratio: float,
                       mesh_level: int = 1, equation_of_state: str = "PengRobinsonGas",
                       max_iterations: int = DEFAULT_MAX_ITERATIONS, keep_case: bool = False,
                       work_dir: str | Path | None = None, mesher: str = "gmsh") -> dict:
    """Solve a plenum-fed ``section`` (lengths in metres) with rhoSimpleFoam at
    ``p_out / p0 = pressure_ratio``; returns ``a_ef_m2``, ``a_fe_m2``, ``mass_flow_kg_s``,
    ``cd_port``, ``cf_port`` and ``info`` (3D values: axisymmetric sections only).

    ``mesher`` (:func:`cfd.openfoam.build_mesh`) defaults to ``"gmsh"``, the mesh this check
    was validated on: on the structured block mesh the default discharge lift is a limit
    cycle, which rhoSimpleFoam does not settle in 2000 iterations (inlet flux spread 1.8 %);
    compare with the incompressible :func:`cfd.openfoam.solve` on the same ``mesher``."""
    where = f"openfoam compressible, lift {section.lift_m:.6g} m"
    if section.kind != "axisymmetric" or getattr(section, "inlet", None) != "plenum":
        raise FlowError(f"{where}: needs an axisymmetric plenum-fed section "
                        "(flow_section('axisymmetric', inlet='plenum', ...))")
    if not (math.isfinite(pressure_ratio) and 0.0 < pressure_ratio < 1.0):
        raise FlowError(f"{where}: pressure_ratio = {pressure_ratio!r}: expected 0 < p_out / p0 "
                        "< 1")
    if equation_of_state not in EQUATIONS_OF_STATE:
        raise FlowError(f"{where}: equation_of_state = {equation_of_state!r}: expected one of "
                        f"{EQUATIONS_OF_STATE}")
    install = find_openfoam()
    exe = shutil.which("rhoSimpleFoam")
    if exe is None:
        raise FlowError(f"{where}: rhoSimpleFoam is not on PATH (OpenFOAM {install.version})")
    started = time.perf_counter()
    d = reference_length_m(section)
    mesh = build_mesh(section, d, mesh_level, mesher)
    mesh = replace(mesh, points=np.asarray(mesh.points) * d)  # metres
    p0, p_out = gas.stagnation_pressure_pa, pressure_ratio * gas.stagnation_pressure_pa
    case = Path(tempfile.mkdtemp(prefix=f"reedsim-rhosimple-h{section.lift_m:.4g}-",
                                 dir=None if work_dir is None else str(work_dir)))
    write_polymesh(mesh, case)
    u_ref = math.sqrt(2.0 * (p0 - p_out) / gas.density_kg_m3)
    _write_case(case, mesh, gas, p_out=p_out, u_ref=u_ref, length=d,
                max_iterations=int(max_iterations), equation_of_state=equation_of_state)
    monitor = ResidualMonitor(COMPRESSIBLE_TARGETS,
                              tolerance=_tolerances(section, p0, p_out))
    settings = _Targets(COMPRESSIBLE_TARGETS)
    log, record = _run(install, case, section, settings, executable=exe, monitor=monitor)
    if not record["converged"]:
        raise FlowConvergenceError(
            f"{where}: rhoSimpleFoam did not converge in {max_iterations} iterations (last "
            f"initial residuals {record['residuals']}, integral spread "
            f"{record['integral_spread']}); case kept in {case}; see {log}")
    result = _read(case, mesh, section, gas, p_out)
    result["info"].update(
        iterations=record["iterations"], residuals=record["residuals"],
        integral_spread=record["integral_spread"],
        solver_cpu_time_s=record["solver_cpu_time_s"], cells=mesh.n_cells,
        wall_time_s=round(time.perf_counter() - started, 2), pressure_ratio=pressure_ratio,
        equation_of_state=equation_of_state, mesh_level=mesh_level, mesher=mesher,
        openfoam_version=install.version, y_plus=read_y_plus(case),
        reynolds_number_ideal=gas.density_kg_m3 * u_ref * d / gas.viscosity_pa_s)
    if keep_case:
        result["info"]["case_dir"] = str(case)
    else:
        shutil.rmtree(case, ignore_errors=True)
    return result


@dataclass(frozen=True)
class _Targets:
    residual_targets: dict


def _tolerances(section, p0, p_out) -> dict:
    """The monitor watches ``integral p dA`` over the reed (absolute pressure); its allowed
    spread is the incompressible one of the gauge force ``(p - p_out)`` scaled by the
    estimated gauge / absolute force ratio (gauge force about ``dp0 A_port``)."""
    d = reference_length_m(section)
    reed_area = math.pi * (section.reed_width_m / 2.0) ** 2
    gauge = (p0 - p_out) * math.pi * d * d / 4.0
    ratio = gauge / (gauge + p_out * reed_area)
    return {"inlet": STEADY_TOLERANCE["inlet"], "reed": STEADY_TOLERANCE["reed"] * ratio}


def _read(case: Path, mesh, section, gas: CompressibleGas, p_out: float) -> dict:
    time_dir = max((p for p in case.iterdir() if p.is_dir() and _number(p.name) > 0),
                   key=lambda p: _number(p.name))
    p = read_internal_scalar(time_dir / "p", mesh.n_cells)
    factor = mesh.sector_factor
    phi_in = read_patch_scalar(time_dir / "phi", "inlet", len(mesh.patch_faces("inlet")))
    phi_out = read_patch_scalar(time_dir / "phi", "outlet", len(mesh.patch_faces("outlet")))
    mdot = -float(np.sum(phi_in)) * factor
    sz = mesh.face_area_vectors("reed")[:, 2]
    force = float(np.sum((p[mesh.patch_owner("reed")] - p_out) * sz)) * factor
    dp0 = gas.stagnation_pressure_pa - p_out
    # the solved gas's stagnation density: on the far inlet of the upstream plenum (speeds
    # there are ~1e-3 of the jet's, so static = stagnation to ~1e-6); Peng-Robinson differs
    # from CoolProp's reference equation by about 1 % for R600a at the discharge state
    rho_in = read_patch_scalar(time_dir / "rho", "inlet", len(mesh.patch_faces("inlet")))
    areas = np.linalg.norm(mesh.face_area_vectors("inlet"), axis=1)
    rho0 = float(np.sum(rho_in * areas) / np.sum(areas))
    state = GasState(1.0, gas.stagnation_pressure_pa, rho0, gas.kappa)
    a_ef = mdot / nozzle_mass_flow(1.0, state, p_out)
    a_fe = force / dp0
    port = math.pi * reference_length_m(section) ** 2 / 4.0
    t = read_internal_scalar(time_dir / "T", mesh.n_cells)
    return {"a_ef_m2": a_ef, "a_fe_m2": a_fe, "mass_flow_kg_s": mdot,
            "cd_port": a_ef / port, "cf_port": a_fe / port,
            "info": {"mass_balance": (float(np.sum(phi_out)) * factor - mdot) / mdot,
                     "stagnation_density_kg_m3": rho0,
                     "coolprop_density_kg_m3": gas.density_kg_m3,
                     "a_ef_incompressible_formula_m2": mdot / math.sqrt(2.0 * rho0 * dp0),
                     "temperature_min_k": float(t.min()), "pressure_min_pa": float(p.min())}}


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return -1.0


# ---------------------------------------------------------------------------------------------
# case dictionaries (SI)
# ---------------------------------------------------------------------------------------------


def _write_case(case: Path, mesh, gas: CompressibleGas, *, p_out, u_ref, length,
                max_iterations, equation_of_state) -> None:
    for sub in ("0", "constant", "system"):
        (case / sub).mkdir(parents=True, exist_ok=True)
    patches = {name: ptype for name, (ptype, _, _) in mesh.patches.items()}
    k_nd, omega_nd = ambient_turbulence(0.0)
    k, omega = k_nd * u_ref**2, omega_nd * u_ref / length
    p0, t0 = gas.stagnation_pressure_pa, gas.stagnation_temperature_k
    fields = {
        "U": ("volVectorField", "[0 1 -1 0 0 0 0]", "uniform (0 0 0)", _bcs(patches, {
            "wall": "type noSlip;",
            "inlet": "type pressureInletOutletVelocity;\nvalue uniform (0 0 0);",
            "outlet": "type pressureInletOutletVelocity;\nvalue uniform (0 0 0);"})),
        "p": ("volScalarField", "[1 -1 -2 0 0 0 0]", f"uniform {p_out!r}", _bcs(patches, {
            "wall": "type zeroGradient;",
            "inlet": f"type totalPressure;\np0 uniform {p0!r};\nvalue uniform {p0!r};",
            "outlet": f"type totalPressure;\np0 uniform {p_out!r};\nvalue uniform {p_out!r};"})),
        "T": ("volScalarField", "[0 0 0 1 0 0 0]", f"uniform {t0!r}", _bcs(patches, {
            "wall": "type zeroGradient;",
            "inlet": f"type totalTemperature;\nT0 uniform {t0!r};\ngamma {gas.kappa!r};\n"
                     f"value uniform {t0!r};",
            "outlet": f"type inletOutlet;\ninletValue uniform {t0!r};\nvalue uniform {t0!r};"})),
        "k": ("volScalarField", "[0 2 -2 0 0 0 0]", f"uniform {k!r}", _bcs(patches, {
            "wall": f"type kqRWallFunction;\nvalue uniform {k!r};",
            "inlet": f"type turbulentIntensityKineticEnergyInlet;\nintensity "
                     f"{TURBULENT_INTENSITY!r};\nvalue uniform {k!r};",
            "outlet": f"type inletOutlet;\ninletValue uniform {k!r};\nvalue uniform {k!r};"})),
        "omega": ("volScalarField", "[0 0 -1 0 0 0 0]", f"uniform {omega!r}", _bcs(patches, {
            "wall": f"type omegaWallFunction;\nvalue uniform {omega!r};",
            "inlet": f"type turbulentMixingLengthFrequencyInlet;\nmixingLength "
                     f"{MIXING_LENGTH * length!r};\nvalue uniform {omega!r};",
            "outlet": f"type inletOutlet;\ninletValue uniform {omega!r};\n"
                      f"value uniform {omega!r};"})),
        "nut": ("volScalarField", "[0 2 -1 0 0 0 0]", "uniform 0", _bcs(patches, {
            "wall": "type nutkWallFunction;\nvalue uniform 0;",
            "inlet": "type calculated;\nvalue uniform 0;",
            "outlet": "type calculated;\nvalue uniform 0;"})),
        "alphat": ("volScalarField", "[1 -1 -1 0 0 0 0]", "uniform 0", _bcs(patches, {
            "wall": "type compressible::alphatWallFunction;\nPrt 0.85;\nvalue uniform 0;",
            "inlet": "type calculated;\nvalue uniform 0;",
            "outlet": "type calculated;\nvalue uniform 0;"})),
    }
    for name, (cls, dims, internal, bcs) in fields.items():
        body = "\n".join(f"    {patch}\n    {{\n{_indent(bc)}\n    }}"
                         for patch, bc in bcs.items())
        (case / "0" / name).write_text(
            foam_header(cls, name, "0") + f"dimensions {dims};\n\ninternalField {internal};\n\n"
            f"boundaryField\n{{\n{body}\n}}\n")
    (case / "constant" / "thermophysicalProperties").write_text(
        foam_header("dictionary", "thermophysicalProperties", "constant")
        + _thermo(gas, equation_of_state))
    (case / "constant" / "turbulenceProperties").write_text(
        foam_header("dictionary", "turbulenceProperties", "constant")
        + "simulationType RAS;\nRAS\n{\n    RASModel kOmegaSST;\n    turbulence on;\n"
        "    printCoeffs off;\n}\n")
    (case / "system" / "controlDict").write_text(_control_dict(patches, max_iterations))
    (case / "system" / "fvSchemes").write_text(_SCHEMES)
    (case / "system" / "fvSolution").write_text(_solution(p0))


def _bcs(patches: dict, free: dict) -> dict:
    out = {}
    for name, ptype in patches.items():
        if ptype in ("empty", "wedge", "symmetry"):
            out[name] = f"type {ptype};"
        else:
            out[name] = free["wall" if name in WALL_TAGS else name]
    return out


def _indent(text: str) -> str:
    return "\n".join("        " + line for line in text.strip().splitlines())


def _thermo(gas: CompressibleGas, equation_of_state: str) -> str:
    """heRhoThermo: Peng-Robinson with one-coefficient polynomials (constant ideal-gas cp,
    viscosity and conductivity; the combination v1912 offers), or a perfect gas with
    constant cp and viscosity (``const`` transport, Prandtl number from the gas)."""
    mu, kappa, cp = gas.viscosity_pa_s, gas.conductivity_w_m_k, gas.cp_ideal_j_kg_k
    zeros = " 0" * 7
    if equation_of_state == "PengRobinsonGas":
        models = "    transport polynomial;\n    thermo hPolynomial;\n"
        eos = (f"    equationOfState\n    {{\n        Tc {gas.critical_temperature_k!r};\n"
               f"        Vc {gas.critical_molar_volume_m3_mol * 1e3!r};\n"  # m^3/kmol
               f"        Pc {gas.critical_pressure_pa!r};\n"
               f"        omega {gas.acentric_factor!r};\n    }}\n")
        thermo = f"Hf 0;\n        Sf 0;\n        CpCoeffs<8> ({cp!r}{zeros});"
        transport = (f"muCoeffs<8> ({mu!r}{zeros});\n"
                     f"        kappaCoeffs<8> ({kappa!r}{zeros});")
    else:
        models, eos = "    transport const;\n    thermo hConst;\n", ""
        thermo = f"Cp {cp!r};\n        Hf 0;"
        transport = f"mu {mu!r};\n        Pr {mu * cp / kappa!r};"
    return (f"thermoType\n{{\n    type heRhoThermo;\n    mixture pureMixture;\n{models}"
            f"    equationOfState {equation_of_state};\n    specie specie;\n"
            f"    energy sensibleEnthalpy;\n}}\n"
            f"mixture\n{{\n    specie\n    {{\n        molWeight "
            f"{gas.molar_mass_kg_mol * 1e3!r};\n    }}\n{eos}"
            f"    thermodynamics\n    {{\n        {thermo}\n    }}\n"
            f"    transport\n    {{\n        {transport}\n    }}\n}}\n")


def _control_dict(patches, n) -> str:
    fo = "".join(
        f"    {name}\n    {{\n        type surfaceFieldValue;\n"
        '        libs ("libfieldFunctionObjects.so");\n'
        "        writeControl timeStep;\n        writeInterval 1;\n        log true;\n"
        "        writeFields false;\n        regionType patch;\n"
        f"        name {patch};\n        operation {op};\n        fields ({field});\n    }}\n"
        for name, patch, op, field in (("inletFlux", "inlet", "sum", "phi"),
                                       ("reedForce", "reed", "areaIntegrate", "p")))
    fo += ("    yPlus\n    {\n        type yPlus;\n"
           '        libs ("libfieldFunctionObjects.so");\n        writeControl writeTime;\n'
           "    }\n")
    return (foam_header("dictionary", "controlDict", "system")
            + f"application rhoSimpleFoam;\nstartFrom startTime;\nstartTime 0;\n"
            f"stopAt endTime;\nendTime {n};\ndeltaT 1;\nwriteControl timeStep;\n"
            f"writeInterval {n};\npurgeWrite 0;\nwriteFormat ascii;\nwritePrecision 12;\n"
            "writeCompression off;\ntimeFormat general;\ntimePrecision 8;\n"
            "runTimeModifiable true;\nOptimisationSwitches\n{\n    fileModificationSkew 0;\n"
            "    fileModificationChecking timeStamp;\n}\n"
            f"functions\n{{\n{fo}}}\n")


_SCHEMES = (foam_header("dictionary", "fvSchemes", "system")
            + "ddtSchemes\n{\n    default steadyState;\n}\n"
            "gradSchemes\n{\n    default cellLimited Gauss linear 1;\n}\n"
            "divSchemes\n{\n    default none;\n"
            "    div(phi,U) bounded Gauss linearUpwind grad(U);\n"
            "    div(phi,h) bounded Gauss linearUpwind default;\n"
            "    div(phi,K) bounded Gauss linearUpwind default;\n"
            "    div(phi,k) bounded Gauss limitedLinear 1;\n"
            "    div(phi,omega) bounded Gauss limitedLinear 1;\n"
            "    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;\n}\n"
            "laplacianSchemes\n{\n    default Gauss linear limited corrected 0.5;\n}\n"
            "interpolationSchemes\n{\n    default linear;\n}\n"
            "snGradSchemes\n{\n    default limited corrected 0.5;\n}\n"
            "wallDist\n{\n    method meshWave;\n}\n")


def _solution(p0: float) -> str:
    r = RELAXATION
    return (foam_header("dictionary", "fvSolution", "system")
            + "solvers\n{\n"
            "    p\n    {\n        solver GAMG;\n        smoother GaussSeidel;\n"
            f"        tolerance {1e-12 * p0!r};\n        relTol 0.05;\n    }}\n"
            '    "(U|h|k|omega)"\n    {\n        solver smoothSolver;\n'
            "        smoother symGaussSeidel;\n        tolerance 1e-12;\n        relTol 0.1;\n"
            "    }\n}\n"
            "SIMPLE\n{\n    nNonOrthogonalCorrectors 1;\n    consistent no;\n"
            "    transonic no;\n    pMinFactor 0.1;\n    pMaxFactor 2;\n}\n"
            f"relaxationFactors\n{{\n    fields\n    {{\n        p {r['p']!r};\n"
            f"        rho {r['rho']!r};\n    }}\n    equations\n    {{\n        U {r['U']!r};\n"
            f"        h {r['h']!r};\n        \".*\" {r['turbulence']!r};\n    }}\n}}\n")


__all__ = ["EQUATIONS_OF_STATE", "CompressibleGas", "coolprop_gas", "solve_compressible",
           "STEADY_WINDOW"]
