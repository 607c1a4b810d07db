"""Compiled (numba) kernel of the pressure-pulse rig: network right-hand side, contact, DOPRI5.

Nothing here is public; :mod:`rom.rig` lays out the arrays. The orifice and table helpers
are the cycle's (:func:`rom._kernels.nozzle`, :func:`rom._kernels.hermite`), and the contact
rules are those of INTERFACES.md "Contact" (impact with restitution through modal velocity
jumps, rest below ``contact_rest_speed_m_s``, hold with the multiplier ``lambda``, release
when it changes sign).

State ``y``: manifold gas mass and internal energy, the valve's modal coordinates and
velocities, then two quadratures (mass through the disc, mass through the valve).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rom._kernels import hermite, nozzle

FREE, SEAT, STOP = 0, 1, 2

# gas / network vector
(G_R, G_KAPPA, G_CV, G_PSUP, G_TSUP, G_PATM, G_TATM, G_V, G_ISOTHERMAL, G_PERIOD, G_NDISC,
 G_PRESCRIBED, G_NTRACE) = range(13)
N_G = 13
# valve vector
(V_N, V_HASSTOP, V_STOP, V_ESEAT, V_ESTOP, V_PRELOAD, V_APORT, V_ALEAK, V_VREST, V_NK,
 V_STICTION, V_KSQ, V_H0, V_FCAP, V_MADD) = range(15)
N_V = 15
# aux vector
(A_P, A_T, A_X, A_XD, A_MDISC, A_MVALVE, A_ADISC, A_LAM, A_FORCE, A_DP) = range(10)
N_AUX = 10
N_QUAD = 2


@njit(cache=True)
def disc_area(t, g, disc):
    """Effective open area of the rotating disc at time t (periodic table or constant)."""
    period = g[G_PERIOD]
    if period <= 0.0:
        return disc[0, 1]
    tm = t - period * math.floor(t / period)
    return max(hermite(tm, disc, int(g[G_NDISC]), 1), 0.0)


@njit(cache=True)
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


@njit(cache=True)
def evaluate(t, y, flag, g, disc, trace, vp, modes, ft, dy, aux):
    """Right-hand side dy/dt and the auxiliary values at (t, y)."""
    n = int(vp[V_N])
    r, kappa, cv = g[G_R], g[G_KAPPA], g[G_CV]
    cp = cv + r
    ps, ts, pa, ta, vol = g[G_PSUP], g[G_TSUP], g[G_PATM], g[G_TATM], g[G_V]
    for i in range(y.size):
        dy[i] = 0.0
    x = 0.0
    xd = 0.0
    for i in range(n):
        x += modes[i, 2] * y[2 + i]
        xd += modes[i, 2] * y[2 + n + i]
    nk = int(vp[V_NK])
    xa = max(x, 0.0)
    a_valve = hermite(xa, ft, nk, 1) + vp[V_ALEAK]
    a_force = hermite(xa, ft, nk, 3)
    a_disc = disc_area(t, g, disc)
    rho_s, rho_a = ps / (r * ts), pa / (r * ta)

    # manifold state
    if g[G_PRESCRIBED] > 0:
        p = pa + hermite(t, trace, int(g[G_NTRACE]), 1)
        temp = ts
    elif vol <= 0.0:
        p = _quasi_static_pressure(a_disc, a_valve, g)
        temp = ts  # isenthalpic throttling of an ideal gas
    elif g[G_ISOTHERMAL] > 0:
        temp = ts
        p = y[0] * r * temp / vol
    else:
        temp = y[1] / (y[0] * cv)
        p = y[0] * r * temp / vol
    rho = p / (r * temp)
    h = cp * temp

    # flows: disc (supply -> manifold) and valve (manifold -> atmosphere), signed
    if p <= ps:
        m_disc = nozzle(a_disc, ps, rho_s, p, kappa)
        h_disc = cp * ts
    else:
        m_disc = -nozzle(a_disc, p, rho, ps, kappa)
        h_disc = h
    if p >= pa:
        m_valve = nozzle(a_valve, p, rho, pa, kappa)
        h_valve = h
    else:
        m_valve = -nozzle(a_valve, pa, rho_a, p, kappa)
        h_valve = cp * ta
    if g[G_PRESCRIBED] <= 0 and vol > 0.0:
        dy[0] = m_disc - m_valve
        if g[G_ISOTHERMAL] <= 0:
            dy[1] = m_disc * h_disc - m_valve * h_valve
    dy[2 + 2 * n] = m_disc
    dy[3 + 2 * n] = m_valve

    # valve: modal equations with a point (oil) mass at the port, held by lambda in contact
    dp0 = p - pa
    force = dp0 * a_force
    foil = 0.0
    if vp[V_STICTION] > 0 and flag == FREE:
        foil = vp[V_KSQ] * xd / (vp[V_H0] + xa) ** 3
        foil = min(max(foil, -vp[V_FCAP]), vp[V_FCAP])
    sphi2 = 0.0
    pr = 0.0
    for i in range(n):
        w, z, ph, ga = modes[i, 0], modes[i, 1], modes[i, 2], modes[i, 3]
        acc = (force * ga / vp[V_APORT] - (vp[V_PRELOAD] + foil) * ph
               - 2.0 * z * w * y[2 + n + i] - w * w * y[2 + i])
        dy[2 + i] = y[2 + n + i]
        dy[2 + n + i] = acc
        sphi2 += ph * ph
        pr += ph * acc
    lam = 0.0
    if flag == SEAT or flag == STOP:
        lam = -pr / sphi2
        pr = 0.0
        for i in range(n):
            dy[2 + n + i] += lam * modes[i, 2]
            pr += modes[i, 2] * dy[2 + n + i]
    # inverse of M = I + m_a phi phi^T (Sherman-Morrison): a = r - c phi (phi . r)
    madd = vp[V_MADD]
    if madd > 0.0:
        c = madd / (1.0 + madd * sphi2)
        for i in range(n):
            dy[2 + n + i] -= c * modes[i, 2] * pr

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


@njit(cache=True)
def event_values(flag, aux, vp, gv):
    """Event functions; an event fires when one goes from > 0 to <= 0."""
    gv[0] = 1.0
    gv[1] = 1.0
    if flag == FREE:
        gv[0] = aux[A_X]
        if vp[V_HASSTOP] > 0:
            gv[1] = vp[V_STOP] - aux[A_X]
    elif flag == SEAT:
        gv[0] = aux[A_LAM] + 1e-300
    else:
        gv[0] = -aux[A_LAM] + 1e-300


@njit(cache=True)
def apply_event(kind, t, y, flag, vp, modes, ev, nev):
    """Impact (or rest) at the seat (kind 0) or the stop (kind 1), or release; returns flag."""
    n = int(vp[V_N])
    if flag == FREE:
        at_stop = kind == 1
        target = vp[V_STOP] if at_stop else 0.0
        e = vp[V_ESTOP] if at_stop else vp[V_ESEAT]
        x = 0.0
        xd = 0.0
        sphi2 = 0.0
        for i in range(n):
            ph = modes[i, 2]
            x += ph * y[2 + i]
            xd += ph * y[2 + n + i]
            sphi2 += ph * ph
        speed = abs(xd)
        rest = speed < vp[V_VREST]
        if rest:
            e = 0.0
        for i in range(n):
            ph = modes[i, 2]
            y[2 + i] += (target - x) * ph / sphi2
            y[2 + n + i] += -(1.0 + e) * xd * ph / sphi2
        new = FREE
        if rest:
            new = STOP if at_stop else SEAT
        if nev < ev.shape[0]:
            ev[nev, 0] = t
            ev[nev, 1] = 1 + kind if not rest else 3 + kind  # 1 seat, 2 stop, 3/4 rest
            ev[nev, 2] = speed
        return new
    if nev < ev.shape[0]:
        ev[nev, 0] = t
        ev[nev, 1] = 5 if flag == SEAT else 6  # release from the seat / the stop
        ev[nev, 2] = 0.0
    return FREE


from rom._dopri import (  # noqa: E402, F401 - the shared tableau and dense output
    A21,
    A31,
    A32,
    A41,
    A42,
    A43,
    A51,
    A52,
    A53,
    A54,
    A61,
    A62,
    A63,
    A64,
    A65,
    B1,
    B3,
    B4,
    B5,
    B6,
    C2,
    C3,
    C4,
    C5,
    D1,
    D3,
    D4,
    D5,
    D6,
    D7,
    E1,
    E3,
    E4,
    E5,
    E6,
    E7,
)
from rom._dopri import dense as _dense  # noqa: E402

TABLEAU_A = np.array([
    [A21, 0.0, 0.0, 0.0, 0.0],
    [A31, A32, 0.0, 0.0, 0.0],
    [A41, A42, A43, 0.0, 0.0],
    [A51, A52, A53, A54, 0.0],
    [A61, A62, A63, A64, A65],
    [B1, 0.0, B3, B4, B5]])
TABLEAU_B6 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, B6])
TABLEAU_C = np.array([C2, C3, C4, C5, 1.0, 1.0])


@njit(cache=True)
def _step(t, h, y, k1, g, flag, disc, trace, vp, modes, ft, ks, yt, y1, aux1):
    """One DOPRI5 step: fills ks (k2..k7) and y1, one right-hand-side call site (keeps the
    compiled kernel small)."""
    ny = y.size
    for st in range(6):
        for i in range(ny):
            acc = TABLEAU_A[st, 0] * k1[i]
            for j in range(1, st + 1):
                if j < 5:
                    acc += TABLEAU_A[st, j] * ks[j - 1, i]
            acc += TABLEAU_B6[st] * ks[4, i]
            yt[i] = y[i] + h * acc
        if st == 5:
            for i in range(ny):
                y1[i] = yt[i]
        evaluate(t + TABLEAU_C[st] * h, yt, flag, g, disc, trace, vp, modes, ft, ks[st], aux1)


@njit(cache=True)
def _locate_event(j, g0j, g1j, t, h, rc, flag, g, disc, trace, vp, modes, ft, yd, yt, aux, gtmp):
    """Fraction s of the step where event j crosses zero (Illinois regula falsi)."""
    lo, hi = 0.0, 1.0
    glo, ghi = g0j, g1j
    side = 0
    for _it in range(60):
        s = (lo * ghi - hi * glo) / (ghi - glo)
        _dense(rc, s, yd)
        evaluate(t + s * h, yd, flag, g, disc, trace, vp, modes, ft, yt, aux)
        event_values(flag, aux, vp, gtmp)
        gs = gtmp[j]
        if gs > 0.0:
            lo, glo = s, gs
            if side == 1:
                ghi *= 0.5
            side = 1
        else:
            hi, ghi = s, gs
            if side == -1:
                glo *= 0.5
            side = -1
        if hi - lo < 1e-12:
            break
    return hi


@njit(cache=True)
def _store(samples, i, t, flag, aux, y):
    """Sample row i: time, contact flag, the aux vector, the state."""
    samples[i, 0] = t
    samples[i, 1] = flag
    samples[i, 2:2 + N_AUX] = aux
    samples[i, 2 + N_AUX:] = y


@njit(cache=True)
def integrate(t_end, y0, flag0, g, disc, trace, vp, modes, ft, atol, rtol, hmax, n_out):
    """Integrate from t = 0 to t_end; samples at t_end i / (n_out - 1)."""
    ny = y0.size
    y = y0.copy()
    flag = int(flag0)
    k1 = np.empty(ny)
    # zeros, not empty: the stage loop multiplies ks[4] by a zero weight before stage 5 fills
    # it, and 0 * (uninitialised NaN) is NaN (a first step that failed at random)
    ks = np.zeros((6, ny))
    yt = np.empty(ny)
    y1 = np.empty(ny)
    yd = np.empty(ny)
    rc = np.empty((5, ny))
    aux = np.zeros(N_AUX)
    aux1 = np.zeros(N_AUX)
    g0 = np.zeros(2)
    g1 = np.zeros(2)
    gtmp = np.zeros(2)
    samples = np.zeros((n_out, 2 + N_AUX + ny))
    ev = np.zeros((200000, 3))
    nev = 0
    n_steps = 0
    n_reject = 0
    next_out = 0
    t = 0.0
    evaluate(t, y, flag, g, disc, trace, vp, modes, ft, k1, aux)
    event_values(flag, aux, vp, g0)
    if flag != FREE and g0[0] <= 0.0:  # loaded off its contact from the start: release
        flag = apply_event(0, t, y, flag, vp, modes, ev, nev)
        nev += 1
        evaluate(t, y, flag, g, disc, trace, vp, modes, ft, k1, aux)
        event_values(flag, aux, vp, g0)
        for j in range(2):
            g0[j] = max(g0[j], 0.0)
    h = hmax * 0.1
    while t < t_end * (1 - 1e-14) and n_steps < 20000000:
        h = min(h, hmax, t_end - t)
        _step(t, h, y, k1, g, flag, disc, trace, vp, modes, ft, ks, yt, y1, aux1)
        err = 0.0
        for i in range(ny):
            if atol[i] <= 0:
                continue
            e = h * (E1 * k1[i] + E3 * ks[1, i] + E4 * ks[2, i] + E5 * ks[3, i] + E6 * ks[4, i]
                     + E7 * ks[5, i])
            err += (e / (atol[i] + rtol * max(abs(y[i]), abs(y1[i])))) ** 2
        err = math.sqrt(err / ny)
        if not (err <= 1.0):
            n_reject += 1
            h *= 0.1 if err != err else max(0.2, 0.9 * err ** -0.2)
            if h < 1e-14 * t_end:
                break
            continue
        n_steps += 1
        for i in range(ny):
            rc[0, i] = y[i]
            rc[1, i] = y1[i] - y[i]
            rc[2, i] = h * k1[i] - rc[1, i]
            rc[3, i] = rc[1, i] - h * ks[5, i] - rc[2, i]
            rc[4, i] = h * (D1 * k1[i] + D3 * ks[1, i] + D4 * ks[2, i] + D5 * ks[3, i]
                            + D6 * ks[4, i] + D7 * ks[5, i])
        event_values(flag, aux1, vp, g1)
        s_ev = 2.0
        i_ev = -1
        for j in range(2):
            if (g0[j] > 0.0 and g1[j] <= 0.0) or (g0[j] == 0.0 and g1[j] < 0.0):
                s = _locate_event(j, g0[j], g1[j], t, h, rc, flag, g, disc, trace, vp, modes,
                                  ft, yd, yt, aux, gtmp)
                if s < s_ev:
                    s_ev, i_ev = s, j
        t_stop = t + h if i_ev < 0 else t + s_ev * h
        while next_out < n_out:
            t_out = t_end * next_out / (n_out - 1)
            if t_out > t_stop:
                break
            _dense(rc, (t_out - t) / h, yd)
            evaluate(t_out, yd, flag, g, disc, trace, vp, modes, ft, yt, aux)
            _store(samples, next_out, t_out, flag, aux, yd)
            next_out += 1
        if i_ev < 0:
            t = t + h
            y[:] = y1
            k1[:] = ks[5]
            g0[0], g0[1] = g1[0], g1[1]
            h *= min(5.0, max(0.2, 0.9 * err ** -0.2 if err > 0 else 5.0))
        else:
            t = t_stop
            _dense(rc, s_ev, y)
            flag = apply_event(i_ev, t, y, flag, vp, modes, ev, nev)
            nev += 1
            evaluate(t, y, flag, g, disc, trace, vp, modes, ft, k1, aux)
            event_values(flag, aux, vp, g0)
            for j in range(2):
                if g0[j] <= 0.0:
                    g0[j] = 0.0  # just switched: wait for the function to become positive
            h = max(h * s_ev, 1e-9 * hmax)
    if next_out == n_out - 1 and t >= t_end * (1 - 1e-12):  # the end point, lost to rounding
        evaluate(t, y, flag, g, disc, trace, vp, modes, ft, yt, aux)
        _store(samples, next_out, t_end, flag, aux, y)
        next_out += 1
    counters = np.array([n_steps, n_reject, nev, next_out, 1.0 if next_out >= n_out else 0.0])
    return samples[:next_out], ev[:min(nev, ev.shape[0])], counters
