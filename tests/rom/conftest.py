"""Shared fixtures for the cycle-simulator tests.

The default case rates its suction heating with the shell heat balance (docs/calibration.md),
which moves the cylinder-inlet temperature between revolutions until the balance closes. The
cycle tests here check the cycle at a given inlet state, so ``default_inputs`` is the default
case with that inlet temperature frozen at the balance's converged value (the shell balance
has its own tests: tests/rom/test_rating.py, tests/reedsim/test_calibrate.py);
``default_balance_inputs`` is the case as the user runs it.
"""

from dataclasses import replace

import pytest

from reedsim import case as casemod
from reedsim.pipeline import build


@pytest.fixture(scope="session")
def default_case():
    return casemod.load()


@pytest.fixture(scope="session")
def default_balance_inputs(default_case):
    return build.cycle_inputs(default_case)


@pytest.fixture(scope="session")
def default_balance_result(default_balance_inputs):
    from rom.cycle import simulate

    return simulate(default_balance_inputs)


@pytest.fixture(scope="session")
def default_inputs(default_balance_inputs, default_balance_result):
    """The default case at the shell balance's converged inlet state, the balance off."""
    from rom.properties import with_inlet_temperature

    t_in = default_balance_result.performance.cylinder_inlet_temperature_k
    gas = with_inlet_temperature(default_balance_inputs.gas, t_in)
    return replace(default_balance_inputs, gas=gas, shell_balance=None)


@pytest.fixture(scope="session")
def default_result(default_inputs):
    from rom.cycle import simulate

    return simulate(default_inputs)
