"""Valve events and entitlement lifts (INTERFACES.md definitions) on synthetic traces and
on the cycle itself."""

from dataclasses import replace

import numpy as np
import pytest

from rom.cycle import entitlement, simulate
from rom.events import entitlement_lifts, prominences, valve_events

N = 1440
DEG = np.arange(N) * 360.0 / N


def _flutter_trace():
    """Opens at 40 deg, three lobes of decreasing height seated in between, closes at 200."""
    x = np.zeros(N)
    on = (DEG >= 40) & (DEG < 200)
    phase = (DEG[on] - 40) / 160 * 3 * np.pi
    lobes = np.maximum(np.abs(np.sin(phase)) - 0.02, 0.0) / 0.98
    x[on] = 1e-3 * lobes * (1 - 0.25 * (DEG[on] - 40) / 160)
    return x


def test_prominence_of_a_plateau_counts_its_last_sample():
    x = np.array([0, 1, 2, 2, 2, 1, 0, 1.5, 0], float)
    peaks, prom = prominences(x)
    assert list(peaks) == [4, 7] and list(prom) == [2.0, 1.5]


def test_events_of_a_fluttering_trace():
    x = _flutter_trace()
    ev = valve_events(x)
    assert ev.open_angle_deg == pytest.approx(40.25, abs=0.5)   # first sample above 0
    assert ev.close_angle_deg == pytest.approx(200.0, abs=0.5)
    assert ev.flutter_oscillations == 3
    assert ev.openings_per_cycle == 3      # three seated lobes: three openings
    assert ev.peak_lift_m == pytest.approx(x.max())


def test_valve_that_never_opens_or_never_seats():
    assert valve_events(np.zeros(N)).flutter_oscillations == 0
    ev = valve_events(1e-3 * (1.5 + np.sin(np.radians(DEG) * 4)))
    assert ev.never_seats and ev.openings_per_cycle == 0 and ev.close_angle_deg is None
    with pytest.raises(ValueError, match="never seats"):
        entitlement_lifts(1e-3 * (1.5 + np.sin(np.radians(DEG) * 4)), ev)


def test_prescribed_lifts_never_below_computed_between_peak_and_closing():
    x = _flutter_trace()
    ev = valve_events(x)
    lifts = entitlement_lifts(x, ev)
    i_m = int(round(ev.peak_angle_deg / 360 * N))
    i_c = int(round(ev.close_angle_deg / 360 * N))
    for kind in ("no_flutter", "instantaneous_opening"):
        assert np.all(lifts[kind][i_m:i_c + 1] >= x[i_m:i_c + 1] - 1e-15)
        assert np.all(lifts[kind][(DEG < 39) | (DEG > 201)] == 0.0)
    assert np.all(lifts["instantaneous_opening"] >= lifts["no_flutter"] - 1e-15)
    # no flutter keeps the opening ramp; instantaneous opening jumps to the peak
    i_o = int(round(ev.open_angle_deg / 360 * N))
    assert lifts["no_flutter"][i_o] == pytest.approx(x[i_o])
    assert lifts["instantaneous_opening"][i_o] == pytest.approx(x.max())


def test_single_monotone_opening_has_zero_no_flutter_entitlement(default_inputs):
    """A heavily damped suction reed opens once; its no-flutter lift is its own lift, so the
    rerun changes EER only by the periodic tolerance and the lift-table interpolation."""
    v = default_inputs.suction
    damped = replace(v, modes=(replace(v.modes[0], damping_ratio=2.0),))
    base = simulate(replace(default_inputs, suction=damped))
    assert base.suction.flutter_oscillations == 1
    ent = entitlement(base).values
    rel = abs(ent["suction_no_flutter"]["delta_eer_percent"]) / 100
    assert rel < 10 * default_inputs.solver.periodic_tolerance


def test_default_suction_reed_flutters_and_entitlement_is_a_gain(default_result):
    """The default case is built like the reference method's baseline: the suction reed
    flutters, and removing the flutter gains EER (Bhakta et al. 2012, Table 1: +0.10 (CFD)
    to +0.27 (analytical) Btu/(W h) for suction no flutter; ours +0.105). The instantaneous
    opening lift is never below the no-flutter lift, so it gains more (ours +0.199); both
    valves. Bounds: the paper's range widened by a factor 2 either way (another compressor);
    the reported deltas are the differences of the reruns' EER to round-off."""
    assert default_result.suction.flutter_oscillations > 1
    base = default_result.eer_btu_per_wh
    ent = entitlement(default_result).values
    for valve in ("suction", "discharge"):
        nf, io = ent[f"{valve}_no_flutter"], ent[f"{valve}_instantaneous_opening"]
        assert 0 < nf["delta_eer_btu_per_wh"] < io["delta_eer_btu_per_wh"]
        for v in (nf, io):
            assert v["delta_eer_btu_per_wh"] == pytest.approx(v["eer_btu_per_wh"] - base,
                                                              rel=1e-12)
            assert v["delta_eer_percent"] == pytest.approx(
                100 * v["delta_eer_btu_per_wh"] / base, rel=1e-12)
    assert 0.5 * 0.10 < ent["suction_no_flutter"]["delta_eer_btu_per_wh"] < 2 * 0.27
