"""Compiled (numba) kernel of the pressure-pulse rig: network right-hand side, contact, DOPRI5.

Nothing here is public; :mod:`rom.rig` lays out the arrays. The valve (modal dynamics with
the point mass at the port, the orifice, the contact rules of docs/interfaces.md "Contact") is
:mod:`rom._dynamics`, shared with the cycle; the Dormand-Prince step is :mod:`rom._dopri`.
The kernel's arrays travel between the step functions as one tuple
``P = (g, disc, trace, vp, modes, ft)``; the valve arrays (and the disc and trace tables)
have a leading index of length one, the layout of the cycle's two valves (:mod:`rom._dynamics`).

State ``y``: manifold gas mass and internal energy, the valve's modal coordinates and
velocities, then two quadratures (mass through the disc, mass through the valve).
"""

from __future__ import annotations

import math

import numpy as np

from rom import _dopri as D
from rom._dynamics import (
    AT_SEAT,
    FREE,
    N_VP,
    SEAT,
    STOP,
    VP_N,
    contact_event,
    contact_event_values,
    film_force,
    flow_areas,
    hermite,
    modal_lift,
    modal_rhs,
    nozzle,
    orifice_flux,
)
from rom._jit import A1, A2, A3, F8, I8, kernel, kernel_inline, kernel_typed

__all__ = ["FREE", "SEAT", "STOP", "N_VP"]

# gas / network vector
(G_R, G_KAPPA, G_CV, G_PSUP, G_TSUP, G_PATM, G_TATM, G_V, G_ISOTHERMAL, G_PERIOD, G_NDISC,
 G_PRESCRIBED, G_NTRACE) = range(13)
N_G = 13
# aux vector
(A_P, A_T, A_X, A_XD, A_MDISC, A_MVALVE, A_ADISC, A_LAM, A_FORCE, A_DP) = range(10)
N_AUX = 10
N_QUAD = 2
N_EVENTS = 2             # event functions: seat (or release) and stop
EVENT_LOG_ROWS = 200000  # (time, EventKind, speed)
MAX_STEPS = 20000000
Y_VALVE = 2              # the valve's modal coordinates start here in y


@kernel
def disc_area(t, g, disc):
    """Effective open area of the rotating disc at time t (periodic table or constant)."""
    period = g[G_PERIOD]
    if period <= 0.0:
        return disc[0, 0, 1]
    tm = t - period * math.floor(t / period)
    return max(hermite(tm, disc, 0, int(g[G_NDISC]), 1), 0.0)


@kernel
def _quasi_static_pressure(a_disc, a_valve, g):
    """Manifold pressure of a volume-less manifold: disc inflow = valve outflow (bisection)."""
    ps, pa = g[G_PSUP], g[G_PATM]
    r, kappa, ts = g[G_R], g[G_KAPPA], g[G_TSUP]
    rho_s = ps / (r * ts)
    if a_disc <= 0.0:
        return pa
    if a_valve <= 0.0:
        return ps
    lo, hi = pa, ps
    for _it in range(80):
        p = 0.5 * (lo + hi)
        f = nozzle(a_disc, ps, rho_s, p, kappa) - nozzle(a_valve, p, p / (r * ts), pa, kappa)
        if f > 0.0:
            lo = p
        else:
            hi = p
        if hi - lo < 1e-10 * ps:
            break
    return 0.5 * (lo + hi)


@kernel_inline
def _manifold_state(t, y, g, trace, a_disc, a_valve):
    """Manifold pressure and temperature: prescribed, quasi-static, isothermal or adiabatic."""
    r, ts, vol = g[G_R], g[G_TSUP], g[G_V]
    if g[G_PRESCRIBED] > 0:
        return g[G_PATM] + hermite(t, trace, 0, int(g[G_NTRACE]), 1), ts
    if vol <= 0.0:
        return _quasi_static_pressure(a_disc, a_valve, g), ts  # isenthalpic ideal gas
    if g[G_ISOTHERMAL] > 0:
        return y[0] * r * ts / vol, ts
    temp = y[1] / (y[0] * g[G_CV])
    return y[0] * r * temp / vol, temp


@kernel
def evaluate(t, y, flag, g, disc, trace, vp, modes, ft, dy, aux):
    """Right-hand side dy/dt and the auxiliary values at (t, y); the arrays are those of
    ``P``, passed one by one."""
    n = int(vp[0, VP_N])
    r, kappa = g[G_R], g[G_KAPPA]
    cp = g[G_CV] + r
    ps, ts, pa, ta = g[G_PSUP], g[G_TSUP], g[G_PATM], g[G_TATM]
    for i in range(y.size):
        dy[i] = 0.0
    x, xd = modal_lift(y, Y_VALVE, n, modes, 0)
    a_valve, a_force = flow_areas(x, ft, vp, 0)
    a_disc = disc_area(t, g, disc)
    p, temp = _manifold_state(t, y, g, trace, a_disc, a_valve)
    rho = p / (r * temp)
    h = cp * temp
    # flows: disc (supply -> manifold) and valve (manifold -> atmosphere), signed
    m_disc, e_disc = orifice_flux(a_disc, ps, ps / (r * ts), cp * ts, p, rho, h, kappa)
    m_valve, e_valve = orifice_flux(a_valve, p, rho, h, pa, pa / (r * ta), cp * ta, kappa)
    if g[G_PRESCRIBED] <= 0 and g[G_V] > 0.0:
        dy[0] = m_disc - m_valve
        if g[G_ISOTHERMAL] <= 0:
            dy[1] = e_disc - e_valve
    dy[Y_VALVE + 2 * n] = m_disc
    dy[Y_VALVE + 1 + 2 * n] = m_valve
    dp0 = p - pa
    force = dp0 * a_force
    lam = modal_rhs(y, Y_VALVE, n, modes, vp, 0, flag, force, film_force(flag, x, xd, vp, 0),
                    dy)
    aux[A_P] = p
    aux[A_T] = temp
    aux[A_X] = x
    aux[A_XD] = xd
    aux[A_MDISC] = m_disc
    aux[A_MVALVE] = m_valve
    aux[A_ADISC] = a_disc
    aux[A_LAM] = lam
    aux[A_FORCE] = force
    aux[A_DP] = dp0


@kernel
def event_values(flag, aux, vp, gv):
    """Event functions; an event fires when one goes from > 0 to <= 0."""
    contact_event_values(flag, aux[A_X], aux[A_LAM], vp, 0, gv, 0)


@kernel_typed(I8, F8, A1, I8, A2, A3, A2, I8)
def apply_event(side, t, y, flag, vp, modes, ev, nev):
    """Impact (or rest) at the seat or the stop, or release; logs (time, EventKind, speed)
    in ev[nev]; returns the new state."""
    new, kind, speed = contact_event(side, flag, y, Y_VALVE, int(vp[0, VP_N]), modes, vp, 0)
    if nev < ev.shape[0]:
        ev[nev, 0] = t
        ev[nev, 1] = kind
        ev[nev, 2] = speed
    return new


@kernel_inline
def _try_step(t, h, y, flag, P, ks, yt, y1, aux1):
    """The six new stages of a Dormand-Prince step into ks[1..6]; the 5th-order solution
    into y1 (its right-hand side is k7)."""
    g, disc, trace, vp, modes, ft = P
    for st in range(6):
        D.stage_state(st, h, y, ks, yt, False)
        evaluate(t + D.TABLEAU_C[st] * h, yt, flag, g, disc, trace, vp, modes, ft, ks[st + 1],
                 aux1)
    for i in range(y.size):
        y1[i] = yt[i]


@kernel_inline
def _locate(j, g_lo, g_hi, t, h, rc, flag, P, yd, yt, aux, gtmp, br):
    """Fraction s of the step where event j crosses zero (Illinois regula falsi)."""
    g, disc, trace, vp, modes, ft = P
    D.illinois_start(g_lo, g_hi, br)
    for _it in range(D.ILLINOIS_ITERATIONS):
        s = D.illinois_point(br)
        D.dense(rc, s, yd)
        evaluate(t + s * h, yd, flag, g, disc, trace, vp, modes, ft, yt, aux)
        event_values(flag, aux, vp, gtmp)
        if D.illinois_update(br, s, gtmp[j]):
            break
    return br[1]


@kernel_inline
def _first_event(t, h, rc, flag, P, g0, g1, yd, yt, aux, gtmp, br):
    """The earliest event of the accepted step: (fraction, index or -1)."""
    s_ev = 2.0
    i_ev = -1
    for j in range(N_EVENTS):
        if D.crossed(g0[j], g1[j]):
            s = _locate(j, g0[j], g1[j], t, h, rc, flag, P, yd, yt, aux, gtmp, br)
            if s < s_ev:
                s_ev, i_ev = s, j
    return s_ev, i_ev


@kernel_inline
def _store(samples, i, t, flag, aux, y):
    """Sample row i: time, contact flag, the aux vector, the state."""
    samples[i, 0] = t
    samples[i, 1] = flag
    for c in range(N_AUX):
        samples[i, 2 + c] = aux[c]
    for c in range(y.size):
        samples[i, 2 + N_AUX + c] = y[c]


@kernel_inline
def _write_samples(samples, next_out, t_end, t, h, t_stop, rc, flag, P, yd, yt, aux):
    """Samples at t_end i / (n_out - 1) up to t_stop; returns the next sample index."""
    g, disc, trace, vp, modes, ft = P
    n_out = samples.shape[0]
    while next_out < n_out:
        t_out = t_end * next_out / (n_out - 1)
        if t_out > t_stop:
            break
        D.dense(rc, (t_out - t) / h, yd)
        evaluate(t_out, yd, flag, g, disc, trace, vp, modes, ft, yt, aux)
        _store(samples, next_out, t_out, flag, aux, yd)
        next_out += 1
    return next_out


@kernel_inline
def _switch(side, t, y, flag, P, ev, nev, k1, aux, g0):
    """Apply an event at (t, y) and restart the event functions; returns the new state."""
    flag = apply_event(side, t, y, flag, P[3], P[4], ev, nev)
    _restart(t, y, flag, P, k1, aux, g0)
    D.wait_after_switch(g0)
    return flag


@kernel_inline
def _restart(t, y, flag, P, k1, aux, g0):
    """Right-hand side and event functions at the start or after an event."""
    g, disc, trace, vp, modes, ft = P
    evaluate(t, y, flag, g, disc, trace, vp, modes, ft, k1, aux)
    event_values(flag, aux, vp, g0)


def integrate(t_end, y0, flag0, P, atol, rtol, hmax, n_out):
    """Integrate from t = 0 to t_end; samples at t_end i / (n_out - 1). Returns samples, the
    event log and counters (steps, rejected steps, events, samples, 1 if complete).

    The arrays are allocated here, in Python; the compiled step loop (:func:`_run`)
    allocates nothing."""
    y = np.array(y0, dtype=np.float64)
    W = D.workspace(y0.size) + (np.zeros(N_AUX), np.zeros(N_AUX), np.zeros(N_EVENTS),
                                np.zeros(N_EVENTS), np.zeros(N_EVENTS), np.zeros(5))
    samples = np.zeros((n_out, 2 + N_AUX + y0.size))
    ev = np.zeros((EVENT_LOG_ROWS, 3))
    counters = np.zeros(5)
    _run(float(t_end), y, int(flag0), P, W, atol, float(rtol), float(hmax), samples, ev,
         counters)
    next_out, nev = int(counters[3]), int(counters[2])
    return samples[:next_out], ev[:min(nev, ev.shape[0])], counters


@kernel
def _run(t_end, y, flag, P, W, atol, rtol, hmax, samples, ev, counters):
    """The step loop on the work arrays W (see integrate)."""
    ks, yt, y1, yd, rc, aux, aux1, g0, g1, gtmp, br = W
    n_out = samples.shape[0]
    nev, n_steps, n_reject, next_out = 0, 0, 0, 0
    t = 0.0
    _restart(t, y, flag, P, ks[0], aux, g0)
    if flag != FREE and g0[AT_SEAT] <= 0.0:  # loaded off its contact from the start: release
        flag = _switch(AT_SEAT, t, y, flag, P, ev, nev, ks[0], aux, g0)
        nev += 1
    h = hmax * 0.1
    while t < t_end * (1 - 1e-14) and n_steps < MAX_STEPS:
        h = min(h, hmax, t_end - t)
        _try_step(t, h, y, flag, P, ks, yt, y1, aux1)
        err = D.error_norm(h, y, y1, ks, atol, rtol)
        if not (err <= 1.0):
            n_reject += 1
            h = D.rejected_step(h, err)
            if h < 1e-14 * t_end:
                break
            continue
        n_steps += 1
        D.dense_coefficients(rc, h, y, y1, ks)
        event_values(flag, aux1, P[3], g1)
        s_ev, i_ev = _first_event(t, h, rc, flag, P, g0, g1, yd, yt, aux, gtmp, br)
        t_stop = t + h if i_ev < 0 else t + s_ev * h
        next_out = _write_samples(samples, next_out, t_end, t, h, t_stop, rc, flag, P, yd, yt,
                                  aux)
        if i_ev < 0:
            t, h = D.accept(t, h, err, y, y1, ks, g0, g1)
            continue
        t = t_stop
        D.dense(rc, s_ev, y)
        flag = _switch(i_ev, t, y, flag, P, ev, nev, ks[0], aux, g0)
        nev += 1
        h = max(h * s_ev, 1e-9 * hmax)
    if next_out == n_out - 1 and t >= t_end * (1 - 1e-12):  # the end point, lost to rounding
        _restart(t, y, flag, P, yt, aux, gtmp)
        _store(samples, next_out, t_end, flag, aux, y)
        next_out += 1
    counters[0], counters[1], counters[2], counters[3] = n_steps, n_reject, nev, next_out
    counters[4] = 1.0 if next_out >= n_out else 0.0
