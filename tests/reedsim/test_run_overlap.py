"""What ``reedsim run`` does beside its main line (issue 16: the first run after installing and
the run with an empty stage cache), and that none of it changes a number or a figure.

* Flow tables solved before the probe cycle (while the kernels compile in a second process)
  are the tables of the normal order: kept when the probe leaves the lift range as it is
  (the default reed), solved again on the probe's range when it moves it (a soft stopless
  reed, tests/rom/test_lift_beyond_table.py), with one flow record either way.
* The valve figures drawn by the drawing process are byte for byte the ones drawn
  in-process; a drawing process that fails gives ``None`` and the report draws them itself.
* Inlet states kept on disk (``rom._cache.store_states``) are the exact floats CoolProp
  gives, so a cycle solved from them equals one solved with CoolProp, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from reedsim import case as casemod
from reedsim.pipeline import Context, geometry_stage, lift_range
from reedsim.pipeline.stages import _case_flow_settings, confirm_flows, flow_stage
from tests.integration.cases import case_text

#: a suction reed this thin lifts past the 0.4 d table (tests/rom/test_lift_beyond_table.py)
SOFT = {"suction_valve.reed.thickness_m": 1.2e-4}


def _tables_equal(a, b) -> bool:
    return all(np.array_equal(a.valves[v].table.lift_m, b.valves[v].table.lift_m)
               and np.array_equal(a.valves[v].table.effective_flow_area_m2,
                                  b.valves[v].table.effective_flow_area_m2)
               and np.array_equal(a.valves[v].table.effective_force_area_m2,
                                  b.valves[v].table.effective_force_area_m2)
               for v in a.valves)


@pytest.mark.parametrize("changes", [{}, SOFT], ids=["default reed", "soft stopless reed"])
def test_flow_tables_before_the_probe_are_the_tables_after_it(changes, monkeypatch):
    case = casemod.from_text(case_text()).replace(changes)
    monkeypatch.setattr(lift_range, "_PROBED", {})          # the probe has not run
    ctx = Context()
    geometries = geometry_stage(case, ctx=ctx)
    early = flow_stage(case, geometries, ctx=ctx, speculative=True)
    assert early.unconfirmed
    assert dict(early.settings) == _case_flow_settings(case, geometries, {})   # default range
    confirmed = confirm_flows(case, early, ctx=ctx)
    assert not confirmed.unconfirmed
    assert [r.name for r in ctx.records].count("flow") == 1
    normal = flow_stage(case, geometries, ctx=Context())     # probe first (cached now)
    assert dict(confirmed.settings) == dict(normal.settings)
    assert _tables_equal(confirmed, normal)
    moved = confirmed.settings["suction"] != early.settings["suction"]
    assert moved == bool(changes)                            # only the soft reed's range
    if not changes:
        assert confirmed.valves["suction"] is early.valves["suction"]   # not solved again


@pytest.fixture(scope="module")
def parts():
    """The coarse default case's geometry, mesh, modes and flow tables (one valve's figures
    need nothing else)."""
    from reedsim.pipeline import mesh_stage, modes_stage
    from reedsim.report import _Parts

    case = casemod.from_text(case_text())
    ctx = Context()
    geometries = geometry_stage(case, ctx=ctx)
    modes = modes_stage(case, mesh_stage(case, geometries, ctx=ctx), ctx=ctx)
    flows = confirm_flows(case, flow_stage(case, geometries, ctx=ctx), ctx=ctx)
    return _Parts(geometries, modes.meshes, modes, flows)


def test_drawing_process_draws_the_bytes_drawn_in_process(parts):
    from reedsim.report import _render_valve, draw

    drawing = draw.start(parts, {"suction": "key-s"}, "matplotlib")
    assert drawing is not None
    figures = drawing.result()
    assert set(figures) == {"key-s"}
    assert figures["key-s"] == _render_valve(parts, "suction", "matplotlib")


def test_a_failed_drawing_process_leaves_the_drawing_to_the_report(parts, caplog):
    from dataclasses import replace

    from reedsim.report import _Drawn, draw

    broken = replace(parts, flows=None)           # pickles, but the child cannot draw it
    drawing = draw.start(broken, {"suction": "key-s"}, "matplotlib")
    assert drawing is not None
    with caplog.at_level("WARNING", logger="reedsim.report.draw"):
        assert drawing.result() is None           # the child failed: nothing drawn
    assert "drawing process failed (exit 1: AttributeError" in caplog.text
    drawn = _Drawn()
    drawn.drawing = draw.start(broken, {"suction": "key-s"}, "matplotlib")
    assert drawn.take("key-s") is None            # build_images then draws in-process
    drawn.close()


def test_inlet_states_from_disk_are_coolprops_floats(tmp_path, monkeypatch):
    """The shell balance's cycle of the default case, solved once with CoolProp evaluating
    each inlet state and once from the states stored by that solve: identical results."""
    from reedsim.pipeline import build
    from rom import _cache
    from rom.cycle import simulate

    inputs = build.cycle_inputs(casemod.load())
    plain = simulate(inputs)
    monkeypatch.setattr(_cache, "_STORE_STATES", True)
    monkeypatch.setenv("REEDSIM_CACHE_DIR", str(tmp_path))
    first = simulate(inputs)                      # computes and stores the states
    stored = sorted((tmp_path / "inlet").glob("*.npz"))
    assert len(stored) >= 3                       # one per balance step
    import CoolProp.CoolProp as CP

    def no_coolprop(*_args, **_kwargs):
        raise AssertionError("CoolProp called for a stored state")

    monkeypatch.setattr(CP, "AbstractState", no_coolprop)
    second = simulate(inputs)                     # every state read back
    def numbers(result):   # everything but the integrator's wall time
        return {k: v for k, v in result.summary().items() if "wall" not in k}

    for result in (first, second):
        assert numbers(result) == numbers(plain)
        assert np.array_equal(result.final_state, plain.final_state)
