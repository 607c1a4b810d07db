"""Compiled (numba) kernel of the cycle: cylinder right-hand side, events, one revolution.

Everything here works on plain arrays laid out by :mod:`rom.cycle`; nothing here is public.
The valves (modal dynamics, contact, orifice flow) are :mod:`rom._dynamics`, shared with the
rig; the gas is :mod:`rom._gas`; the Dormand-Prince step is :mod:`rom._dopri`.

State vector ``y`` (see ``layout``): cylinder mass and internal energy, modal coordinates
and velocities of the suction and the discharge valve, suction and discharge plenum
(mass, internal energy, line mass flow), and quadratures (work, heat, masses, enthalpies).
The kernel's arrays travel between the step functions as one tuple ``P``
(``rom.cycle._Arrays.kernel``): ``(geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace)``.

Valve states (``flags``, :class:`rom._dynamics.ValveState`): FREE, SEAT (held on the seat),
STOP (held on the stop), PRESCRIBED (lift given as a function of crank angle), IDEAL_OPEN /
IDEAL_CLOSED (a lossless valve that holds the cylinder at the boundary pressure while open).
"""

from __future__ import annotations

import math

import numpy as np

from rom import _dopri as D
from rom._dynamics import (
    AT_SEAT,
    FREE,
    IDEAL_CLOSED,
    IDEAL_OPEN,
    LIFT_MAX,
    LIFT_MIN,
    M_PHI,
    N_VP,
    PRESCRIBED,
    SEAT,
    STOP,
    VP_N,
    contact_event,
    contact_event_values,
    film_force,
    flow_areas,
    modal_lift,
    modal_rhs,
    orifice_flux,
)
from rom._gas import gas_eval
from rom._jit import A1, A2, A3, F8, I8, kernel, kernel_inline, kernel_typed
from rom.properties import G_KAPPA

__all__ = ["FREE", "SEAT", "STOP", "PRESCRIBED", "IDEAL_OPEN", "IDEAL_CLOSED"]

# geo vector
GEO_AP, GEO_R, GEO_L, GEO_VC, GEO_OMEGA, GEO_BORE = range(6)
# cyl vector
CYL_HEAT, CYL_TWALL, CYL_GAP, CYL_PLEN = range(4)
# boundary vector: suction-side source state and discharge-side back state
B_PS, B_RHOS, B_HS, B_PD, B_RHOD, B_HD = range(6)
# plenum rows (2 x 5): has, volume, line area, line length, loss coefficient
PL_HAS, PL_V, PL_A, PL_LEN, PL_K = range(5)
# valve rows (2 x N_VP_CYCLE): the shared valve vector, then the cycle's prescribed-lift
# table length and the boundary-pressure trace (flag, length)
VP_NPRES, VP_HASTRACE, VP_NTRACE = range(N_VP, N_VP + 3)
N_VP_CYCLE = N_VP + 3
# quadratures
(Q_WORK, Q_HEAT, Q_MS_FWD, Q_MS_BACK, Q_MD_FWD, Q_MD_BACK, Q_HS, Q_HD, Q_MLEAK, Q_HLEAK,
 Q_MLINE_S, Q_MLINE_D, Q_HLINE_S, Q_HLINE_D) = range(14)
NQ = 14
# aux vector returned by evaluate()
(A_P, A_T, A_LAM_S, A_LAM_D, A_X_S, A_V_S, A_X_D, A_V_D, A_MDOT_S, A_MDOT_D, A_VDOT, A_PUP,
 A_PDN, A_F_S, A_F_D, A_V, A_QDOT) = range(17)
N_AUX = 17
# samples: column 0 time, 1..N_AUX the aux vector, then the valve states, then y
S_STATES = N_AUX + 1
N_SAMPLE = N_AUX + 2
STATE_CODE = 10          # sample column S_STATES holds suction state * 10 + discharge state
N_EVENTS = 4             # event functions: per valve, seat (or release, or switch) and stop
EVENT_LOG_ROWS = 4096
# event log rows: time, valve, EventKind, value (impact speed, or the lift of a LIFT_MAX /
# LIFT_MIN row), then the valve's modal coordinates (EV_Q, nmax columns) and modal
# velocities (nmax columns) just before the event
EV_T, EV_VALVE, EV_KIND, EV_VALUE, EV_Q = range(5)
EXTREMUM_BISECTIONS = 60
MAX_STEPS = 2000000


@kernel_inline
def layout(ns, nd):
    os_ = 2
    od = os_ + 2 * ns
    op = od + 2 * nd
    oq = op + 6
    return os_, od, op, oq, oq + NQ


@kernel_inline
def volume(theta, geo):
    r, rod = geo[GEO_R], geo[GEO_L]
    s2 = (r / rod * math.sin(theta)) ** 2
    root = math.sqrt(1.0 - s2)
    disp = r * (1.0 - math.cos(theta)) + rod * (1.0 - root)
    dvdth = geo[GEO_AP] * r * math.sin(theta) * (1.0 + (r / rod) * math.cos(theta) / root)
    return geo[GEO_VC] + geo[GEO_AP] * disp, dvdth


@kernel_inline
def periodic_table(theta, tbl, n):
    """Linear interpolation of a table uniform in crank angle over [0, 2 pi)."""
    tw = theta % (2.0 * math.pi)
    f = tw / (2.0 * math.pi) * n
    i = int(math.floor(f)) % n
    a = f - math.floor(f)
    return (1 - a) * tbl[i] + a * tbl[(i + 1) % n]


# ---------------------------------------------------------------------------------------
# right-hand side, part by part


@kernel_inline
def _traced(theta, p, rho, h, vp, trace, k, kappa):
    """A boundary state (p, rho, h) moved isentropically to a measured pressure trace."""
    if vp[k, VP_HASTRACE] <= 0:
        return p, rho, h
    p_tr = periodic_table(theta, trace[k], int(vp[k, VP_NTRACE]))
    rho = rho * (p_tr / p) ** (1.0 / kappa)
    h = h + (p_tr - p) / rho  # isentropic: dh = dp / rho
    return p_tr, rho, h


@kernel_inline
def _plenum_gas(y, b, pl, k, gp, tab):
    """(p, rho, h) of a plenum's gas from its mass and internal energy at y[b], y[b + 1]."""
    rho = y[b] / pl[k, PL_V]
    p = gas_eval(rho, y[b + 1] / y[b], gp, tab)[0]
    return p, rho, y[b + 1] / y[b] + p / rho


@kernel_inline
def _side_states(theta, y, op, gp, tab, bnd, pl, vp, trace, kappa):
    """Gas states beyond each valve: the boundary (or its trace), or the plenum."""
    up = _traced(theta, bnd[B_PS], bnd[B_RHOS], bnd[B_HS], vp, trace, 0, kappa)
    dn = _traced(theta, bnd[B_PD], bnd[B_RHOD], bnd[B_HD], vp, trace, 1, kappa)
    if pl[0, PL_HAS] > 0:
        up = _plenum_gas(y, op, pl, 0, gp, tab)
    if pl[1, PL_HAS] > 0:
        dn = _plenum_gas(y, op + 3, pl, 1, gp, tab)
    return up, dn


@kernel_inline
def _wall_heat(theta, v, rho, temp, mu, kc, cp, geo, cyl):
    """Wall heat flow into the gas (Adair, Qvale and Pearson 1972)."""
    if cyl[CYL_HEAT] <= 0:
        return 0.0
    omega = geo[GEO_OMEGA]
    area = 2.0 * geo[GEO_AP] + math.pi * geo[GEO_BORE] * (v / geo[GEO_AP])
    dh = 6.0 * v / area
    tw = theta % (2.0 * math.pi)
    wg = 2.0 * omega if tw < math.pi else omega
    re = rho * wg * dh * dh / mu
    pr_num = cp * mu / kc
    hcoef = 0.053 * kc / dh * re**0.8 * pr_num**0.6
    return hcoef * area * (cyl[CYL_TWALL] - temp)


@kernel_inline
def _piston_leak(p, rho, h, mu, geo, cyl, bnd):
    """Laminar leak past the piston to the shell at suction pressure: (mass, enthalpy) out."""
    if cyl[CYL_GAP] <= 0:
        return 0.0, 0.0
    gap = cyl[CYL_GAP]
    cond = math.pi * geo[GEO_BORE] * gap**3 / (12.0 * mu * cyl[CYL_PLEN])
    dpl = p - bnd[B_PS]
    if dpl > 0:
        mleak = rho * cond * dpl
        return mleak, mleak * h
    mleak = bnd[B_RHOS] * cond * dpl
    return mleak, mleak * bnd[B_HS]


@kernel_inline
def _valve_flow(k, st, theta, y, o, vp, modes, ft, pres, a, b, kappa):
    """Port lift and its rate, the signed mass and enthalpy flow from side a to side b, and
    the gas force of valve k (flows and force 0 for an ideal valve)."""
    if st == PRESCRIBED:
        x = periodic_table(theta, pres[k], int(vp[k, VP_NPRES]))
        xd = 0.0
    else:
        x, xd = modal_lift(y, o, int(vp[k, VP_N]), modes, k)
    if st >= IDEAL_OPEN:
        return x, xd, 0.0, 0.0, 0.0
    aef, afe = flow_areas(x, ft, vp, k)
    mf, hf = orifice_flux(aef, a[0], a[1], a[2], b[0], b[1], b[2], kappa)
    return x, xd, mf, hf, (a[0] - b[0]) * afe


@kernel_inline
def _ideal_valve_flow(mo, ho, hv, gas, v, vdot, qdot):
    """The flow through an open ideal (lossless, instantaneous) valve that holds the cylinder
    at the boundary pressure (dp/dt = 0), given the cylinder's other net mass and enthalpy
    inflow (mo, ho) and the enthalpy hv the valve carries."""
    m, rho, u, h, p, dp_drho, dp_du = gas
    num = -dp_drho * (mo / v - rho * vdot / v) - dp_du * (ho - p * vdot + qdot - u * mo) / m
    den = dp_drho / v + dp_du * (hv - u) / m
    return num / den


@kernel_inline
def _valve_dynamics(y, st, o, vp, modes, k, x, xd, force, dy):
    """Modal equations of valve k if it is dynamic; returns its contact multiplier."""
    if st == PRESCRIBED or st >= IDEAL_OPEN:
        return 0.0
    foil = film_force(st, x, xd, vp, k)
    return modal_rhs(y, o, int(vp[k, VP_N]), modes, vp, k, st, force, foil, dy)


@kernel_inline
def _plenum_rhs(y, op, oq, pl, bnd, up, dn, flows, dy):
    """Plenums: volume with a line of inertance and loss to the fixed boundary; flows are
    (suction mass, enthalpy, discharge mass, enthalpy)."""
    ms, hs, md, hd = flows
    for k in range(2):
        if pl[k, PL_HAS] <= 0:
            continue
        b = op + 3 * k
        area, length, kloss = pl[k, PL_A], pl[k, PL_LEN], pl[k, PL_K]
        mline = y[b + 2]
        if k == 0:
            dpl = bnd[B_PS] - up[0]
            rline = bnd[B_RHOS] if mline >= 0 else up[1]
            hline = bnd[B_HS] if mline >= 0 else up[2]
            dy[b] = mline - ms
            dy[b + 1] = mline * hline - hs
        else:
            dpl = dn[0] - bnd[B_PD]
            rline = dn[1] if mline >= 0 else bnd[B_RHOD]
            hline = dn[2] if mline >= 0 else bnd[B_HD]
            dy[b] = md - mline
            dy[b + 1] = hd - mline * hline
        dy[b + 2] = area / length * (dpl - kloss * mline * abs(mline) / (2.0 * rline * area * area))
        dy[oq + Q_MLINE_S + k] = mline
        dy[oq + Q_HLINE_S + k] = mline * hline


@kernel_inline
def _quadratures(oq, p, vdot, qdot, flows, mleak, hleak, dy):
    ms, hs, md, hd = flows
    dy[oq + Q_WORK] = -p * vdot
    dy[oq + Q_HEAT] = qdot
    dy[oq + Q_MS_FWD] = max(ms, 0.0)
    dy[oq + Q_MS_BACK] = max(-ms, 0.0)
    dy[oq + Q_MD_FWD] = max(md, 0.0)
    dy[oq + Q_MD_BACK] = max(-md, 0.0)
    dy[oq + Q_HS] = hs
    dy[oq + Q_HD] = hd
    dy[oq + Q_MLEAK] = mleak
    dy[oq + Q_HLEAK] = hleak


@kernel_inline
def _store_valve_motion(aux, k, x, xd, force):
    aux[A_X_S + 2 * k] = x
    aux[A_V_S + 2 * k] = xd
    aux[A_F_S + k] = force


@kernel_inline
def _store_aux(aux, p, temp, vdot, p_up, p_dn, v, qdot):
    aux[A_P] = p
    aux[A_T] = temp
    aux[A_VDOT] = vdot
    aux[A_PUP] = p_up
    aux[A_PDN] = p_dn
    aux[A_V] = v
    aux[A_QDOT] = qdot


@kernel
def evaluate(t, y, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, dy, aux):
    """Right-hand side dy/dt and auxiliary values at (t, y); the arrays are those of ``P``,
    passed one by one. Nothing is allocated: the two valves' values are scalars or go
    through aux (lift, rate, force, mass flow, multiplier)."""
    os_, od, op, oq, ny = layout(int(vp[0, VP_N]), int(vp[1, VP_N]))
    theta = geo[GEO_OMEGA] * t
    v, dvdth = volume(theta, geo)
    vdot = dvdth * geo[GEO_OMEGA]
    m, uu = y[0], y[1]
    rho = m / v
    u = uu / m
    p, temp, mu, kc, cp, dp_drho, dp_du = gas_eval(rho, u, gp, tab)
    h = u + p / rho
    kappa = gp[G_KAPPA]
    for i in range(ny):
        dy[i] = 0.0
    up, dn = _side_states(theta, y, op, gp, tab, bnd, pl, vp, trace, kappa)
    qdot = _wall_heat(theta, v, rho, temp, mu, kc, cp, geo, cyl)
    mleak, hleak = _piston_leak(p, rho, h, mu, geo, cyl, bnd)
    cyl_state = (p, rho, h)
    st_s, st_d = int(flags[0]), int(flags[1])
    # one loop over the two valves (one compiled copy of the valve code, not two): the
    # suction valve passes gas from its side state into the cylinder, the discharge valve
    # from the cylinder out; lift, rate and force go to aux at once, the flows below
    hs, hd = 0.0, 0.0
    for k in range(2):
        a, b = (up, cyl_state) if k == 0 else (cyl_state, dn)
        x, xd, mf, hf, force = _valve_flow(k, int(flags[k]), theta, y, os_ if k == 0 else od,
                                           vp, modes, ft, pres, a, b, kappa)
        _store_valve_motion(aux, k, x, xd, force)
        aux[A_MDOT_S + k] = mf
        if k == 0:
            hs = hf
        else:
            hd = hf
    ms, md = aux[A_MDOT_S], aux[A_MDOT_D]
    gas = (m, rho, u, h, p, dp_drho, dp_du)
    if st_s == IDEAL_OPEN:
        ms = _ideal_valve_flow(ms - md - mleak, hs - hd - hleak, up[2], gas, v, vdot, qdot)
        hs = ms * up[2]
    if st_d == IDEAL_OPEN:
        mv = _ideal_valve_flow(ms - md - mleak, hs - hd - hleak, h, gas, v, vdot, qdot)
        md = -mv
        hd = -mv * h
    dy[0] = ms - md - mleak
    dy[1] = hs - hd - hleak - p * vdot + qdot
    for k in range(2):
        aux[A_LAM_S + k] = _valve_dynamics(y, int(flags[k]), os_ if k == 0 else od, vp, modes,
                                           k, aux[A_X_S + 2 * k], aux[A_V_S + 2 * k],
                                           aux[A_F_S + k], dy)
    flows = (ms, hs, md, hd)
    _plenum_rhs(y, op, oq, pl, bnd, up, dn, flows, dy)
    _quadratures(oq, p, vdot, qdot, flows, mleak, hleak, dy)
    _store_aux(aux, p, temp, vdot, up[0], dn[0], v, qdot)
    aux[A_MDOT_S] = ms
    aux[A_MDOT_D] = md


# ---------------------------------------------------------------------------------------
# events


@kernel
def event_values(flags, aux, vp, g):
    """Event functions g[2 k] (seat, release or ideal switch) and g[2 k + 1] (stop) of valve
    k; an event fires when one goes from > 0 to <= 0."""
    for k in range(2):
        st = int(flags[k])
        contact_event_values(st, aux[A_X_S + 2 * k], aux[A_LAM_S + k], vp, k, g, 2 * k)
        if st == IDEAL_CLOSED:
            g[2 * k] = aux[A_P] - aux[A_PUP] if k == 0 else aux[A_PDN] - aux[A_P]
        elif st == IDEAL_OPEN:
            g[2 * k] = aux[A_VDOT] if k == 0 else -aux[A_VDOT]


@kernel_inline
def _log_modal_state(ev, row, y, o, n, nmax):
    for i in range(n):
        ev[row, EV_Q + i] = y[o + i]
        ev[row, EV_Q + nmax + i] = y[o + n + i]


@kernel_typed(I8, I8, F8, A1, A1, A2, A3, A2, I8)
def apply_event(side, k, t, y, flags, vp, modes, ev, nev):
    """Impact, rest, release or ideal-valve switch of valve k; logs contact events in ev
    as (time, valve, EventKind, speed). Returns the new event count."""
    st = int(flags[k])
    if st == IDEAL_CLOSED or st == IDEAL_OPEN:
        flags[k] = IDEAL_OPEN if st == IDEAL_CLOSED else IDEAL_CLOSED
        return nev
    if st == PRESCRIBED:
        return nev
    os_, od, _op, _oq, _ny = layout(int(vp[0, VP_N]), int(vp[1, VP_N]))
    o = os_ if k == 0 else od
    n = int(vp[k, VP_N])
    if nev < ev.shape[0]:
        _log_modal_state(ev, nev, y, o, n, modes.shape[1])
    new, kind, speed = contact_event(side, st, y, o, n, modes, vp, k)
    flags[k] = new
    if nev < ev.shape[0]:
        ev[nev, EV_T] = t
        ev[nev, EV_VALVE] = k
        ev[nev, EV_KIND] = kind
        ev[nev, EV_VALUE] = speed
    return nev + 1


@kernel_inline
def _port_rate(y, o, n, modes, k):
    xd = 0.0
    for i in range(n):
        xd += modes[k, i, M_PHI] * y[o + n + i]
    return xd


@kernel_inline
def _dense_port_rate(rc, s, o, n, modes, k):
    """The port lift rate of the dense output at the fraction s (its velocity rows only)."""
    xd = 0.0
    for i in range(n):
        xd += modes[k, i, M_PHI] * D.dense_component(rc, s, o + n + i)
    return xd


@kernel_typed(F8, F8, F8, A2, A1, A1, A2, A3, A2, I8, A1)
def log_extrema(t, h, s_end, rc, y, flags, vp, modes, ev, nev, yd):
    """Log the lift maxima and minima of each free valve inside the accepted step
    ``[t, t + s_end h]`` (a sign change of the port velocity, located by bisection on the
    dense output: no right-hand-side calls, the step is not cut). One extremum per valve and
    step at most (a step is far shorter than a reed period). Returns the new event count."""
    os_, od, _op, _oq, _ny = layout(int(vp[0, VP_N]), int(vp[1, VP_N]))
    for k in range(2):
        if int(flags[k]) != FREE:
            continue
        o = os_ if k == 0 else od
        n = int(vp[k, VP_N])
        v0 = _port_rate(y, o, n, modes, k)
        v1 = _dense_port_rate(rc, s_end, o, n, modes, k)
        if v0 > 0.0 and v1 <= 0.0:
            kind = LIFT_MAX
        elif v0 < 0.0 and v1 >= 0.0:
            kind = LIFT_MIN
        else:
            continue
        lo, hi = 0.0, s_end
        for _it in range(EXTREMUM_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if (_dense_port_rate(rc, mid, o, n, modes, k) > 0.0) == (kind == LIFT_MAX):
                lo = mid
            else:
                hi = mid
        if nev < ev.shape[0]:
            s = 0.5 * (lo + hi)
            D.dense(rc, s, yd)
            _log_modal_state(ev, nev, yd, o, n, modes.shape[1])
            x, _xd = modal_lift(yd, o, n, modes, k)
            ev[nev, EV_T] = t + s * h
            ev[nev, EV_VALVE] = k
            ev[nev, EV_KIND] = kind
            ev[nev, EV_VALUE] = x
        nev += 1
    return nev


# ---------------------------------------------------------------------------------------
# one revolution


@kernel_inline
def _try_step(t, h, y, flags, P, ks, yt, y1, aux1):
    """The six new stages of a Dormand-Prince step into ks[1..6]; the 5th-order solution
    into y1 (its right-hand side is k7)."""
    geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace = P
    for st in range(6):
        D.stage_state(st, h, y, ks, yt, True)
        evaluate(t + D.TABLEAU_C[st] * h, yt, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft,
                 pres, trace, ks[st + 1], aux1)
    for i in range(y.size):
        y1[i] = yt[i]


@kernel_inline
def _locate(j, g_lo, g_hi, t, h, rc, flags, P, yd, yt, aux, gtmp, br):
    """Fraction of the step where event function j crosses zero, and the RHS calls."""
    geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace = P
    D.illinois_start(g_lo, g_hi, br)
    n_rhs = 0
    for _it in range(D.ILLINOIS_ITERATIONS):
        s = D.illinois_point(br)
        D.dense(rc, s, yd)
        evaluate(t + s * h, yd, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace,
                 yt, aux)
        n_rhs += 1
        event_values(flags, aux, vp, gtmp)
        if D.illinois_update(br, s, gtmp[j]):
            break
    return br[1], n_rhs


@kernel_inline
def _first_event(t, h, rc, flags, P, g0, g1, yd, yt, aux, gtmp, br):
    """The earliest event of the accepted step: (fraction, index or -1, RHS calls)."""
    s_ev = 2.0
    i_ev = -1
    n_rhs = 0
    for j in range(N_EVENTS):
        if D.crossed(g0[j], g1[j]):
            s, n = _locate(j, g0[j], g1[j], t, h, rc, flags, P, yd, yt, aux, gtmp, br)
            n_rhs += n
            if s < s_ev:
                s_ev = s
                i_ev = j
    return s_ev, i_ev, n_rhs


@kernel_inline
def _record_samples(samples, next_out, t0, period, t, h, t_stop, rc, flags, rec_t, rec_c,
                    which, nrec):
    """The sample times on the uniform crank-angle grid up to t_stop, and the step that holds
    them (its start, size, valve flags and dense-output coefficients, one record per step
    with samples: at most one per sample), for :func:`fill_samples`. Returns the next sample
    index and the record count."""
    n_out = samples.shape[0]
    first = True
    while next_out < n_out:
        t_out = t0 + period * next_out / n_out
        if t_out > t_stop:
            break
        if first:
            rec_t[nrec, 0], rec_t[nrec, 1] = t, h
            rec_t[nrec, 2], rec_t[nrec, 3] = flags[0], flags[1]
            for r in range(rc.shape[0]):
                for i in range(rc.shape[1]):
                    rec_c[nrec, r, i] = rc[r, i]
            nrec += 1
            first = False
        samples[next_out, 0] = t_out
        which[next_out] = nrec - 1
        next_out += 1
    return next_out, nrec


@kernel
def fill_samples(samples, j0, j1, rec_t, rec_c, which, P, fl, yd, yt, aux):
    """Samples ``j0 .. j1 - 1`` of a revolution from its step records
    (:func:`_record_samples`): the dense output at the sample time and the right-hand side's
    auxiliary values there, with the flags the valves had during that step. The same floats
    the step loop would have written at once (the same coefficients, fraction and arrays);
    filled afterwards, a revolution that is not the last one needs only its first sample."""
    geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace = P
    for j in range(j0, j1):
        r = int(which[j])
        t, h = rec_t[r, 0], rec_t[r, 1]
        fl[0], fl[1] = rec_t[r, 2], rec_t[r, 3]
        t_out = samples[j, 0]
        D.dense(rec_c[r], (t_out - t) / h, yd)
        evaluate(t_out, yd, fl, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, yt,
                 aux)
        for c in range(N_AUX):
            samples[j, 1 + c] = aux[c]
        samples[j, S_STATES] = fl[0] * STATE_CODE + fl[1]
        for i in range(yd.size):
            samples[j, N_SAMPLE + i] = yd[i]


@kernel_inline
def _release_pulled(t, y, flags, P, ev, nev, k1, aux, g0):
    """A valve held on its seat or stop but already pulled off it (multiplier <= 0) is
    released before the first step (the rig's rule, docs/interfaces.md "Contact")."""
    for k in range(2):
        st = int(flags[k])
        if (st == SEAT or st == STOP) and g0[2 * k + AT_SEAT] <= 0.0:
            nev = _switch(AT_SEAT, k, t, y, flags, P, ev, nev, k1, aux, g0)
    return nev


@kernel_inline
def _restart(t, y, flags, P, k1, aux, g0):
    """Right-hand side and event functions at the start or after an event."""
    geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace = P
    evaluate(t, y, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k1, aux)
    event_values(flags, aux, vp, g0)


@kernel_inline
def _switch(side, k, t, y, flags, P, ev, nev, k1, aux, g0):
    """Apply an event of valve k at (t, y) and restart; returns the new event count."""
    nev = apply_event(side, k, t, y, flags, P[6], P[7], ev, nev)
    _restart(t, y, flags, P, k1, aux, g0)
    D.wait_after_switch(g0)
    return nev


class RevolutionWork:
    """The arrays of one revolution (work arrays, samples, event log, step records), kept
    across the revolutions of one solve so that each revolution allocates nothing."""

    def __init__(self, ny: int, n_out: int, nmax: int):
        self.ny, self.n_out = ny, n_out
        self.W = D.workspace(ny) + (np.zeros(N_AUX), np.zeros(N_AUX), np.zeros(N_EVENTS),
                                    np.zeros(N_EVENTS), np.zeros(N_EVENTS), np.zeros(5))
        self.samples = np.zeros((n_out, N_SAMPLE + ny))
        self.ev = np.zeros((EVENT_LOG_ROWS, EV_Q + 2 * nmax))
        self.counters = np.zeros(6)
        self.rec_t = np.zeros((n_out, 4))
        self.rec_c = np.zeros((n_out, 5, ny))
        self.which = np.zeros(n_out)
        self.flags = np.zeros(2)
        self._logged = 0

    def fits(self, ny: int, n_out: int, nmax: int) -> bool:
        return (self.ny, self.n_out, self.ev.shape[1]) == (ny, n_out, EV_Q + 2 * nmax)

    def reset(self) -> None:
        """Back to the state of fresh arrays where the step loop reads before it writes
        (the stage rows: zeros, see rom._dopri.workspace) and in the rows of the event log
        the last revolution wrote (a valve with fewer modes leaves columns unwritten)."""
        for a in self.W:
            a.fill(0.0)
        self.ev[:self._logged] = 0.0
        self.counters.fill(0.0)

    def fill(self, P, j0: int, j1: int) -> None:
        """Samples ``j0 .. j1 - 1`` of the last revolution (:func:`fill_samples`); ``P``:
        the arrays that revolution was integrated with."""
        _ks, yt, _y1, yd, _rc, aux = self.W[:6]
        fill_samples(self.samples, j0, j1, self.rec_t, self.rec_c, self.which, P, self.flags,
                     yd, yt, aux)


def integrate_revolution(t0, y0, flags, P, atol, rtol, hmax, n_out, *, work=None,
                         fill=True):
    """Integrate one revolution from t0; returns y, flags, samples, event log and counters
    (steps, RHS calls, rejected steps, events, samples, 1 if the revolution completed).

    The arrays are allocated here, in Python (or reused from ``work``, a
    :class:`RevolutionWork`); the compiled step loop (:func:`_revolution`) allocates nothing.
    ``flags`` is changed in place (and returned). ``fill=False``: only the first sample and
    the sample times are written; ``work.fill(P, 1, n_out)`` writes the others later, the
    same floats. The samples and the event log are ``work``'s arrays (views), valid until
    its next revolution."""
    ny = y0.size
    nmax = P[7].shape[1]
    if work is None or not work.fits(ny, n_out, nmax):
        work = RevolutionWork(ny, n_out, nmax)
    else:
        work.reset()
    y = np.array(y0, dtype=np.float64)
    counters = work.counters
    _revolution(float(t0), y, flags, P, work.W, atol, float(rtol), float(hmax),
                work.samples, work.ev, counters, work.rec_t, work.rec_c, work.which)
    work._logged = min(int(counters[3]), work.ev.shape[0])
    done = int(counters[4])
    work.fill(P, 0, done if fill else min(done, 1))
    return y, flags, work.samples, work.ev[:work._logged], counters


@kernel
def _revolution(t0, y, flags, P, W, atol, rtol, hmax, samples, ev, counters, rec_t, rec_c,
                which):
    """The step loop of one revolution on the work arrays W (see integrate_revolution); the
    samples are recorded (times and steps), :func:`fill_samples` evaluates them."""
    ks, yt, y1, yd, rc, aux, aux1, g0, g1, gtmp, br = W
    period = 2.0 * math.pi / P[0][GEO_OMEGA]
    t_end = t0 + period
    nev, n_rhs, n_steps, n_reject, next_out, nrec = 0, 1, 0, 0, 0, 0
    t = t0
    _restart(t, y, flags, P, ks[0], aux, g0)
    nev = _release_pulled(t, y, flags, P, ev, nev, ks[0], aux, g0)
    h = hmax * 0.1
    while t < t_end - 1e-15 * period and n_steps <= MAX_STEPS:
        h = min(h, hmax, t_end - t)
        _try_step(t, h, y, flags, P, ks, yt, y1, aux1)
        n_rhs += 6
        err = D.error_norm(h, y, y1, ks, atol, rtol)
        if not (err <= 1.0):
            n_reject += 1
            h = D.rejected_step(h, err)
            if h < 1e-14 * period:
                break
            continue
        n_steps += 1
        D.dense_coefficients(rc, h, y, y1, ks)
        event_values(flags, aux1, P[6], g1)
        s_ev, i_ev, n_loc = _first_event(t, h, rc, flags, P, g0, g1, yd, yt, aux, gtmp, br)
        n_rhs += n_loc
        t_stop = t + h if i_ev < 0 else t + s_ev * h
        nev = log_extrema(t, h, 1.0 if i_ev < 0 else s_ev, rc, y, flags, P[6], P[7], ev, nev,
                          yd)
        next_out, nrec = _record_samples(samples, next_out, t0, period, t, h, t_stop, rc,
                                         flags, rec_t, rec_c, which, nrec)
        if i_ev < 0:
            t, h = D.accept(t, h, err, y, y1, ks, g0, g1)
            continue
        t = t_stop
        D.dense(rc, s_ev, y)
        nev = _switch(i_ev % 2, i_ev // 2, t, y, flags, P, ev, nev, ks[0], aux, g0)
        n_rhs += 1
        h = max(h * s_ev, 1e-9 * period)
    counters[0], counters[1], counters[2], counters[3] = n_steps, n_rhs, n_reject, nev
    counters[4] = next_out
    counters[5] = 1.0 if t >= t_end - 1e-12 * period else 0.0
