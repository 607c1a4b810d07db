"""The cycle stage's cache entries (issue 16): a stored CycleResult and Entitlement read back
exactly (every array bit for bit, every figure, the JSON summary), and a tampered entry is a
miss with a warning, never a result; the cycle figures' key follows every drawn number."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from reedcore import plain
from reedsim.case import casefile
from reedsim.case import settings as cs
from reedsim.pipeline import codecs
from reedsim.pipeline.build import cycle_inputs_from
from reedsim.pipeline.cache import StageCache
from reedsim.pipeline.stages import case_valves
from reedsim.report.plots import data_digest


@pytest.fixture(scope="module")
def solved():
    """The default case's own cycle (beam structure, analytic flow) and its entitlement."""
    from rom.cycle import entitlement, simulate

    case = casefile.from_text(casefile.default_case_text())
    valves = case_valves(case)
    inputs = cycle_inputs_from(cs.cycle_settings(case), suction=valves["suction"],
                               discharge=valves["discharge"])
    result = simulate(inputs)
    return inputs, result, entitlement(result)


def _same(a, b, where="cycle"):
    """Exact equality: arrays by dtype, shape and bits; floats by value (nan == nan)."""
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), where
    elif dataclasses.is_dataclass(a):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            _same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), where
    else:
        assert a == b and type(a) is type(b) or (
            isinstance(a, float) and isinstance(b, float) and a == b), (where, a, b)


def test_cycle_and_entitlement_entries_read_back_exactly(solved, tmp_path):
    inputs, result, ent = solved
    cache = StageCache(tmp_path)
    cache.save("cycle", "k", result, codecs.cycle_codec(inputs))
    cache.save("entitlement", "e", ent, codecs.ENTITLEMENT)
    back = cache.load("cycle", "k", codecs.cycle_codec(inputs))
    back_ent = cache.load("entitlement", "e", codecs.ENTITLEMENT)
    assert back is not None and back_ent is not None and not cache.warnings
    # the default case's shell balance moved the inlet during the solve: the read-back
    # result carries the inlet it ended with (the next test), and the stage's valves
    assert back.inputs.gas.rating == result.inputs.gas.rating != inputs.gas.rating
    assert back.inputs.suction is inputs.suction and back.inputs.discharge is inputs.discharge
    for f in dataclasses.fields(result):
        if f.name != "inputs":
            _same(getattr(result, f.name), getattr(back, f.name), f.name)
    # what the report writes from them: the same JSON text
    text = json.dumps(result.summary(), sort_keys=True)
    assert json.dumps(back.summary(), sort_keys=True) == text
    assert json.dumps(back_ent.values, sort_keys=True) == json.dumps(ent.values, sort_keys=True)
    # the entitlement reruns started from a read-back cycle give the same numbers
    assert back.final_state.tobytes() == result.final_state.tobytes()


def test_a_shell_balance_cycle_reads_back_with_the_inlet_it_ended_with(tmp_path):
    """With ``[suction_heating] model = "shell_balance"`` the solve moves the cylinder inlet
    (rom.cycle._balance_step), so a computed result carries inputs whose inlet gas differs
    from the ones the stage builds; the read-back result must carry the same inlet gas, or
    what the report derives from it (the port Reynolds number, with the inlet viscosity)
    differs between a cold and a warm run."""
    from rom.cycle import simulate

    case = casefile.from_text(casefile.default_case_text()).replace(
        {"suction_heating.model": "shell_balance"})
    valves = case_valves(case)
    inputs = cycle_inputs_from(cs.cycle_settings(case), suction=valves["suction"],
                               discharge=valves["discharge"])
    result = simulate(inputs)
    moved = result.inputs.gas.rating
    assert moved.inlet_temperature_k != inputs.gas.rating.inlet_temperature_k  # it did move
    cache = StageCache(tmp_path)
    cache.save("cycle", "k", result, codecs.cycle_codec(inputs))
    back = cache.load("cycle", "k", codecs.cycle_codec(inputs))
    assert back is not None and not cache.warnings
    _same(moved, back.inputs.gas.rating, "inputs.gas.rating")
    assert back.inputs.gas.params.tobytes() == result.inputs.gas.params.tobytes()


def _tampered(tree, change):
    tree = dict(tree)
    change(tree)
    return tree


@pytest.mark.parametrize("what", ["short trace", "float states", "extra field",
                                  "modal columns", "string figure", "missing counter",
                                  "impact kind", "other gas", "inlet off its counter"])
def test_tampered_cycle_entries_are_misses(solved, tmp_path, what):
    inputs, result, _ent = solved
    codec = codecs.cycle_codec(inputs)
    tree = codec.to_plain(result)
    changes = {
        "short trace": lambda t: t.update(pressure_pa=t["pressure_pa"][:-1]),
        "float states": lambda t: t.update(valve_states=t["valve_states"].astype(float)),
        "extra field": lambda t: t.update(code="print('x')"),
        "modal columns": lambda t: t.update(
            suction_modal_coordinates=np.zeros((len(t["theta_deg"]), 7))),
        "string figure": lambda t: t.update(performance={**t["performance"],
                                                         "cop": "3.1"}),
        "missing counter": lambda t: t.update(counters={
            k: v for k, v in t["counters"].items() if k != "steps"}),
        "impact kind": lambda t: t.update(suction={**t["suction"], "impacts": [
            {"crank_angle_deg": 1.0, "kind": 2, "velocity_m_s": 0.1, "stress_pa": None}]}),
        # the stored gas state: only the balance's inlet fields may differ from the inputs'
        "other gas": lambda t: t.update(inlet_gas={**t["inlet_gas"], "rating": {
            **t["inlet_gas"]["rating"], "suction_pressure_pa": 1.0}}),
        "inlet off its counter": lambda t: t.update(inlet_gas={**t["inlet_gas"], "rating": {
            **t["inlet_gas"]["rating"], "inlet_temperature_k": 330.0}}),
    }
    bad = _tampered(tree, changes[what])
    with pytest.raises(plain.PlainDataError):
        codec.from_plain(bad)
    cache = StageCache(tmp_path)
    path = cache.path("cycle", "k")
    path.parent.mkdir(parents=True)
    path.write_bytes(plain.pack({"header": cache.header("cycle", "k", codec), "value": bad}))
    assert cache.load("cycle", "k", codec) is None
    assert cache.events[-1][2] == "corrupt" and cache.warnings


def test_tampered_entitlement_entries_are_misses(solved):
    _inputs, _result, ent = solved
    tree = codecs.ENTITLEMENT.to_plain(ent)
    first = next(iter(tree))
    for bad in ({k: v for k, v in tree.items() if k != first},
                {**tree, first: {**tree[first], "delta_eer_percent": "1"}},
                {**tree, first: {**tree[first], "extra": 1.0}}):
        with pytest.raises(plain.PlainDataError):
            codecs.ENTITLEMENT.from_plain(bad)


def test_figure_digest_follows_every_drawn_number():
    rng = np.random.default_rng(1)
    tree = {"routes": [{"route": "computed", "theta_deg": np.linspace(0, 360, 13),
                        "lift_m": rng.random(13), "open_angle_deg": 31.5, "impacts": []}]}
    same = {"routes": [{k: (v.copy() if isinstance(v, np.ndarray) else v)
                        for k, v in tree["routes"][0].items()}]}
    assert data_digest(tree) == data_digest(same)
    lift = same["routes"][0]["lift_m"]
    lift[5] = np.nextafter(lift[5], 2.0)             # one ulp of one drawn number
    assert data_digest(tree) != data_digest(same)
    other = {"routes": [{**tree["routes"][0], "open_angle_deg": 31.500000000000004}]}
    assert data_digest(tree) != data_digest(other)
    as_float32 = {"routes": [{**tree["routes"][0],
                              "theta_deg": tree["routes"][0]["theta_deg"].astype(np.float32)}]}
    assert data_digest(tree) != data_digest(as_float32)
