"""OpenFOAM case dictionaries for one steady incompressible section solve (simpleFoam).

One concept: given a :class:`cfd.openfoam_mesh.FoamMesh` and the set-up (inlet kind,
turbulence model, viscosity, inlet profile), write ``0/``, ``constant/`` and ``system/`` of a
case. Everything is non-dimensional (lengths in port diameters, velocity in the reference
velocity, kinematic pressure ``p / rho``); :mod:`cfd.openfoam` scales the results back.

Boundary conditions:

* inlet ``"developed"``: ``U`` fixed to the given face velocities (developed profile with port
  mean velocity 1), ``p`` zero gradient;
* inlet ``"plenum"``: ``p`` total pressure ``P0`` (= 1/2, so the ideal velocity
  ``sqrt(2 dp0)`` is 1), ``U`` pressureInletOutletVelocity;
* outlet: ``p = 0``, ``U`` inletOutlet (entrainment enters with zero velocity);
* walls (``wall``, ``seat``, ``reed``): no slip, ``p`` zero gradient; RANS: kqRWallFunction,
  omegaWallFunction, nutkWallFunction (y+ switching: viscous sub-layer below y+ ~ 11, log layer
  above);
* symmetry: ``symmetry``; planar sides ``empty``; axisymmetric sides ``wedge``.

Inlet turbulence: intensity ``TURBULENT_INTENSITY`` of the patch velocity, mixing length
``MIXING_LENGTH`` port diameters (turbulentIntensityKineticEnergyInlet,
turbulentMixingLengthFrequencyInlet). Initial field and entrained ambient fluid at the outlet: the
same intensity of the reference velocity and the same mixing length.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cfd.openfoam_mesh import WALL_TAGS, FoamMesh, foam_header

#: total pressure of the plenum inlet (kinematic, outlet static 0): ideal velocity 1
P0 = 0.5
TURBULENT_INTENSITY = 0.05
MIXING_LENGTH = 0.07  # port diameters
#: initial field and entrained ambient fluid of the downstream plenum: intensity
#: TURBULENT_INTENSITY of the reference velocity, mixing length MIXING_LENGTH (a plenum stirred
#: by the jet). A quiet ambient (1 %, nut / nu = 10) was tried: the jet then oscillates
#: (inlet flux swinging by +-3 % without settling, or diverging from the start).
AMBIENT_INTENSITY = TURBULENT_INTENSITY
BETA_STAR = 0.09


#: SIMPLE variant and under-relaxation (p: None = no field relaxation, as SIMPLEC wants).
#: Laminar runs: U 0.8. RANS runs try RANS_RELAXATION in order, the next one when a run does
#: not settle within max_iterations: 0.8 / 0.7 first (the validated set-up: orifice, tube,
#: larger lifts), then 0.5 / 0.5 (with 0.8 / 0.7 the smallest default suction lifts of
#: plenum-fed sections, 0.044 d and 0.133 d, swing by 2 % in flux and reed force for 2000
#: iterations; with 0.5 they settle, 0.044 d in 654 iterations; at 0.311 d and 0.356 d it is
#: the other way round). The converged state depends on the relaxation through OpenFOAM's
#: momentum interpolation (thin orifice, level 1: Cd 0.5885 with 0.8 / 0.7, 0.5849 with 0.5,
#: both steady to 5 digits), a discretisation error of 0.6 % there. Measured in docs/cfd.md.
SOLUTION = {"consistent": "yes", "p": None, "U": 0.8, "turbulence": 0.7}
RANS_RELAXATION = ({"U": 0.8, "turbulence": 0.7}, {"U": 0.5, "turbulence": 0.5})


@dataclass(frozen=True)
class CaseSettings:
    """What a case solves (all non-dimensional)."""

    inlet: str  # "developed" or "plenum"
    turbulence: str  # "kOmegaSST" or "laminar"
    viscosity: float  # kinematic, 1 / Re
    max_iterations: int
    residual_targets: dict  # field -> initial-residual target
    inlet_velocity: np.ndarray | None = None  # (n_inlet_faces,) axial velocity, developed
    relaxation: dict | None = None  # {"U": .., "turbulence": ..} over SOLUTION's
    #: (n_cells,) weights of the developed inlet's seat-plane pressure, a linear functional of
    #: the cell pressures (cfd.openfoam.seat_plane_weights); written as the field SEAT_WEIGHT
    #: and printed every iteration (``weightedSum(region0) of p``), so the seat pressure of any
    #: iteration is in the log, not only that of the written fields
    seat_weights: np.ndarray | None = None


#: the cell-weight field of the seat-plane pressure (read by a readFields function object)
SEAT_WEIGHT = "seatWeight"


def ambient_turbulence(viscosity: float) -> tuple[float, float]:
    """``(k, omega)`` of the ambient: ``AMBIENT_INTENSITY`` of velocity 1 and mixing length
    ``MIXING_LENGTH`` (``omega = sqrt(k) / (beta*^(1/4) l)``; ``viscosity`` unused, kept for
    variants that set a viscosity ratio)."""
    k = 1.5 * AMBIENT_INTENSITY**2
    omega = np.sqrt(k) / (BETA_STAR**0.25 * MIXING_LENGTH)
    return float(k), float(omega)


def write_case(case_dir: Path, mesh: FoamMesh, settings: CaseSettings) -> None:
    case_dir = Path(case_dir)
    for sub in ("0", "constant", "system"):
        (case_dir / sub).mkdir(parents=True, exist_ok=True)
    rans = settings.turbulence != "laminar"
    patches = {name: ptype for name, (ptype, _, _) in mesh.patches.items()}
    _write(case_dir / "0" / "U", foam_header("volVectorField", "U", "0")
           + _field("[0 1 -1 0 0 0 0]", "uniform (0 0 0)", _u_bcs(patches, settings)))
    _write(case_dir / "0" / "p", foam_header("volScalarField", "p", "0")
           + _field("[0 2 -2 0 0 0 0]", "uniform 0", _p_bcs(patches, settings)))
    if settings.seat_weights is not None:
        w = np.asarray(settings.seat_weights, dtype=float)
        if w.shape != (mesh.n_cells,):
            raise ValueError(f"seat_weights: {w.shape} values for {mesh.n_cells} cells")
        values = "\n".join(repr(float(x)) for x in w)
        _write(case_dir / "0" / SEAT_WEIGHT, foam_header("volScalarField", SEAT_WEIGHT, "0")
               + _field("[0 0 0 0 0 0 0]", f"nonuniform List<scalar> {len(w)}\n(\n{values}\n)",
                        _patch_bcs(patches, lambda name: "type calculated;\nvalue uniform 0;")))
    if rans:
        for name, dims, value, bcs in turbulence_fields(settings, patches):
            _write(case_dir / "0" / name, foam_header("volScalarField", name, "0")
                   + _field(dims, f"uniform {value!r}", bcs))
    _write(case_dir / "constant" / "transportProperties",
           foam_header("dictionary", "transportProperties", "constant")
           + f"transportModel Newtonian;\nnu [0 2 -1 0 0 0 0] {settings.viscosity!r};\n")
    model = ("simulationType laminar;\n" if not rans else
             f"simulationType RAS;\nRAS\n{{\n    RASModel {settings.turbulence};\n"
             "    turbulence on;\n    printCoeffs off;\n}\n")
    _write(case_dir / "constant" / "turbulenceProperties",
           foam_header("dictionary", "turbulenceProperties", "constant") + model)
    _write(case_dir / "system" / "controlDict",
           _control_dict(settings, patches, rans, seat=settings.seat_weights is not None))
    _write(case_dir / "system" / "fvSchemes", _fv_schemes(settings.turbulence))
    _write(case_dir / "system" / "fvSolution", _fv_solution(settings, rans))


def _write(path: Path, text: str) -> None:
    path.write_text(text, encoding="utf-8")


def _field(dims: str, internal: str, bcs: dict) -> str:
    body = "\n".join(f"    {name}\n    {{\n{_indent(bc)}\n    }}" for name, bc in bcs.items())
    return (f"dimensions {dims};\n\ninternalField {internal};\n\n"
            f"boundaryField\n{{\n{body}\n}}\n")


def _indent(text: str) -> str:
    return "\n".join("        " + line for line in text.strip().splitlines())


def _constraint(ptype: str) -> str | None:
    if ptype in ("empty", "wedge", "symmetry"):
        return f"type {ptype};"
    return None


def _patch_bcs(patches, free) -> dict:
    """Each patch's condition: its constraint type (empty, wedge, symmetry), else
    ``free(name)``, the field's condition on that inlet, outlet or wall."""
    return {name: _constraint(ptype) or free(name) for name, ptype in patches.items()}


def _u_bcs(patches, settings):
    def free(name):
        if name in WALL_TAGS:
            return "type noSlip;"
        if name == "inlet" and settings.inlet == "developed":
            u = np.asarray(settings.inlet_velocity, dtype=float)
            values = "\n".join(f"(0 0 {float(x):.12g})" for x in u)
            return f"type fixedValue;\nvalue nonuniform List<vector> {len(u)}\n(\n{values}\n);"
        return "type pressureInletOutletVelocity;\nvalue uniform (0 0 0);"

    return _patch_bcs(patches, free)


def _p_bcs(patches, settings):
    def free(name):
        if name == "inlet" and settings.inlet == "plenum":
            return f"type totalPressure;\np0 uniform {P0!r};\nvalue uniform {P0!r};"
        if name == "outlet":
            return "type totalPressure;\np0 uniform 0;\nvalue uniform 0;"
        return "type zeroGradient;"

    return _patch_bcs(patches, free)


#: transported turbulence fields of each RANS model (besides nut), with their dimensions
RANS_FIELDS = {
    "kOmegaSST": ("k", "omega"),
    "kOmegaSSTLM": ("k", "omega", "ReThetat", "gammaInt"),
    "kEpsilon": ("k", "epsilon"),
    "realizableKE": ("k", "epsilon"),
    "SpalartAllmaras": ("nuTilda",),
}
_DIMS = {"k": "[0 2 -2 0 0 0 0]", "omega": "[0 0 -1 0 0 0 0]", "epsilon": "[0 2 -3 0 0 0 0]",
         "nuTilda": "[0 2 -1 0 0 0 0]", "nut": "[0 2 -1 0 0 0 0]",
         "ReThetat": "[0 0 0 0 0 0 0]", "gammaInt": "[0 0 0 0 0 0 0]"}


def transition_onset_re_theta(intensity: float) -> float:
    """Transition-onset momentum-thickness Reynolds number at zero pressure gradient for a
    free-stream turbulence intensity ``intensity`` (fraction): Langtry & Menter, AIAA J. 47
    (2009) 2894-2906, eq. 35 (``Tu`` in per cent; the free-stream value of ``ReThetat``)."""
    tu = max(100.0 * float(intensity), 0.027)
    if tu <= 1.3:
        return 1173.51 - 589.428 * tu + 0.2196 / tu**2
    return 331.50 * (tu - 0.5658) ** -0.671


def turbulence_fields(settings, patches) -> list[tuple[str, str, float, dict]]:
    """``(name, dimensions, ambient value, boundary conditions)`` of every turbulence field
    of the RANS model ``settings.turbulence`` (nut last)."""
    k, omega = ambient_turbulence(settings.viscosity)
    ambient = {"k": k, "omega": omega, "epsilon": BETA_STAR * k * omega, "nuTilda": k / omega,
               "ReThetat": transition_onset_re_theta(AMBIENT_INTENSITY), "gammaInt": 1.0}
    names = RANS_FIELDS[settings.turbulence]
    out = [(n, _DIMS[n], ambient[n], _scalar_bcs(patches, n, ambient[n])) for n in names]
    nut_wall = ("nutUSpaldingWallFunction" if settings.turbulence == "SpalartAllmaras"
                else "nutkWallFunction")
    out.append(("nut", _DIMS["nut"], 0.0, _patch_bcs(
        patches, lambda name: f"type {nut_wall};\nvalue uniform 0;"
        if name in WALL_TAGS else "type calculated;\nvalue uniform 0;")))
    return out


#: wall condition of each turbulence field (wall functions with y+ switching; nuTilda 0 at
#: the wall; the transition variables have zero normal gradient there, Langtry & Menter 2009)
_WALL = {"k": "kqRWallFunction", "omega": "omegaWallFunction",
         "epsilon": "epsilonWallFunction", "nuTilda": "fixedValue", "ReThetat": "zeroGradient",
         "gammaInt": "zeroGradient"}
#: inlet condition (intensity and mixing length of the patch velocity, see the module doc)
_INLET = {"k": f"type turbulentIntensityKineticEnergyInlet;\nintensity {TURBULENT_INTENSITY!r};",
          "omega": f"type turbulentMixingLengthFrequencyInlet;\nmixingLength {MIXING_LENGTH!r};",
          "epsilon": "type turbulentMixingLengthDissipationRateInlet;\n"
                     f"mixingLength {MIXING_LENGTH!r};"}


def _scalar_bcs(patches, field_name, value):
    def free(name):
        if name in WALL_TAGS:
            wall = _WALL[field_name]
            v = 0.0 if field_name == "nuTilda" else value
            return f"type {wall};" if wall == "zeroGradient" else \
                f"type {wall};\nvalue uniform {v!r};"
        if name == "inlet":
            head = _INLET.get(field_name, "type fixedValue;")
            return f"{head}\nvalue uniform {value!r};"
        return f"type inletOutlet;\ninletValue uniform {value!r};\nvalue uniform {value!r};"

    return _patch_bcs(patches, free)


def stop_now(case_dir: Path) -> None:
    """Ask the running solver to write the current iteration and stop (``stopAt writeNow``;
    the controlDict is re-read every iteration)."""
    path = Path(case_dir) / "system" / "controlDict"
    text = path.read_text(encoding="utf-8").replace("stopAt endTime;", "stopAt writeNow;")
    tmp = path.with_suffix(".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def _control_dict(settings, patches, rans, *, seat=False):
    n = int(settings.max_iterations)
    walls = " ".join(p for p in patches if p in WALL_TAGS)
    fo = ""
    if seat:  # the seat-plane pressure, sum(seatWeight * p) over the cells, every iteration
        fo += ("    seatWeightRead\n    {\n        type readFields;\n"
               '        libs ("libfieldFunctionObjects.so");\n'
               f"        fields ({SEAT_WEIGHT});\n    }}\n"
               "    seatPressure\n    {\n        type volFieldValue;\n"
               '        libs ("libfieldFunctionObjects.so");\n'
               "        writeControl timeStep;\n        writeInterval 1;\n        log true;\n"
               "        writeFields false;\n        regionType all;\n"
               f"        operation weightedSum;\n        weightField {SEAT_WEIGHT};\n"
               "        fields (p);\n    }\n")
    fo += _integral("inletFlux", "inlet", "sum", "phi")
    if "reed" in patches:
        fo += _integral("reedForce", "reed", "areaIntegrate", "p")
    if rans:
        fo += ("    yPlus\n    {\n        type yPlus;\n"
              '        libs ("libfieldFunctionObjects.so");\n'
              "        writeControl writeTime;\n    }\n")
    return (foam_header("dictionary", "controlDict", "system")
            + f"application simpleFoam;\nstartFrom startTime;\nstartTime 0;\nstopAt endTime;\n"
            f"endTime {n};\ndeltaT 1;\nwriteControl timeStep;\nwriteInterval {n};\n"
            "purgeWrite 0;\nwriteFormat ascii;\nwritePrecision 12;\nwriteCompression off;\n"
            "timeFormat general;\ntimePrecision 8;\nrunTimeModifiable true;\n"
            "OptimisationSwitches\n{\n    fileModificationSkew 0;\n"
            "    fileModificationChecking timeStamp;\n}\n"
            f"// walls: {walls}\nfunctions\n{{\n{fo}}}\n")


def _integral(name, patch, operation, field_name):
    """A surfaceFieldValue printed to the log every iteration (the convergence monitor)."""
    return (f"    {name}\n    {{\n        type surfaceFieldValue;\n"
            '        libs ("libfieldFunctionObjects.so");\n'
            "        writeControl timeStep;\n        writeInterval 1;\n        log true;\n"
            "        writeFields false;\n        regionType patch;\n"
            f"        name {patch};\n        operation {operation};\n"
            f"        fields ({field_name});\n    }}\n")


def _fv_schemes(turbulence):
    turb = "".join(f"    div(phi,{n}) bounded Gauss limitedLinear 1;\n"
                   for n in RANS_FIELDS.get(turbulence, ()))
    return (foam_header("dictionary", "fvSchemes", "system")
            + "ddtSchemes\n{\n    default steadyState;\n}\n"
            "gradSchemes\n{\n    default cellLimited Gauss linear 1;\n}\n"
            "divSchemes\n{\n    default none;\n"
            "    div(phi,U) bounded Gauss linearUpwind grad(U);\n" + turb
            + "    div((nuEff*dev2(T(grad(U))))) Gauss linear;\n}\n"
            "laplacianSchemes\n{\n    default Gauss linear limited corrected 0.5;\n}\n"
            "interpolationSchemes\n{\n    default linear;\n}\n"
            "snGradSchemes\n{\n    default limited corrected 0.5;\n}\n"
            "wallDist\n{\n    method meshWave;\n}\n")


def _fv_solution(settings, rans):
    fields = f'"(U|{"|".join(RANS_FIELDS[settings.turbulence])})"' if rans else "U"
    r = {**SOLUTION, **(settings.relaxation or {})}
    p_relax = "" if r["p"] is None else f"fields\n    {{\n        p {r['p']!r};\n    }}\n    "
    return (foam_header("dictionary", "fvSolution", "system")
            + "solvers\n{\n"
            "    p\n    {\n        solver GAMG;\n        smoother GaussSeidel;\n"
            "        tolerance 1e-9;\n        relTol 0.05;\n    }\n"
            f"    {fields}\n    {{\n        solver smoothSolver;\n"
            "        smoother symGaussSeidel;\n        tolerance 1e-10;\n        relTol 0.1;\n"
            "    }\n}\n"
            "SIMPLE\n{\n    nNonOrthogonalCorrectors 1;\n"
            f"    consistent {r['consistent']};\n}}\n"
            f"relaxationFactors\n{{\n    {p_relax}equations\n    {{\n        U {r['U']!r};\n"
            f"        \".*\" {r['turbulence']!r};\n    }}\n}}\n")
