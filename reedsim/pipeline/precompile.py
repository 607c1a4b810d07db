"""``python -m reedsim.pipeline.precompile``: compile the cycle's numba kernels into numba's
on-disk cache, the child process of :func:`start` (issue 16: the first run after installing).

The child solves the default case's cycle with the constant-temperature inlet and an
ideal gas in real-gas tables (:func:`rom._compile.compile_gas`: no CoolProp), which compiles
every kernel a cycle uses (each has one signature: the arrays' types do not depend on the
case or its refrigerant), and evaluates the gas kernels Python calls. The embedded case's
refrigerant is not checked against CoolProp's fluid names (their first reading imports
CoolProp): the name the case gives is taken as known (:func:`case_fluids`, not a fixed
name), so the child never imports CoolProp, and ``reedsim run`` starts it before it loads
the user's case, whatever refrigerant that case names.
:mod:`rom._compile` has the rest: how the parent waits, why it is safe.
"""

from __future__ import annotations

import logging
import sys

logger = logging.getLogger(__name__)

COMMAND = [sys.executable, "-m", "reedsim.pipeline.precompile"]


def start() -> bool:
    """Start the child when the kernels are not in numba's cache; True when it runs."""
    from rom import _compile

    if "rom._jit" in sys.modules or _compile.cached():
        return False          # loaded already, or numba would load them from the cache
    return _compile.start(COMMAND)


def case_fluids(text: str) -> frozenset[str]:
    """The refrigerant names (upper case, as the fluid check compares them) a case's TOML
    ``text`` gives: the child loads the embedded default case with exactly those accepted.
    The kernels themselves do not depend on the fluid (float64 tables of any refrigerant, and
    the child's gas is :func:`rom._compile.compile_gas`), so a case of another refrigerant
    finds every kernel it needs in the cache the child wrote."""
    import tomllib

    try:
        name = tomllib.loads(text)["operating_point"]["refrigerant"]
    except (tomllib.TOMLDecodeError, KeyError, TypeError):
        return frozenset()      # the case check then names what is wrong
    return frozenset({str(name).upper()})


def compile_kernels() -> None:
    """Compile (or load) every kernel a cycle solve uses."""
    from reedcore.errors import ReedsimError
    from reedsim import case as casemod
    from reedsim.case import casefile
    from reedsim.pipeline import build
    from rom import _compile
    from rom.cycle import simulate

    # the embedded case's refrigerant needs no check against CoolProp's fluid names here
    # (reading them imports CoolProp when the parent has not cached them yet): the names
    # the case itself gives are the known ones
    casefile.trust_refrigerants(case_fluids(casefile.default_case_text()))
    case = casemod.load().replace({"suction_heating.model": "effectiveness"})
    gas = _compile.compile_gas()
    try:
        simulate(build.cycle_inputs(case, gas=gas))
    except (ReedsimError, ArithmeticError, ValueError) as exc:   # compiled all the same
        logger.debug("compile cycle: %s", exc)
    gas.state_ph(gas.rating.discharge_pressure_pa, 1.1 * gas.rating.inlet_enthalpy_j_kg)
    gas.pressure_temperature(gas.rating.inlet_density_kg_m3,
                             gas.rating.inlet_internal_energy_j_kg)


if __name__ == "__main__":
    compile_kernels()
