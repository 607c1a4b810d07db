"""The gap Mach number of every flow-table row at the rating point (issue 11 item 4): the
operating gas of the flow settings, the table column after the cache, ``reedsim flow``'s
column and the fully-open warning (``docs/cfd.md``, "Compressibility").

References: ``kappa = cp / cv`` of the upstream state from CoolProp (the same states as
:mod:`reedsim.case.operating`, checked there against the ideal cycle); the isentropic
relations themselves are checked against NACA 1135 in ``tests/cfd/test_compressible.py``.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from cfd.compressible import GAP_MACH_LIMIT, GasState, jet_mach
from cfd.table import FlowTable
from reedsim.case import default_case_text, from_text
from reedsim.case import settings as cs
from reedsim.case.operating import operating_flow
from reedsim.cli import main
from reedsim.pipeline.detail import gap_mach
from reedsim.pipeline.stages import FlowResult, flow_model_warnings, with_operating_mach


@pytest.fixture(scope="module")
def case():
    return from_text(default_case_text())


def _kappa(fluid, p, t):
    from CoolProp import CoolProp as CP

    st = CP.AbstractState("HEOS", fluid)
    st.update(CP.PT_INPUTS, p, t)
    return st.cpmass() / st.cvmass()


@pytest.mark.parametrize("valve", ["suction", "discharge"])
def test_operating_gas_is_the_rating_state(case, valve):
    op = operating_flow(case, valve)
    gas = cs.flow_settings(case, valve, reed_width_m=9e-3).operating_gas
    # same CoolProp state evaluated again: 1e-9 (the PT flash of an isentropic state)
    assert gas.kappa == pytest.approx(_kappa("R600a", op.pressure_pa, op.temperature_k),
                                      rel=1e-9)
    assert (gas.mass_flow_kg_s, gas.stagnation_pressure_pa, gas.stagnation_density_kg_m3) == (
        op.mass_flow_kg_s, op.pressure_pa, op.density_kg_m3)
    assert 1.0 < gas.kappa < 1.2  # R600a vapour


def test_operating_gas_not_in_the_flow_key(case):
    from dataclasses import replace

    s = cs.flow_settings(case, "suction", reed_width_m=9e-3)
    assert "operating_gas" not in s.key_parts()
    assert replace(s, operating_gas=None).key_parts() == s.key_parts()


def _table(lifts, aef, backend="potential"):
    return FlowTable(lift_m=lifts, effective_flow_area_m2=aef,
                     effective_force_area_m2=[1.6e-5] * len(lifts), backend=backend,
                     section="axisymmetric", reynolds_number=None, geometry_hash="x",
                     port_area_m2=1.59e-5, port_diameter_m=4.5e-3,
                     info=tuple({"lift_m": float(h)} for h in lifts[1:]))


def test_fast_case_warns_default_does_not(case):
    lifts, aef = [0.0, 5e-4, 1e-3], [0.0, 4.6e-6, 7.6e-6]  # potential discharge table
    results = {}
    for speed in (50.0, 200.0):
        c = case.replace({"operating_point.speed_hz": speed})
        s = cs.flow_settings(c, "discharge", reed_width_m=9e-3)
        result = with_operating_mach(FlowResult(_table(lifts, aef), (), ()), s)
        gas = s.operating_gas
        state = GasState(gas.mass_flow_kg_s, gas.stagnation_pressure_pa,
                         gas.stagnation_density_kg_m3, gas.kappa)
        top = result.table.gap_mach_number[-1]
        assert top == pytest.approx(jet_mach(gas.mass_flow_kg_s / 7.6e-6, state)[0], rel=1e-15)
        flows = SimpleNamespace(settings={"discharge": s}, valves={"discharge": result})
        results[speed] = (top, flow_model_warnings(flows))
    top, warnings = results[50.0]
    assert top < GAP_MACH_LIMIT and warnings == []  # the default valve: 0.175 fully open
    top, warnings = results[200.0]  # four times the mass flow
    assert top > GAP_MACH_LIMIT and len(warnings) == 1
    assert "discharge_valve.flow" in warnings[0] and "gap Mach number" in warnings[0]


def test_choked_top_row_says_so():
    table = _table([0.0, 1e-4], [0.0, 1e-8])
    from cfd.compressible import with_gap_mach

    table = with_gap_mach(table, GasState(4.6e-3, 7.6e5, 14.6, 1.1))
    assert "choked" in gap_mach("discharge", table)[0]
    assert gap_mach("discharge", _table([0.0, 1e-4], [0.0, 1e-8])) == []  # no Mach: silent


def test_flow_command_prints_mach(capsys):
    assert main(["flow", "--valve", "discharge", "--lifts", "0.0002,0.001"]) == 0
    out = capsys.readouterr().out
    assert "gap Mach" in out and "choked*" in out and "warning" not in out
    assert main(["flow", "--valve", "discharge", "--lifts", "0.0002,0.001", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    mach = data["gap_mach_number"]
    assert mach[0] is None and data["choked"] == [False, True, False]
    assert 0.1 < mach[2] < GAP_MACH_LIMIT and data["warnings"] == []
    # cp / cv of R600a at (p_sat(327.55 K), s(p_sat(249.85 K), 322.675 K)): the discharge gas
    # after isentropic compression from the default's first-guess balanced inlet, 1.1061 from
    # CoolProp 8.1 HEOS evaluated by hand (1.1032 at the former fixed 327.675 K inlet, so the
    # tolerance tells the two apart); 3e-4 covers CoolProp version drift
    assert data["operating_gas"]["kappa"] == pytest.approx(1.1061, abs=3e-4)
    assert np.isfinite(mach[2])


def test_operating_estimate_cached_on_disk(case, tmp_path, monkeypatch):
    """A warm run never imports CoolProp: the estimate is read back from the cache folder,
    bit-identical (JSON keeps every float by repr); a corrupt entry is recomputed."""
    from reedsim.case import operating

    monkeypatch.setenv("REEDSIM_CACHE_DIR", str(tmp_path))
    operating._estimate.cache_clear()
    first = operating.operating_flow(case, "discharge")
    (entry,) = (tmp_path / "coolprop").glob("operating-*.json")
    operating._estimate.cache_clear()
    monkeypatch.setattr(operating, "_estimate_coolprop", None)  # must not be called
    assert operating.operating_flow(case, "discharge") == first
    entry.write_text("[1, 2]")
    monkeypatch.undo()
    monkeypatch.setenv("REEDSIM_CACHE_DIR", str(tmp_path))
    operating._estimate.cache_clear()
    assert operating.operating_flow(case, "discharge") == first
    operating._estimate.cache_clear()
