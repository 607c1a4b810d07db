"""Compiled (numba) kernels of the cycle: right-hand side, events, Dormand-Prince integrator.

Everything here works on plain arrays laid out by :mod:`rom.cycle`; nothing here is public.
State vector ``y`` (see ``layout``): cylinder mass and internal energy, modal coordinates
and velocities of the suction and the discharge valve, suction and discharge plenum
(mass, internal energy, line mass flow), and quadratures (work, heat, masses, enthalpies).

Valve states (``flags``): FREE, SEAT (held on the seat), STOP (held on the stop),
PRESCRIBED (lift given as a function of crank angle), IDEAL_OPEN / IDEAL_CLOSED (a lossless
valve that holds the cylinder at the boundary pressure while open).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rom._dopri import (  # noqa: F401 - the tableau is used inside the kernels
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
    dense,
)

FREE, SEAT, STOP, PRESCRIBED, IDEAL_OPEN, IDEAL_CLOSED = 0, 1, 2, 3, 4, 5

# geo vector
GEO_AP, GEO_R, GEO_L, GEO_VC, GEO_OMEGA, GEO_BORE = range(6)
# cyl vector
CYL_HEAT, CYL_TWALL, CYL_GAP, CYL_PLEN = range(4)
# boundary vector: suction-side source state and discharge-side back state
B_PS, B_RHOS, B_HS, B_PD, B_RHOD, B_HD = range(6)
# plenum rows (2 x 5): has, volume, line area, line length, loss coefficient
PL_HAS, PL_V, PL_A, PL_LEN, PL_K = range(5)
# valve rows (2 x N_VP)
(VP_N, VP_HASSTOP, VP_STOP, VP_ESEAT, VP_ESTOP, VP_PRELOAD, VP_APORT, VP_ALEAK, VP_VREST,
 VP_NK, VP_STICTION, VP_KSQ, VP_H0, VP_FCAP, VP_NPRES, VP_HASTRACE, VP_NTRACE) = range(17)
N_VP = 17
# quadratures
(Q_WORK, Q_HEAT, Q_MS_FWD, Q_MS_BACK, Q_MD_FWD, Q_MD_BACK, Q_HS, Q_HD, Q_MLEAK, Q_HLEAK,
 Q_MLINE_S, Q_MLINE_D, Q_HLINE_S, Q_HLINE_D) = range(14)
NQ = 14
# aux vector returned by evaluate()
(A_P, A_T, A_LAM_S, A_LAM_D, A_X_S, A_V_S, A_X_D, A_V_D, A_MDOT_S, A_MDOT_D, A_VDOT, A_PUP,
 A_PDN, A_F_S, A_F_D, A_V, A_QDOT) = range(17)
N_AUX = 17
# samples: column 0 time, 1..N_AUX the aux vector, then the valve states, then y
N_SAMPLE = N_AUX + 2


@njit(cache=True)
def layout(ns, nd):
    os_ = 2
    od = os_ + 2 * ns
    op = od + 2 * nd
    oq = op + 6
    return os_, od, op, oq, oq + NQ


@njit(cache=True)
def volume(theta, geo):
    r, rod = geo[GEO_R], geo[GEO_L]
    s2 = (r / rod * math.sin(theta)) ** 2
    root = math.sqrt(1.0 - s2)
    disp = r * (1.0 - math.cos(theta)) + rod * (1.0 - root)
    dvdth = geo[GEO_AP] * r * math.sin(theta) * (1.0 + (r / rod) * math.cos(theta) / root)
    return geo[GEO_VC] + geo[GEO_AP] * disp, dvdth


@njit(cache=True)
def gas_eval(rho, u, gp, tab):
    """(p, T, mu, k, cp, dp/drho|u, dp/du|rho) of the cylinder gas."""
    kind = int(gp[0])
    if kind == 1:  # ideal
        r, cv = gp[7], gp[8]
        t = u / cv
        p = rho * r * t
        return p, t, gp[13], gp[14], gp[15], r * t, rho * r / cv
    if kind == 2:  # polytropic through the inlet state
        n = gp[9]
        p = gp[10] * (rho / gp[11]) ** n
        return p, p / (rho * gp[7]), gp[13], gp[14], gp[15], n * p / rho, 0.0
    lnr = math.log(rho)
    fi = (lnr - gp[1]) / gp[2]
    fj = (u - gp[4]) / gp[5]
    ni, nj = int(gp[3]), int(gp[6])
    i = min(max(int(math.floor(fi)), 0), ni - 2)
    j = min(max(int(math.floor(fj)), 0), nj - 2)
    a = fi - i
    b = fj - j
    out = np.empty(5)
    dpa = 0.0
    dpb = 0.0
    for k in range(5):
        f00, f10 = tab[k, i, j], tab[k, i + 1, j]
        f01, f11 = tab[k, i, j + 1], tab[k, i + 1, j + 1]
        out[k] = (1 - a) * (1 - b) * f00 + a * (1 - b) * f10 + (1 - a) * b * f01 + a * b * f11
        if k == 0:
            dpa = (1 - b) * (f10 - f00) + b * (f11 - f01)
            dpb = (1 - a) * (f01 - f00) + a * (f11 - f10)
    pv = out[0]
    dpv_dlnr = dpa / gp[2]
    dpv_du = dpb / gp[5]
    return rho * pv, out[1], out[2], out[3], out[4], pv + dpv_dlnr, rho * dpv_du


@njit(cache=True)
def state_ph(p, h, rho, u, gp, tab):
    """(rho, u) with pressure p and enthalpy h, by Newton from the guess (rho, u)."""
    for _it in range(50):
        pp, _t, _a, _b, _c, p_r, p_u = gas_eval(rho, u, gp, tab)
        hh = u + pp / rho
        f1 = pp - p
        f2 = hh - h
        if abs(f1) < 1e-10 * p and abs(f2) < 1e-10 * abs(h) + 1e-6:
            break
        h_r = p_r / rho - pp / rho**2
        h_u = 1.0 + p_u / rho
        det = p_r * h_u - p_u * h_r
        if det == 0.0:
            break
        drho = (f1 * h_u - p_u * f2) / det
        du = (p_r * f2 - h_r * f1) / det
        rho_new = rho - drho
        if rho_new <= 0.1 * rho:
            rho_new = 0.1 * rho
        rho = rho_new
        u = u - du
    return rho, u


@njit(cache=True)
def nozzle(area, p0, rho0, p1, kappa):
    """Isentropic compressible orifice mass flow from stagnation (p0, rho0) to p1 (>= 0)."""
    if area <= 0.0 or p0 <= p1:
        return 0.0
    # ln(p1/p0) from the pressure difference (no rounding of 1 - p1/p0 at low Mach number),
    # clamped at the critical ratio; pr^(2/k) - pr^((k+1)/k) = pr^((k+1)/k) expm1(((1-k)/k)
    # ln pr) has no cancellation (the former series 2e(1 - e/(2k)) had a wrong second term,
    # 2e(1 - 3e/(2k)), and the closed form lost ~1e-8 to cancellation just above it)
    ln_pr = math.log1p(-(p0 - p1) / p0)
    ln_prc = kappa / (kappa - 1.0) * math.log(2.0 / (kappa + 1.0))
    if ln_pr < ln_prc:
        ln_pr = ln_prc
    diff = math.exp((kappa + 1.0) / kappa * ln_pr) * math.expm1((1.0 - kappa) / kappa * ln_pr)
    psi2 = 2.0 * kappa / (kappa - 1.0) * diff
    return area * math.sqrt(p0 * rho0 * psi2)


@njit(cache=True)
def hermite(x, ft, nk, col):
    """Monotone cubic (PCHIP) table value at x; clamped to the table range."""
    if x <= ft[0, 0]:
        return ft[0, col]
    if x >= ft[nk - 1, 0]:
        return ft[nk - 1, col]
    lo, hi = 0, nk - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ft[mid, 0] <= x:
            lo = mid
        else:
            hi = mid
    h = ft[hi, 0] - ft[lo, 0]
    s = (x - ft[lo, 0]) / h
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1)
    return (h00 * ft[lo, col] + h10 * h * ft[lo, col + 1] + h01 * ft[hi, col]
            + h11 * h * ft[hi, col + 1])


@njit(cache=True)
def periodic_table(theta, tbl, n):
    """Linear interpolation of a table uniform in crank angle over [0, 2 pi)."""
    tw = theta % (2.0 * math.pi)
    f = tw / (2.0 * math.pi) * n
    i = int(math.floor(f)) % n
    a = f - math.floor(f)
    return (1 - a) * tbl[i] + a * tbl[(i + 1) % n]


@njit(cache=True)
def evaluate(t, y, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, dy, aux):
    """Right-hand side dy/dt and auxiliary values at (t, y)."""
    ns, nd = int(vp[0, VP_N]), int(vp[1, VP_N])
    os_, od, op, oq, ny = layout(ns, nd)
    omega = geo[GEO_OMEGA]
    theta = omega * t
    v, dvdth = volume(theta, geo)
    vdot = dvdth * omega
    m, uu = y[0], y[1]
    rho = m / v
    u = uu / m
    p, temp, mu, kc, cp, dp_drho, dp_du = gas_eval(rho, u, gp, tab)
    h = u + p / rho
    kappa = gp[12]
    for i in range(ny):
        dy[i] = 0.0

    # boundary or plenum states beyond each valve
    ps_src, rhos_src, hs_src = bnd[B_PS], bnd[B_RHOS], bnd[B_HS]
    if vp[0, VP_HASTRACE] > 0:
        ps_tr = periodic_table(theta, trace[0], int(vp[0, VP_NTRACE]))
        rhos_src = rhos_src * (ps_tr / ps_src) ** (1.0 / kappa)
        hs_src = hs_src + (ps_tr - ps_src) / rhos_src  # isentropic: dh = dp / rho
        ps_src = ps_tr
    pd_bnd, rhod_back, hd_back = bnd[B_PD], bnd[B_RHOD], bnd[B_HD]
    if vp[1, VP_HASTRACE] > 0:
        pd_tr = periodic_table(theta, trace[1], int(vp[1, VP_NTRACE]))
        rhod_back = rhod_back * (pd_tr / pd_bnd) ** (1.0 / kappa)
        hd_back = hd_back + (pd_tr - pd_bnd) / rhod_back
        pd_bnd = pd_tr
    p_up, rho_up, h_up = ps_src, rhos_src, hs_src
    p_dn, rho_dn, h_dn = pd_bnd, rhod_back, hd_back
    if pl[0, PL_HAS] > 0:
        rho_up = y[op] / pl[0, PL_V]
        p_up, _t, _a, _b, _c, _d, _e = gas_eval(rho_up, y[op + 1] / y[op], gp, tab)
        h_up = y[op + 1] / y[op] + p_up / rho_up
    if pl[1, PL_HAS] > 0:
        rho_dn = y[op + 3] / pl[1, PL_V]
        p_dn, _t, _a, _b, _c, _d, _e = gas_eval(rho_dn, y[op + 4] / y[op + 3], gp, tab)
        h_dn = y[op + 4] / y[op + 3] + p_dn / rho_dn

    # wall heat transfer (Adair, Qvale and Pearson 1972) and piston leakage
    qdot = 0.0
    if cyl[CYL_HEAT] > 0:
        bore = geo[GEO_BORE]
        area = 2.0 * geo[GEO_AP] + math.pi * bore * (v / geo[GEO_AP])
        dh = 6.0 * v / area
        tw = theta % (2.0 * math.pi)
        wg = 2.0 * omega if tw < math.pi else omega
        re = rho * wg * dh * dh / mu
        pr_num = cp * mu / kc
        hcoef = 0.053 * kc / dh * re**0.8 * pr_num**0.6
        qdot = hcoef * area * (cyl[CYL_TWALL] - temp)
    mleak = 0.0  # out of the cylinder, to the shell at suction pressure
    hleak = 0.0
    if cyl[CYL_GAP] > 0:
        gap = cyl[CYL_GAP]
        cond = math.pi * geo[GEO_BORE] * gap**3 / (12.0 * mu * cyl[CYL_PLEN])
        dpl = p - bnd[B_PS]
        if dpl > 0:
            mleak = rho * cond * dpl
            hleak = mleak * h
        else:
            mleak = bnd[B_RHOS] * cond * dpl
            hleak = mleak * bnd[B_HS]

    # valves: lift, flows, forces
    mflow = np.zeros(2)   # into the cylinder (suction) / out of it (discharge), signed
    hflow = np.zeros(2)   # enthalpy flux with the same sign convention
    force = np.zeros(2)
    xs = np.zeros(2)
    vs = np.zeros(2)
    for k in range(2):
        n = int(vp[k, VP_N])
        o = os_ if k == 0 else od
        x = 0.0
        xd = 0.0
        if int(flags[k]) == PRESCRIBED:
            x = periodic_table(theta, pres[k], int(vp[k, VP_NPRES]))
        else:
            for i in range(n):
                x += modes[k, i, 2] * y[o + i]
                xd += modes[k, i, 2] * y[o + n + i]
        xs[k] = x
        vs[k] = xd
        if k == 0:
            pu, ru, hu, pdn, rdn, hdn = p_up, rho_up, h_up, p, rho, h
        else:
            pu, ru, hu, pdn, rdn, hdn = p, rho, h, p_dn, rho_dn, h_dn
        dp0 = pu - pdn
        if int(flags[k]) >= IDEAL_OPEN:
            continue
        nk = int(vp[k, VP_NK])
        aef = hermite(max(x, 0.0), ft[k], nk, 1) + vp[k, VP_ALEAK]
        afe = hermite(max(x, 0.0), ft[k], nk, 3)
        if dp0 >= 0:
            mf = nozzle(aef, pu, ru, pdn, kappa)
            hf = mf * hu
        else:
            mf = -nozzle(aef, pdn, rdn, pu, kappa)
            hf = mf * hdn
        mflow[k] = mf
        hflow[k] = hf
        force[k] = dp0 * afe

    # ideal (lossless, instantaneous) valves hold the cylinder at the boundary pressure
    for k in range(2):
        if int(flags[k]) == IDEAL_OPEN:
            mo = mflow[0] - mflow[1] - mleak
            ho = hflow[0] - hflow[1] - hleak
            hv = h_up if k == 0 else h
            num = -dp_drho * (mo / v - rho * vdot / v) - dp_du * (ho - p * vdot + qdot - u * mo) / m
            den = dp_drho / v + dp_du * (hv - u) / m
            mv = num / den
            if k == 0:
                mflow[0] = mv
                hflow[0] = mv * hv
            else:
                mflow[1] = -mv
                hflow[1] = -mv * hv

    mnet = mflow[0] - mflow[1] - mleak
    dy[0] = mnet
    dy[1] = hflow[0] - hflow[1] - hleak - p * vdot + qdot

    # valve dynamics (modal), contact holds via the multiplier lambda
    for k in range(2):
        n = int(vp[k, VP_N])
        o = os_ if k == 0 else od
        st = int(flags[k])
        lam = 0.0
        if st == PRESCRIBED or st >= IDEAL_OPEN:
            aux[A_LAM_S + k] = 0.0
            continue
        foil = 0.0
        if vp[k, VP_STICTION] > 0 and st == FREE:
            gapf = vp[k, VP_H0] + max(xs[k], 0.0)
            foil = vp[k, VP_KSQ] * vs[k] / gapf**3
            cap = vp[k, VP_FCAP]
            foil = min(max(foil, -cap), cap)
        aport = vp[k, VP_APORT]
        num = 0.0
        den = 0.0
        for i in range(n):
            w, z, ph, ga = modes[k, i, 0], modes[k, i, 1], modes[k, i, 2], modes[k, i, 3]
            f0 = force[k] * ga / aport - (vp[k, VP_PRELOAD] + foil) * ph
            acc = f0 - 2.0 * z * w * y[o + n + i] - w * w * y[o + i]
            dy[o + i] = y[o + n + i]
            dy[o + n + i] = acc
            num += ph * acc
            den += ph * ph
        if st == SEAT or st == STOP:
            lam = -num / den
            for i in range(n):
                dy[o + n + i] += lam * modes[k, i, 2]
        aux[A_LAM_S + k] = lam

    # plenums: volume with a line of inertance and loss to the fixed boundary
    for k in range(2):
        if pl[k, PL_HAS] <= 0:
            continue
        b = op + 3 * k
        area, length, kloss = pl[k, PL_A], pl[k, PL_LEN], pl[k, PL_K]
        mline = y[b + 2]
        if k == 0:
            dpl = bnd[B_PS] - p_up
            rline = bnd[B_RHOS] if mline >= 0 else rho_up
            hline = bnd[B_HS] if mline >= 0 else h_up
            dy[b] = mline - mflow[0]
            dy[b + 1] = mline * hline - hflow[0]
        else:
            dpl = p_dn - bnd[B_PD]
            rline = rho_dn if mline >= 0 else bnd[B_RHOD]
            hline = h_dn if mline >= 0 else bnd[B_HD]
            dy[b] = mflow[1] - mline
            dy[b + 1] = hflow[1] - mline * hline
        dy[b + 2] = area / length * (dpl - kloss * mline * abs(mline) / (2.0 * rline * area * area))
        dy[oq + Q_MLINE_S + k] = mline
        dy[oq + Q_HLINE_S + k] = mline * hline

    dy[oq + Q_WORK] = -p * vdot
    dy[oq + Q_HEAT] = qdot
    dy[oq + Q_MS_FWD] = max(mflow[0], 0.0)
    dy[oq + Q_MS_BACK] = max(-mflow[0], 0.0)
    dy[oq + Q_MD_FWD] = max(mflow[1], 0.0)
    dy[oq + Q_MD_BACK] = max(-mflow[1], 0.0)
    dy[oq + Q_HS] = hflow[0]
    dy[oq + Q_HD] = hflow[1]
    dy[oq + Q_MLEAK] = mleak
    dy[oq + Q_HLEAK] = hleak

    aux[A_P] = p
    aux[A_T] = temp
    aux[A_X_S] = xs[0]
    aux[A_V_S] = vs[0]
    aux[A_X_D] = xs[1]
    aux[A_V_D] = vs[1]
    aux[A_MDOT_S] = mflow[0]
    aux[A_MDOT_D] = mflow[1]
    aux[A_VDOT] = vdot
    aux[A_PUP] = p_up
    aux[A_PDN] = p_dn
    aux[A_F_S] = force[0]
    aux[A_F_D] = force[1]
    aux[A_V] = v
    aux[A_QDOT] = qdot


@njit(cache=True)
def event_values(flags, aux, vp, g):
    """Event functions; an event fires when g goes from > 0 to <= 0."""
    for k in range(2):
        st = int(flags[k])
        x = aux[A_X_S + 2 * k]
        g[2 * k] = 1.0
        g[2 * k + 1] = 1.0
        if st == FREE:
            g[2 * k] = x
            if vp[k, VP_HASSTOP] > 0:
                g[2 * k + 1] = vp[k, VP_STOP] - x
        elif st == SEAT:
            g[2 * k] = aux[A_LAM_S + k] + 1e-300
        elif st == STOP:
            g[2 * k] = -aux[A_LAM_S + k] + 1e-300
        elif st == IDEAL_CLOSED:
            g[2 * k] = aux[A_P] - aux[A_PUP] if k == 0 else aux[A_PDN] - aux[A_P]
        elif st == IDEAL_OPEN:
            g[2 * k] = aux[A_VDOT] if k == 0 else -aux[A_VDOT]


@njit(cache=True)
def apply_event(kind, k, t, y, flags, vp, modes, ev, nev, aux):
    """Impact, rest, release or ideal-valve switch of valve k; logs impacts in ev."""
    ns, nd = int(vp[0, VP_N]), int(vp[1, VP_N])
    os_, od, op, oq, ny = layout(ns, nd)
    o = os_ if k == 0 else od
    n = int(vp[k, VP_N])
    st = int(flags[k])
    if st == FREE:
        at_stop = kind == 1
        target = vp[k, VP_STOP] if at_stop else 0.0
        e = vp[k, VP_ESTOP] if at_stop else vp[k, VP_ESEAT]
        x = 0.0
        xd = 0.0
        sphi2 = 0.0
        for i in range(n):
            ph = modes[k, i, 2]
            x += ph * y[o + i]
            xd += ph * y[o + n + i]
            sphi2 += ph * ph
        speed = abs(xd)
        rest = speed < vp[k, VP_VREST]
        if rest:
            e = 0.0
        for i in range(n):
            ph = modes[k, i, 2]
            y[o + i] += (target - x) * ph / sphi2
            y[o + n + i] += -(1.0 + e) * xd * ph / sphi2
        if rest:
            flags[k] = STOP if at_stop else SEAT
        if nev < ev.shape[0]:
            ev[nev, 0] = t
            ev[nev, 1] = k
            # 1 seat, 2 stop, 3 rest on the seat, 4 rest on the stop
            ev[nev, 2] = 1 + kind if not rest else 3 + kind
            ev[nev, 3] = speed
        return nev + 1
    if st == SEAT or st == STOP:
        flags[k] = FREE
        if nev < ev.shape[0]:
            ev[nev, 0] = t
            ev[nev, 1] = k
            ev[nev, 2] = 5 if st == SEAT else 6  # 5 release seat, 6 release stop
            ev[nev, 3] = 0.0
        return nev + 1
    if st == IDEAL_CLOSED:
        flags[k] = IDEAL_OPEN
    elif st == IDEAL_OPEN:
        flags[k] = IDEAL_CLOSED
    return nev


@njit(cache=True)
def integrate_revolution(t0, y0, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace,
                         atol, rtol, hmax, n_out):
    """Integrate one revolution from t0; returns y, flags, samples, event log and counters."""
    ny = y0.size
    period = 2.0 * math.pi / geo[GEO_OMEGA]
    t_end = t0 + period
    y = y0.copy()
    k1 = np.empty(ny)
    k2 = np.empty(ny)
    k3 = np.empty(ny)
    k4 = np.empty(ny)
    k5 = np.empty(ny)
    k6 = np.empty(ny)
    k7 = np.empty(ny)
    yt = np.empty(ny)
    y1 = np.empty(ny)
    rc = np.empty((5, ny))
    yd = np.empty(ny)
    aux = np.zeros(N_AUX)
    aux1 = np.zeros(N_AUX)
    g0 = np.zeros(4)
    g1 = np.zeros(4)
    gtmp = np.zeros(4)
    samples = np.zeros((n_out, N_SAMPLE + ny))
    ev = np.zeros((4096, 4))
    nev = 0
    n_rhs = 0
    n_steps = 0
    n_reject = 0
    next_out = 0
    t = t0
    evaluate(t, y, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k1, aux)
    n_rhs += 1
    event_values(flags, aux, vp, g0)
    h = hmax * 0.1
    while t < t_end - 1e-15 * period:
        if n_steps > 2000000:
            break
        h = min(h, hmax, t_end - t)
        # stages
        for i in range(ny):
            yt[i] = y[i] + h * A21 * k1[i]
        evaluate(t + C2 * h, yt, flags,
                 geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k2, aux1)
        for i in range(ny):
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
        evaluate(t + C3 * h, yt, flags,
                 geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k3, aux1)
        for i in range(ny):
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        evaluate(t + C4 * h, yt, flags,
                 geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k4, aux1)
        for i in range(ny):
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        evaluate(t + C5 * h, yt, flags,
                 geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k5, aux1)
        for i in range(ny):
            yt[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
        evaluate(t + h, yt, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k6, aux1)
        for i in range(ny):
            y1[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        evaluate(t + h, y1, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k7, aux1)
        n_rhs += 6
        err = 0.0
        for i in range(ny):
            if atol[i] <= 0:
                continue
            e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
            sc = atol[i] + rtol * max(abs(y[i]), abs(y1[i]))
            err += (e / sc) ** 2
        err = math.sqrt(err / ny)
        if not (err <= 1.0):
            n_reject += 1
            if err != err:
                h *= 0.1
            else:
                h *= max(0.2, 0.9 * err ** -0.2)
            if h < 1e-14 * period:
                break
            continue
        n_steps += 1
        for i in range(ny):
            rc[0, i] = y[i]
            rc[1, i] = y1[i] - y[i]
            rc[2, i] = h * k1[i] - rc[1, i]
            rc[3, i] = rc[1, i] - h * k7[i] - rc[2, i]
            rc[4, i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i]
                        + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])
        # events on the accepted step
        event_values(flags, aux1, vp, g1)
        s_ev = 2.0
        i_ev = -1
        for j in range(4):
            if (g0[j] > 0.0 and g1[j] <= 0.0) or (g0[j] == 0.0 and g1[j] < 0.0):
                lo, hi = 0.0, 1.0
                glo, ghi = g0[j], g1[j]
                side = 0
                s = 1.0
                for _it in range(60):
                    s = (lo * ghi - hi * glo) / (ghi - glo)
                    dense(rc, s, yd)
                    evaluate(t + s * h, yd, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres,
                             trace, yt, aux)
                    n_rhs += 1
                    event_values(flags, aux, vp, gtmp)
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
                s = hi
                if s < s_ev:
                    s_ev = s
                    i_ev = j
        t_stop = t + h if i_ev < 0 else t + s_ev * h
        # samples on the uniform crank-angle grid
        while next_out < n_out:
            t_out = t0 + period * next_out / n_out
            if t_out > t_stop:
                break
            s = (t_out - t) / h
            dense(rc, s, yd)
            evaluate(t_out, yd, flags,
                     geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, yt, aux)
            samples[next_out, 0] = t_out
            for c in range(N_AUX):
                samples[next_out, 1 + c] = aux[c]
            samples[next_out, N_AUX + 1] = flags[0] * 10 + flags[1]
            for i in range(ny):
                samples[next_out, N_SAMPLE + i] = yd[i]
            next_out += 1
        if i_ev < 0:
            t = t + h
            for i in range(ny):
                y[i] = y1[i]
                k1[i] = k7[i]
            for j in range(4):
                g0[j] = g1[j]
            fac = 0.9 * err ** -0.2 if err > 0 else 5.0
            h *= min(5.0, max(0.2, fac))
        else:
            t = t_stop
            dense(rc, s_ev, y)
            k = i_ev // 2
            kind = i_ev % 2
            nev = apply_event(kind, k, t, y, flags, vp, modes, ev, nev, aux)
            evaluate(t, y, flags, geo, gp, tab, cyl, bnd, pl, vp, modes, ft, pres, trace, k1, aux)
            n_rhs += 1
            event_values(flags, aux, vp, g0)
            for j in range(4):
                if g0[j] <= 0.0:
                    g0[j] = 0.0  # just switched: wait for the function to become positive
            h = max(h * s_ev, 1e-9 * period)
    counters = np.array([n_steps, n_rhs, n_reject, nev, next_out,
                        1.0 if t >= t_end - 1e-12 * period else 0.0])
    return y, flags, samples, ev[:min(nev, ev.shape[0])], counters
