"""A valve alone: free vibration, seat impact, restitution, rest (closed-form oscillator).

The gas force is switched off (flow and force areas zero), so the suction reed is the
single-degree-of-freedom oscillator m x'' + c x' + k x = -F_preload with a unilateral seat:
released from x0 with zero speed it reaches the seat at the first zero of
x(t) = x0 e^{-zeta w t} (cos w_d t + zeta / sqrt(1 - zeta^2) sin w_d t) (e.g. Rao,
*Mechanical Vibrations*, sec. 2.6), and an impact of restitution e reverses e times the speed.
"""

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from rom import _kernels as K
from rom.cycle import SolverOptions, initial_state, revolution, state_layout
from rom.flow import ValveFlow


def _inputs(default_inputs, *, zeta=0.0, preload=0.0, e=0.3, stop=None):
    v = default_inputs.suction
    x = np.linspace(0, 3e-3, 5)
    dead = ValveFlow(x, np.zeros(5), np.zeros(5), v.port_area_m2)
    modes = (replace(v.modes[0], damping_ratio=zeta),)
    valve = replace(v, flow=dead, modes=modes, preload_n=preload, seat_restitution=e,
                    stop_lift_m=stop)
    return replace(default_inputs, suction=valve, heat_transfer=False, piston_gap_m=0.0,
                   solver=SolverOptions(relative_tolerance=1e-9, max_step_deg=0.2))


def _release(inputs, x0):
    y, flags = initial_state(inputs)
    o = state_layout(inputs)["suction"]
    y[o] = x0 / inputs.suction.modes[0].phi_port
    flags[0] = K.FREE
    return revolution(inputs, y, flags)


def test_free_vibration_frequency_and_first_impact(default_inputs):
    inputs = _inputs(default_inputs, zeta=0.0)
    mode = inputs.suction.modes[0]
    w = mode.omega_rad_s
    # sqrt(k/m) of the port-referred record equals the mode's frequency by construction
    k, m = inputs.suction.modal_stiffness_n_per_m, inputs.suction.modal_mass_kg
    assert np.sqrt(k / m) / (2 * np.pi) == pytest.approx(mode.frequency_hz, rel=1e-12)
    x0 = 1e-3
    _y, _f, _s, impacts = _release(inputs, x0)
    seat = impacts[(impacts[:, 1] == 0) & np.isin(impacts[:, 2], (1, 3))]
    t1, v1 = seat[0, 0], seat[0, 3]
    # quarter period and x0 w; the integrator is run at rtol 1e-9, events located to 1e-12 of
    # the step: measured 2.7e-13 and 3.4e-12, rebounds 2.0e-11, intervals 8.6e-13; bound 2e-10
    assert t1 == pytest.approx(np.pi / (2 * w), rel=2e-10)
    assert v1 == pytest.approx(x0 * w, rel=2e-10)
    # rebounds: speed e^k v1, every half period (undamped)
    e = inputs.suction.seat_restitution
    n = min(4, len(seat))
    assert np.allclose(seat[1:n, 3], v1 * e ** np.arange(1, n), rtol=2e-10, atol=0)
    assert np.allclose(np.diff(seat[:n, 0]), np.pi / w, rtol=2e-10, atol=0)


@pytest.mark.parametrize("zeta", [0.02, 0.1])
def test_damped_release_against_closed_form(default_inputs, zeta):
    inputs = _inputs(default_inputs, zeta=zeta)
    w = inputs.suction.modes[0].omega_rad_s
    wd = w * np.sqrt(1 - zeta**2)
    x0 = 1e-3

    def x(t):
        return x0 * np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2)
                                             * np.sin(wd * t))

    def v(t):
        return -x0 * w / np.sqrt(1 - zeta**2) * np.exp(-zeta * w * t) * np.sin(wd * t)

    t_ref = brentq(x, 0.1 / w, np.pi / wd, xtol=1e-16, rtol=1e-15)
    _y, _f, _s, impacts = _release(inputs, x0)
    seat = impacts[(impacts[:, 1] == 0) & np.isin(impacts[:, 2], (1, 3))]
    # measured 3.4e-12 (zeta 0.02) and 5.8e-10 (zeta 0.1); bound 5e-9
    assert seat[0, 0] == pytest.approx(t_ref, rel=5e-9)
    assert seat[0, 3] == pytest.approx(abs(v(t_ref)), rel=5e-9)


def test_preloaded_reed_comes_to_rest_without_chatter(default_inputs):
    inputs = _inputs(default_inputs, zeta=0.02, preload=0.05, e=0.5)
    y, flags, samples, impacts = _release(inputs, 2e-4)
    mine = impacts[impacts[:, 1] == 0]
    assert flags[0] == K.SEAT                      # held on the seat at the end
    assert 3 in mine[:, 2]                         # it came to rest (impact below rest speed)
    assert 5 not in mine[:, 2]                     # and never left again: no chatter
    speeds = mine[mine[:, 2] == 1, 3]
    assert np.all(np.diff(speeds) < 0)             # every rebound slower than the last
    lift = samples[:, 1 + K.A_X_S]
    assert np.all(np.abs(lift[len(lift) // 2:]) < 1e-12)  # held: round-off only


def test_reed_resting_on_seat_with_preload_stays(default_inputs):
    inputs = _inputs(default_inputs, preload=0.05)
    y, flags = initial_state(inputs)
    _y, flags, samples, impacts = revolution(inputs, y, flags)
    assert flags[0] == K.SEAT and not np.any(impacts[:, 1] == 0)
    assert np.all(np.abs(samples[:, 1 + K.A_X_S]) < 1e-12)


def test_stop_impact_and_restitution(default_inputs):
    """Released below a stop with an opening preload-free push: the reed swings to the stop."""
    inputs = _inputs(default_inputs, zeta=0.0, stop=0.5e-3)
    y, flags = initial_state(inputs)
    o = state_layout(inputs)["suction"]
    w = inputs.suction.modes[0].omega_rad_s
    phi = inputs.suction.modes[0].phi_port
    v0 = 3.0  # m/s upward from the seat: free amplitude v0/w > stop
    y[o + 1] = v0 / phi
    flags[0] = K.FREE
    _y, _f, _s, impacts = revolution(inputs, y, flags)
    stop = impacts[(impacts[:, 1] == 0) & np.isin(impacts[:, 2], (2, 4))]
    x_s = 0.5e-3
    t_ref = np.arcsin(x_s * w / v0) / w          # x = (v0/w) sin(w t)
    v_ref = v0 * np.cos(w * t_ref)
    assert stop[0, 0] == pytest.approx(t_ref, rel=1e-11)  # measured 1.3e-12
    assert stop[0, 3] == pytest.approx(v_ref, rel=1e-11)  # measured 8e-13


def test_integrator_converges_at_fifth_order_on_a_closed_cylinder(default_case):
    """Closed, adiabatic, leak-free ideal-gas cylinder (both valves sealed): the exact
    solution is p V^kappa = const. With error control switched off (rtol = 1) the step is the
    cap, and the error over a revolution falls as h^5 (Dormand-Prince 5(4); its dense output
    is 4th order, so the fitted order lies between 4.3 and 5.7)."""
    from reedsim.pipeline import build

    case = default_case.replace({"cylinder.gas_model": "ideal", "cylinder.heat_transfer": "none",
                                 "cylinder.piston_gap_m": 0.0,
                                 "suction_heating.model": "effectiveness"})
    base = build.cycle_inputs(case)

    def sealed(v):
        x = np.linspace(0, 1e-3, 3)
        return replace(v, flow=ValveFlow(x, np.zeros(3), np.zeros(3), v.port_area_m2))

    base = replace(base, suction=sealed(base.suction), discharge=sealed(base.discharge))
    steps, errors = [8.0, 4.0, 2.0, 1.0], []
    for h in steps:
        inputs = replace(base, solver=SolverOptions(relative_tolerance=1.0, max_step_deg=h,
                                                    output_points=360))
        y, flags = initial_state(inputs)
        _y, _f, samples, _i = revolution(inputs, y, flags)
        p = samples[:, 1 + K.A_P]
        volume = inputs.kinematics.volume_m3(np.radians(np.arange(360.0)))
        exact = p[0] * (volume[0] / volume) ** inputs.gas.params[12]
        errors.append(np.max(np.abs(p / exact - 1)))
    order = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert 4.3 < order < 5.7
    assert errors[-1] < 1e-8


def test_both_kernels_read_one_valve_vector(default_inputs):
    """The cycle and the rig hand the shared core (rom._dynamics) the same valve vector:
    ValveModel.kernel_parameters() as its head, the point mass at the port after it; the
    cycle's own columns come after the shared ones."""
    from rom import _dynamics as DY
    from rom.cycle import _arrays
    from rom.rig import _valve_vector
    from rom.valve import N_KERNEL_PARAMETERS

    v = default_inputs.suction
    assert N_KERNEL_PARAMETERS == DY.N_VP_HEAD == v.kernel_parameters().size
    cycle_row = _arrays(default_inputs).vp[0]
    rig_row, _modes = _valve_vector(v, 0.0)
    assert rig_row.size == DY.N_VP
    assert np.array_equal(cycle_row[:DY.N_VP], rig_row)
    assert min(K.VP_NPRES, K.VP_HASTRACE, K.VP_NTRACE) == DY.N_VP


def test_event_kinds_are_named(default_inputs):
    """The event log's kind column holds EventKind values (no magic numbers): a valve
    released from 1 mm hits the seat (SEAT_IMPACT) before anything else."""
    from rom._dynamics import EventKind, ValveState

    _y, _f, _s, impacts = _release(_inputs(default_inputs), 1e-3)
    kinds = {EventKind(int(k)) for k in impacts[impacts[:, 1] == 0, 2]}
    assert EventKind(int(impacts[0, 2])) is EventKind.SEAT_IMPACT
    assert kinds <= {EventKind.SEAT_IMPACT, EventKind.SEAT_REST, EventKind.SEAT_RELEASE,
                     EventKind.LIFT_MAX, EventKind.LIFT_MIN}
    assert K.SEAT == ValveState.SEAT and K.FREE == ValveState.FREE


def test_a_held_valve_pulled_off_its_seat_at_the_start_is_released(default_inputs):
    """Started held on the seat with a preload pulling it open (negative preload: the
    multiplier is negative from t = 0), the valve is released at once (SEAT_RELEASE at t0)
    and then moves away from the seat, as the rig kernel has always done. Without the rule
    it stayed glued to the seat until the multiplier crossed zero from above."""
    from rom._dynamics import EventKind

    inputs = _inputs(default_inputs, preload=-0.05)
    y, flags = initial_state(inputs)
    flags[0] = K.SEAT
    _y, _f, samples, impacts = revolution(inputs, y, flags)
    first = impacts[impacts[:, 1] == 0][0]
    assert first[0] == 0.0 and EventKind(int(first[2])) is EventKind.SEAT_RELEASE
    # a pull of 0.05 N on k x = F: the reed leaves the seat (lift of order F / k)
    k = inputs.suction.modal_stiffness_n_per_m
    assert samples[:, 1 + K.A_X_S].max() > 0.5 * 0.05 / k
