"""Valve events against the kernel's own log of seat arrivals (INTERFACES.md "Events").

A reed that bounces off the seat for less than one output sample (0.25 deg) is off the seat
at every sample, yet it did arrive: the closing angle is "the first seat arrival after the
last prominent peak" and an opening is a seat departure that goes on past 5 % of the peak.
Found by the independent reference cycle (tests/rom/reference_cycle.py): the default
discharge reed arrives at 7.65 deg and was reported closing at 9.0 deg; the plate suction
reed of the potential-flow case at 198.05 deg, reported 212.0 deg.
"""

import numpy as np
import pytest

HALF_SAMPLE_DEG = 0.125 + 1e-9  # the 1440-point grid: an arrival goes to the nearest sample


def _arrivals_deg(result, k):
    imp = result.impacts
    rows = imp[(imp[:, 1] == k) & np.isin(imp[:, 2], (1, 3))] if imp.size else imp
    return np.mod(rows[:, 0] * result.inputs.speed_hz * 360.0, 360.0)


def _unwrap(angle, start):
    return (angle - start) % 360.0


@pytest.mark.parametrize(("k", "name"), [(0, "suction"), (1, "discharge")])
def test_closing_angle_is_the_first_seat_arrival_after_the_last_peak(default_result, k, name):
    ev = getattr(default_result, f"{name}_events")
    w0 = ev.last_peak_angle_deg
    after = sorted(_unwrap(a, w0) for a in _arrivals_deg(default_result, k))
    assert after, "the kernel logged no seat arrival"
    assert _unwrap(ev.close_angle_deg, w0) == pytest.approx(after[0], abs=HALF_SAMPLE_DEG)


def test_each_seat_departure_past_five_percent_is_an_opening(default_result):
    """The default suction reed hits the seat three times in mid-stroke (3.3, 2.3 and
    1.6 m/s) and rises again well past 5 % of its peak each time: four openings."""
    ev = default_result.suction_events
    x = default_result.suction_lift_m
    theta = default_result.theta_deg
    start = ev.open_angle_deg
    arrivals = sorted(_unwrap(a, start) for a in _arrivals_deg(default_result, 0))
    rel = _unwrap(theta, start)
    close = _unwrap(ev.close_angle_deg, start)
    bounds = [0.0] + [a for a in arrivals if a < close] + [close]
    lobes = sum(np.max(x[(rel >= lo) & (rel <= hi)], initial=0.0) > 0.05 * ev.peak_lift_m
                for lo, hi in zip(bounds[:-1], bounds[1:], strict=True))
    assert lobes == 4
    assert default_result.suction.openings_per_cycle == lobes
