"""Shared helpers of the openfoam tests: skip without OpenFOAM, fail in CI."""

from __future__ import annotations

import os

import pytest

REQUIRE_ENV = "REEDSIM_REQUIRE_OPENFOAM"


def require_openfoam() -> None:
    """Skip the calling test when OpenFOAM is missing, unless ``REEDSIM_REQUIRE_OPENFOAM=1``
    (set by ``.ci/run``): then a missing OpenFOAM fails the test instead."""
    from cfd.errors import FlowError
    from cfd.openfoam import find_openfoam

    try:
        find_openfoam()
    except FlowError as exc:
        if os.environ.get(REQUIRE_ENV) == "1":
            pytest.fail(f"{REQUIRE_ENV}=1 but OpenFOAM is not usable: {exc}")
        pytest.skip(f"OpenFOAM not installed ({exc})")
