"""Valve life: impacts, their stress, sampling-free event counts, oil stiction.

References: the undamped oscillator under a constant force (Rao, *Mechanical Vibrations*,
sec. 2.2) for the impact speed of a reed released from rest; the clamped-free
Euler-Bernoulli beam (Blevins, *Formulas for Natural Frequency and Mode Shape*, Table 8-1)
for the first-mode stress at the clamp of a beam vibrating with tip speed V,
``sigma = E (h/2) w''(0) = sqrt(3 E rho) V``; Reynolds' squeeze film over an annulus
(Khalifa & Liu 1998, Purdue ICEC paper 1273) for the opening delay (rom/stiction.py).
"""

from dataclasses import replace

import numpy as np
import pytest

from reedsim.pipeline import build
from rom import stiction as S
from rom._dynamics import EventKind
from rom._kernels import EV_KIND, EV_T, EV_VALUE, EV_VALVE
from rom.cycle import simulate
from rom.flow import ValveFlow
from rom.impacts import IMPACT_EXCURSION_FRACTION, chatter_flags, impact_stress_pa
from rom.rig import ConstantOpening, RigInputs, simulate_rig
from rom.valve import BETA1_L, beam_modes, cantilever_shape


@pytest.fixture(scope="module")
def suction(default_case):
    return build.valve_from_case(default_case, "suction")


def _force_only(valve, *, zeta=0.0, e=None, **more):
    """The valve with a constant force area (A_fe = A_port) and no flow area."""
    x = np.linspace(0, 3e-3, 5)
    table = ValveFlow(x, np.zeros(5), np.full(5, valve.port_area_m2), valve.port_area_m2)
    modes = (replace(valve.modes[0], damping_ratio=zeta),)
    e = valve.seat_restitution if e is None else e
    return replace(valve, flow=table, modes=modes, preload_n=0.0, seat_restitution=e, **more)


def test_impact_speed_from_rest_under_constant_dp_and_restitution_once(suction):
    """Released from rest at x0 under a constant closing dp: x = x_eq + (x0 - x_eq) cos wt
    with x_eq = eta dp A_fe / k < 0; it hits the seat at w sqrt((x0 - x_eq)^2 - x_eq^2).
    Each rebound leaves at e times the arrival speed and (conservative flight) comes back
    at it: arrivals v1, e v1, e^2 v1 (restitution applied twice would give e^2 v1 second)."""
    valve = _force_only(suction, e=0.4)
    dp, x0 = -2000.0, 1e-3
    w = valve.modes[0].omega_rad_s
    x_eq = valve.eta * dp * valve.port_area_m2 / valve.modal_stiffness_n_per_m
    inp = RigInputs(valve, 0.0, ConstantOpening(1e-6), 0.0, initial_lift_m=x0,
                    duration_s=0.004, relative_tolerance=1e-10,
                    pressure_trace=(np.array([0.0, 1.0]), np.full(2, dp)))
    res = simulate_rig(inp)
    seat = res.impacts[res.impacts[:, 1] == 1]            # SEAT_IMPACT rows
    v1 = w * np.sqrt((x0 - x_eq) ** 2 - x_eq**2)
    t1 = np.arccos(-x_eq / (x0 - x_eq)) / w
    # event location to 1e-12 of a step, integrator at rtol 1e-10: measured 2.0e-11 (time)
    # and 1.1e-10 (speed) at the first arrival, bound 1e-9; 5.0e-10 and 1.3e-9 at the
    # second and third (integration error of the flights), bound 1e-8
    assert seat[0, 0] == pytest.approx(t1, rel=1e-9)
    assert seat[0, 2] == pytest.approx(v1, rel=1e-9)
    assert seat[1, 2] == pytest.approx(0.4 * v1, rel=1e-8)
    assert seat[2, 2] == pytest.approx(0.4**2 * v1, rel=1e-8)


def test_clamped_free_beam_impact_stress_is_the_closed_form():
    """Beam moving in mode 1 with tip speed V: the free vibration it carries into the
    impact has tip amplitude V / w1 and clamp stress sqrt(3 E rho) V (module doc)."""
    e_mod, rho, h = 2.06e11, 7850.0, 0.2e-3
    (mode,), _k, info = beam_modes(free_length_m=0.02, width_m=0.006, thickness_m=h,
                                   youngs_modulus_pa=e_mod, density_kg_m3=rho,
                                   port_center_m=0.015, port_diameter_m=0.004,
                                   damping_ratio=0.0)
    v_tip = 5.0
    norm = 1.0 / np.sqrt(rho * 0.006 * h * 0.02)
    phi_tip = norm * float(cantilever_shape(1.0))           # = 2 norm
    qdot = -v_tip / phi_tip                                  # toward the seat
    stress = impact_stress_pa((info["stress_per_modal_coordinate_pa"],),
                              (mode.omega_rad_s,), (0.0,), (qdot,))
    exact = np.sqrt(3 * e_mod * rho) * v_tip
    # the identity holds to BETA1_L's 9 digits and the mode shape's tip value: measured
    # 9.5e-10; bound 1e-8 (the issue asks 2 %)
    assert stress == pytest.approx(exact, rel=1e-8)
    assert BETA1_L == pytest.approx(1.875104068711961, rel=1e-8)


def test_cycle_impacts_carry_the_arrival_stress(default_result, default_inputs):
    """Every listed impact of the one-mode reeds: stress = s |q'| / w at the seat (no
    static part), the stop's static stress plus it at the stop, from the speed before the
    rebound (a stress taken after it would be e times smaller)."""
    for name in ("suction", "discharge"):
        summary = getattr(default_result, name)
        valve = getattr(default_inputs, name)
        assert summary.impacts_per_cycle == sum(not i["chatter"] for i in summary.impacts) > 0
        s = valve.stress_per_modal_coordinate_pa[0]
        m = valve.modes[0]
        for imp in summary.impacts:
            vib = s * imp["velocity_m_s"] / m.phi_port / m.omega_rad_s
            static = s * valve.stop_lift_m / m.phi_port if imp["kind"] == "stop" else 0.0
            # round-off of the modal sums: bound 1e-9
            assert imp["stress_pa"] == pytest.approx(vib + static, rel=1e-9)
            assert 0 <= imp["crank_angle_deg"] < 360
        assert summary.max_impact_velocity_m_s == max(i["velocity_m_s"] for i in summary.impacts)
        assert summary.max_impact_velocity_m_s == pytest.approx(max(
            summary.seat_impact_velocity_m_s, summary.stop_impact_velocity_m_s or 0.0))
        worst = max(summary.max_impact_stress_pa, summary.peak_bending_stress_pa)
        assert summary.impact_fatigue_margin == pytest.approx(
            valve.endurance_limit_pa / worst, rel=1e-12)
    # the discharge reed's stop impact: stop-lift stress plus the arrival vibration
    d = default_result.discharge
    assert d.max_impact_stress_pa > d.peak_bending_stress_pa


def test_event_counts_do_not_depend_on_the_sampling(default_inputs, default_result):
    """Openings, flutter oscillations, impacts and the opening and closing angles come from
    the integrator's events: halving and doubling the output samples gives the same counts,
    and the same angles to the event resolution (the event search locates to 1e-12 of a step
    of at most 0.5 deg; the opening's threshold crossing to the interpolation, below)."""
    base = default_inputs.solver
    counts, angles = [], []
    for n in (base.output_points // 2, base.output_points, 2 * base.output_points):
        r = simulate(replace(default_inputs, solver=replace(base, output_points=n)),
                     start=default_result)
        counts.append([(getattr(r, v).openings_per_cycle, getattr(r, v).flutter_oscillations,
                        getattr(r, v).impacts_per_cycle) for v in ("suction", "discharge")])
        angles.append([getattr(getattr(r, v), a) for v in ("suction", "discharge")
                       for a in ("open_angle_deg", "close_angle_deg")])
        if n == base.output_points:
            middle = r
    assert counts[0] == counts[1] == counts[2]
    # closing: a located seat arrival, identical; opening: the lift's 0.1 %-of-peak crossing
    # after the located release, inside a sampling interval by the cubic Hermite of the
    # sampled lift and velocity: measured 8e-6 deg between 720 and 1440 samples, bound 1e-4
    for a in (angles[0], angles[2]):
        assert a[1::2] == pytest.approx(angles[1][1::2], abs=1e-9)
        assert a[0::2] == pytest.approx(angles[1][0::2], abs=1e-4)
    # the sampled angles lag by up to one sample (0.25 deg): the suction opening 53.32 ->
    # 53.5 deg, the discharge closing 7.65 -> 7.75 deg
    sampled = [default_result.suction_events.open_angle_deg,
               default_result.discharge_events.close_angle_deg]
    assert 0 < sampled[0] - angles[1][0] <= 0.25
    assert 0 < sampled[1] - angles[1][3] <= 0.25
    # the closing angle is the seat arrival itself (a logged contact's angle)
    arrivals = [i["crank_angle_deg"] for i in middle.discharge.impacts if i["kind"] == "seat"]
    assert min(arrivals, key=lambda a: abs(a - angles[1][3])) == pytest.approx(angles[1][3],
                                                                                abs=1e-9)
    assert counts[1][0][1] >= 2          # the default suction reed flutters
    # at the default sampling they are the sampled rules' counts (those are checked against
    # the independent reference cycle, tests/rom/test_reference_cycle.py)
    for v, c in zip(("suction", "discharge"), counts[1], strict=True):
        ev = getattr(default_result, f"{v}_events")
        assert c[:2] == (ev.openings_per_cycle, ev.flutter_oscillations)


def test_squeeze_film_coefficient_against_reynolds_equation():
    """K of rom/stiction.py against a finite-difference solution of Reynolds' equation for
    the annulus, d/dr (r h^3 / (12 mu) dp/dr) = r h', p = 0 at both edges, F = -int p 2 pi r dr
    (second order: 1.0e-6 at 1000 intervals, 6.3e-8 at 4000)."""
    from scipy.linalg import solve_banded

    mu, ri, s, h, hdot = 0.0174, 3.25e-3, 0.5e-3, 5e-6, 1e-3
    r = np.linspace(ri, ri + s, 4001)
    dr = r[1] - r[0]
    rm = 0.5 * (r[1:] + r[:-1])
    bands = np.zeros((3, r.size - 2))
    bands[0, 1:] = rm[1:-1] / dr**2                 # super-diagonal
    bands[1] = -(rm[:-1] + rm[1:]) / dr**2          # diagonal
    bands[2, :-1] = rm[1:-1] / dr**2                # sub-diagonal
    p = np.zeros(r.size)
    p[1:-1] = solve_banded((1, 1), bands, 12 * mu * hdot / h**3 * r[1:-1])
    force = -np.sum(0.5 * (p[1:] * r[1:] + p[:-1] * r[:-1]) * dr) * 2 * np.pi
    k = S.squeeze_film_coefficient(mu, ri, s)
    assert force > 0                                          # the film pulls back
    # measured 6.3e-8 (discretisation); bound 6e-7
    assert k * hdot / h**3 == pytest.approx(force, rel=6e-7)


def test_cycle_film_cap_is_the_downstream_pressure_over_the_land(default_inputs):
    """The cycle caps the suction film at the suction pressure over the land, the discharge
    film at the discharge pressure (not a fixed 1 bar)."""
    from rom import _dynamics as DY
    from rom.cycle import _arrays

    oily = {v: replace(getattr(default_inputs, v), stiction=True) for v in ("suction",
                                                                           "discharge")}
    vp = _arrays(replace(default_inputs, **oily)).vp
    for k, (v, p) in enumerate((("suction", default_inputs.suction_pressure_pa),
                                ("discharge", default_inputs.discharge_pressure_pa))):
        assert vp[k, DY.VP_FCAP] == pytest.approx(p * oily[v].land_area_m2(), rel=1e-14)


def test_stiction_opening_delay_against_the_closed_form(suction):
    """Reed held on its seat under an opening dp rising at a constant rate: the oil film
    (20 cSt machine oil, 5 um) carries the force, so the lift reaches h0 at
    t = sqrt((K / a) (1 / h0^2 - 1 / (4 h0^2))) (rom/stiction.py), a = eta A_fe dp'."""
    mu = S.dynamic_viscosity_pa_s(S.REFERENCE_OIL_CST, S.MINERAL_OIL_DENSITY_KG_M3)
    h0 = 5e-6
    valve = _force_only(suction, zeta=0.0, stiction=True, oil_viscosity_pa_s=mu,
                        oil_film_thickness_m=h0, seat_land_width_m=1.0e-3)
    rate = 2.0e6                                              # Pa/s
    a = valve.eta * valve.port_area_m2 * rate
    kq = valve.squeeze_film_coefficient()
    t_ref = S.film_lift_time_s(h0, coefficient=kq, film_thickness_m=h0, force_rate_n_s=a)
    cap = valve.stiction_force_cap_n(101325.0)
    assert a * t_ref < 0.5 * cap                              # the film, not its cap, holds
    inp = RigInputs(valve, 0.0, ConstantOpening(1e-6), 0.0, duration_s=1.5 * t_ref,
                    sample_rate_hz=2e6 / t_ref, relative_tolerance=1e-10,
                    pressure_trace=(np.array([0.0, 1.0]), np.array([0.0, rate])))
    res = simulate_rig(inp)
    x = res.lift_m
    i = int(np.argmax(x >= h0))
    t_sim = np.interp(h0, x[i - 1:i + 1], res.time_s[i - 1:i + 1])
    # neglected: the spring, k h0 / (a t) = 2.3e-3 at the crossing, inertia far less;
    # measured 5.0e-4; bound 5e-3 (the issue asks 1 %)
    assert t_sim == pytest.approx(t_ref, rel=5e-3)
    # without oil the reed leaves at once: h0 reached at 2.6 % of t_ref (measured)
    dry = simulate_rig(replace(inp, valve=replace(valve, stiction=False)))
    assert dry.time_s[int(np.argmax(dry.lift_m >= h0))] < 0.1 * t_ref


def test_breakaway_is_the_earlier_of_film_release_and_cap():
    k, h0 = 4.9e-13, 5e-6
    t_star = np.sqrt(k / 100.0) / h0
    assert S.breakaway_time_s(coefficient=k, film_thickness_m=h0, force_rate_n_s=100.0,
                              force_cap_n=1e9) == pytest.approx(t_star, rel=1e-15)
    assert S.breakaway_time_s(coefficient=k, film_thickness_m=h0, force_rate_n_s=100.0,
                              force_cap_n=0.1) == pytest.approx(1e-3, rel=1e-15)
    assert S.film_lift_time_s(1e3, coefficient=k, film_thickness_m=h0,
                              force_rate_n_s=100.0) == pytest.approx(t_star, rel=1e-6)
    assert S.dynamic_viscosity_pa_s(20.0, 870.0) == pytest.approx(0.0174, rel=1e-12)


def test_summary_has_the_life_figures(default_result):
    """Summary JSON: the impact list and the life figures are there, with the contract's
    names (the report reads them)."""
    out = default_result.summary()
    for v in ("suction", "discharge"):
        for key in ("impacts_per_cycle", "max_impact_velocity_m_s", "max_impact_stress_pa",
                    "impact_fatigue_margin", "impacts", "seat_impact_velocity_m_s",
                    "stop_impact_velocity_m_s", "fatigue_margin"):
            assert key in out[v]
        assert isinstance(out[v]["impacts"], list)
        assert set(out[v]["impacts"][0]) == {"crank_angle_deg", "kind", "velocity_m_s",
                                             "stress_pa", "chatter"}


def _log(rows):
    """An event log in the cycle kernel's layout (time, valve, kind, value, modal state)."""
    out = np.zeros((len(rows), 6))
    for i, (t, kind, value) in enumerate(rows):
        out[i, [EV_T, EV_VALVE, EV_KIND, EV_VALUE]] = (t, 0, int(kind), value)
    return out


def test_a_chatter_sequence_counts_as_one_impact():
    """Closed-form bounce of an undamped one-mode reed under a constant closing force
    (x_eq < 0; Rao sec. 2.2): it arrives at v1 and leaves at e v1, rising to h with
    (h - x_eq)^2 = x_eq^2 + (e v1 / w)^2, and so on with e^j. With e = 0.4, x0 = 1 mm and
    x_eq = -0.15 mm the hops are 0.33, 0.086, 0.017, 0.003 ... mm: the first two are more than
    5 % of the peak lift away from the seat (impacts of their own), the rest a chatter that
    belongs to the third impact. Counting every contact would give 8."""
    e, x0, x_eq, w = 0.4, 1e-3, -0.15e-3, 2 * np.pi * 350.0
    v = w * np.sqrt((x0 - x_eq) ** 2 - x_eq**2)
    rows, t, hops = [(0.0, EventKind.SEAT_RELEASE, 0.0), (1.0, EventKind.LIFT_MAX, x0)], 2.0, []
    for j in range(8):
        rows.append((t, EventKind.SEAT_IMPACT, v * e**j))
        h = x_eq + np.sqrt(x_eq**2 + (e ** (j + 1) * v / w) ** 2)
        hops.append(h)
        rows.append((t + 0.5, EventKind.LIFT_MAX, h))
        t += 1.0
    rows[-1] = (t, EventKind.SEAT_REST, 0.0)          # the last hop ends at rest
    flags = chatter_flags(_log(rows), 0, stop_lift_m=None)
    chatter = [flags[r[0]] for r in rows if r[1] == EventKind.SEAT_IMPACT]
    assert np.allclose(hops[:4], [0.33e-3, 0.086e-3, 0.017e-3, 0.0028e-3], rtol=0.05)
    expected = [False] + [h < IMPACT_EXCURSION_FRACTION * x0 for h in hops[:7]]
    assert chatter == expected == [False, False, False] + [True] * 5
    # a chatter on the stop: hops away from the stop below 5 % of the stop lift
    stop = 1e-3
    rows = [(0.0, EventKind.SEAT_RELEASE, 0.0), (1.0, EventKind.STOP_IMPACT, 6.0),
            (2.0, EventKind.LIFT_MIN, 0.99e-3), (3.0, EventKind.STOP_IMPACT, 0.5),
            (4.0, EventKind.LIFT_MIN, 0.2e-3), (5.0, EventKind.STOP_IMPACT, 2.0),
            (6.0, EventKind.SEAT_IMPACT, 4.0), (7.0, EventKind.LIFT_MAX, 0.01e-3),
            (8.0, EventKind.SEAT_IMPACT, 0.3), (9.0, EventKind.SEAT_REST, 0.0)]
    flags = chatter_flags(_log(rows), 0, stop_lift_m=stop)
    assert [flags[t] for t in (1.0, 3.0, 5.0, 6.0, 8.0)] == [False, True, False, False, True]


def test_default_impacts_count_the_slams_not_the_chatter(default_result):
    """The default suction reed slams the seat four times (the flutter returns at 3.27,
    2.33, 1.62 and 0.91 m/s) and then chatters to rest; the discharge reed hits its stop
    twice and the seat twice. Each counted impact follows a logged excursion of at least
    5 % of the peak lift from that surface, each chatter hop a smaller one; the list keeps
    every contact."""
    log = default_result.impacts
    for name, k, expected in (("suction", 0, 4), ("discharge", 1, 4)):
        summary = getattr(default_result, name)
        assert summary.impacts_per_cycle == expected < len(summary.impacts)
        rows = log[log[:, EV_VALVE] == k]
        rows = rows[np.argsort(rows[:, EV_T])]
        peak = max(rows[rows[:, EV_KIND] == int(EventKind.LIFT_MAX), EV_VALUE].max(),
                   getattr(default_result.inputs, name).stop_lift_m or 0.0)
        seat = [i for i in summary.impacts if i["kind"] == "seat"]
        arrivals = rows[rows[:, EV_KIND] == int(EventKind.SEAT_IMPACT)]
        for imp, row in zip(seat, arrivals, strict=True):
            before = rows[(rows[:, EV_T] < row[EV_T])]
            last = before[np.isin(before[:, EV_KIND], (int(EventKind.SEAT_IMPACT),
                                                       int(EventKind.SEAT_RELEASE)))]
            since = before[before[:, EV_T] > (last[-1, EV_T] if last.size else -np.inf)]
            lifts = since[since[:, EV_KIND] == int(EventKind.LIFT_MAX), EV_VALUE]
            reached = max(lifts.max() if lifts.size else 0.0,
                          1.0 if (since[:, EV_KIND] == int(EventKind.STOP_IMPACT)).any() else 0)
            if last.size:   # (the first arrival's excursion wraps round the revolution)
                assert imp["chatter"] == (reached < IMPACT_EXCURSION_FRACTION * peak)
    speeds = [i["velocity_m_s"] for i in default_result.suction.impacts if not i["chatter"]]
    assert speeds == pytest.approx([3.27, 2.33, 1.62, 0.91], abs=0.01)


def test_located_opening_of_a_cubic_lift_is_exact():
    """A reed released from rest at t0 under a linearly rising force lifts as c (t - t0)^3;
    the lift crosses the threshold at t0 + (threshold / c)^(1/3), which the cubic Hermite of
    the sampled lift and velocity reproduces exactly (round-off: measured 3e-13 deg)."""
    from rom.events import located_opening_deg

    period, n, t0, c = 0.02, 360, 0.00287, 2.0e3
    t = np.arange(n) * period / n
    x = np.where(t > t0, c * (t - t0) ** 3, 0.0)
    v = np.where(t > t0, 3 * c * (t - t0) ** 2, 0.0)
    start = t0 / period * 360.0
    for threshold in (1e-9, 2e-6, 5e-5):
        exact = (t0 + (threshold / c) ** (1 / 3)) / period * 360.0
        got = located_opening_deg(x, v, start_deg=start, threshold_m=threshold,
                                  period_s=period)
        assert got == pytest.approx(exact, abs=1e-9)
