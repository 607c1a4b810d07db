"""The compiled (numba) valve core shared by the cycle and the rig kernels.

One reed valve is a set of modes referred to the port (docs/interfaces.md "Valve model") that
sits over an orifice. This module holds everything both kernels do with it:

* the valve vector layout (``VP_*``; its head is :meth:`rom.valve.ValveModel.kernel_parameters`);
* the valve states and the logged event kinds, as :class:`ValveState` and :class:`EventKind`
  with module-level ``int`` copies that compiled code reads as constants;
* the flow table (monotone cubic Hermite, :func:`hermite`) and the compressible orifice
  (:func:`nozzle`, :func:`orifice_flux`);
* the modal equations with preload, squeeze-film oil force, an optional point mass at the port
  and the contact multiplier ``lambda`` (:func:`modal_rhs`);
* contact (docs/interfaces.md "Contact"): the event functions of the seat and the stop
  (:func:`contact_event_values`) and the impact / rest / release rule (:func:`contact_event`).

A valve's modal coordinates sit in the state vector ``y`` at ``o .. o + n - 1`` and its modal
velocities at ``o + n .. o + 2 n - 1``. The valve arrays have the valve index k first, also
in the rig's one-valve kernel: ``vp[k]`` its valve vector, ``modes[k]`` its ``(n, 4)`` table
of (omega, zeta, phi_port, gamma_port), ``ft[k]`` its flow table. Everything here is compiled
without numba's reference counting (:mod:`rom._jit`): it allocates nothing and returns scalars.
"""

from __future__ import annotations

import math
from enum import IntEnum

from rom._jit import A1, A2, A3, F8, I8, kernel_inline, kernel_typed


class ValveState(IntEnum):
    """What holds a valve: nothing, its seat, its stop, a prescribed lift, or (a lossless
    ideal valve) open / closed."""

    FREE = 0
    SEAT = 1
    STOP = 2
    PRESCRIBED = 3
    IDEAL_OPEN = 4
    IDEAL_CLOSED = 5


class EventKind(IntEnum):
    """Kinds in the kernels' event logs (``CycleResult.impacts``, ``RigResult.impacts``)."""

    SEAT_IMPACT = 1
    STOP_IMPACT = 2
    SEAT_REST = 3      # an impact slower than the rest speed: held on the seat
    STOP_REST = 4
    SEAT_RELEASE = 5   # the multiplier changed sign: free again
    STOP_RELEASE = 6
    LIFT_MAX = 7       # a local maximum of the port lift of a free valve (value: the lift)
    LIFT_MIN = 8       # a local minimum of the port lift of a free valve (value: the lift)


class ContactSide(IntEnum):
    """Which of a valve's two event functions fired: the seat one (also the release of a
    held valve and the switch of an ideal one) or the stop one."""

    SEAT = 0
    STOP = 1


FREE = int(ValveState.FREE)
SEAT = int(ValveState.SEAT)
STOP = int(ValveState.STOP)
PRESCRIBED = int(ValveState.PRESCRIBED)
IDEAL_OPEN = int(ValveState.IDEAL_OPEN)
IDEAL_CLOSED = int(ValveState.IDEAL_CLOSED)

SEAT_IMPACT = int(EventKind.SEAT_IMPACT)
STOP_IMPACT = int(EventKind.STOP_IMPACT)
SEAT_REST = int(EventKind.SEAT_REST)
STOP_REST = int(EventKind.STOP_REST)
SEAT_RELEASE = int(EventKind.SEAT_RELEASE)
STOP_RELEASE = int(EventKind.STOP_RELEASE)
LIFT_MAX = int(EventKind.LIFT_MAX)
LIFT_MIN = int(EventKind.LIFT_MIN)
SEAT_EVENTS = (SEAT_IMPACT, SEAT_REST)
STOP_EVENTS = (STOP_IMPACT, STOP_REST)
IMPACT_EVENTS = (SEAT_IMPACT, STOP_IMPACT)

AT_SEAT = int(ContactSide.SEAT)
AT_STOP = int(ContactSide.STOP)

# valve vector: the head (ValveModel.kernel_parameters) and the point mass at the port
(VP_N, VP_HASSTOP, VP_STOP, VP_ESEAT, VP_ESTOP, VP_PRELOAD, VP_APORT, VP_ALEAK, VP_VREST,
 VP_NK, VP_STICTION, VP_KSQ, VP_H0, VP_FCAP, VP_MADD) = range(15)
N_VP_HEAD = VP_FCAP + 1
N_VP = VP_MADD + 1

# columns of the mode table
M_OMEGA, M_ZETA, M_PHI, M_GAMMA = range(4)
# columns of the flow table (ValveFlow.hermite_table): lift, A_ef, its slope, A_fe, its slope
FT_AEF, FT_AFE = 1, 3


@kernel_typed(F8, F8, F8, F8, F8)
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


@kernel_inline
def orifice_flux(area, pa, rho_a, h_a, pb, rho_b, h_b, kappa):
    """Signed mass flow and enthalpy flux through an orifice, positive from side a to side b;
    the upstream side's stagnation state drives it and its enthalpy is carried."""
    if pa >= pb:
        mf = nozzle(area, pa, rho_a, pb, kappa)
        return mf, mf * h_a
    mf = -nozzle(area, pb, rho_b, pa, kappa)
    return mf, mf * h_b


@kernel_typed(F8, A3, I8, I8, I8)
def hermite(x, ft, k, nk, col):
    """Monotone cubic (PCHIP) value at x of table k of ft (tables, rows, columns: x, then
    value / slope pairs); clamped to the table range."""
    if x <= ft[k, 0, 0]:
        return ft[k, 0, col]
    if x >= ft[k, nk - 1, 0]:
        return ft[k, nk - 1, col]
    lo, hi = 0, nk - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ft[k, mid, 0] <= x:
            lo = mid
        else:
            hi = mid
    h = ft[k, hi, 0] - ft[k, lo, 0]
    s = (x - ft[k, lo, 0]) / h
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1)
    return (h00 * ft[k, lo, col] + h10 * h * ft[k, lo, col + 1] + h01 * ft[k, hi, col]
            + h11 * h * ft[k, hi, col + 1])


@kernel_inline
def modal_lift(y, o, n, modes, k):
    """Port lift x and its rate x' from the modal state."""
    x = 0.0
    xd = 0.0
    for i in range(n):
        x += modes[k, i, M_PHI] * y[o + i]
        xd += modes[k, i, M_PHI] * y[o + n + i]
    return x, xd


@kernel_inline
def flow_areas(x, ft, vp, k):
    """Effective flow area (with the closed-valve leak) and force area of valve k at lift x."""
    nk = int(vp[k, VP_NK])
    xa = max(x, 0.0)
    return hermite(xa, ft, k, nk, FT_AEF) + vp[k, VP_ALEAK], hermite(xa, ft, k, nk, FT_AFE)


@kernel_inline
def squeeze_film_force(x, xd, vp, k):
    """Reynolds squeeze-film force ``K x' / (h0 + x)^3`` over the seat land, capped."""
    f = vp[k, VP_KSQ] * xd / (vp[k, VP_H0] + max(x, 0.0)) ** 3
    cap = vp[k, VP_FCAP]
    return min(max(f, -cap), cap)


@kernel_inline
def film_force(state, x, xd, vp, k):
    """The oil force on a free valve with stiction enabled (0 otherwise)."""
    if vp[k, VP_STICTION] > 0 and state == FREE:
        return squeeze_film_force(x, xd, vp, k)
    return 0.0


@kernel_inline
def modal_rhs(y, o, n, modes, vp, k, state, force, foil, dy):
    """Modal equations of one valve into dy; returns the contact multiplier lambda.

    ``q_i'' = force gamma_i / A_port - (F_preload + F_oil) phi_i - 2 zeta_i w_i q_i'
    - w_i^2 q_i + lambda phi_i``, with lambda holding ``x'' = 0`` on the seat or the stop, and a
    point mass ``m_a`` at the port (``M = I + m_a phi phi^T``, inverted by Sherman-Morrison).
    """
    aport = vp[k, VP_APORT]
    num = 0.0
    sphi2 = 0.0
    for i in range(n):
        w, z = modes[k, i, M_OMEGA], modes[k, i, M_ZETA]
        ph, ga = modes[k, i, M_PHI], modes[k, i, M_GAMMA]
        acc = (force * ga / aport - (vp[k, VP_PRELOAD] + foil) * ph
               - 2.0 * z * w * y[o + n + i] - w * w * y[o + i])
        dy[o + i] = y[o + n + i]
        dy[o + n + i] = acc
        num += ph * acc
        sphi2 += ph * ph
    lam = 0.0
    if state == SEAT or state == STOP:
        lam = -num / sphi2
        for i in range(n):
            dy[o + n + i] += lam * modes[k, i, M_PHI]
    madd = vp[k, VP_MADD]
    if madd > 0.0:
        pr = 0.0
        for i in range(n):
            pr += modes[k, i, M_PHI] * dy[o + n + i]
        c = madd / (1.0 + madd * sphi2)
        for i in range(n):
            dy[o + n + i] -= c * modes[k, i, M_PHI] * pr
    return lam


@kernel_inline
def contact_event_values(state, x, lam, vp, k, g, j):
    """The valve's two event functions into g[j] (seat or release) and g[j + 1] (stop);
    an event fires when one goes from > 0 to <= 0. A valve in no contact state keeps 1."""
    g[j + AT_SEAT] = 1.0
    g[j + AT_STOP] = 1.0
    if state == FREE:
        g[j + AT_SEAT] = x
        if vp[k, VP_HASSTOP] > 0:
            g[j + AT_STOP] = vp[k, VP_STOP] - x
    elif state == SEAT:
        g[j + AT_SEAT] = lam + 1e-300
    elif state == STOP:
        g[j + AT_SEAT] = -lam + 1e-300


@kernel_typed(I8, I8, A1, I8, I8, A3, A2, I8)
def contact_event(side, state, y, o, n, modes, vp, k):
    """Impact (or rest) of a free valve at the seat or the stop, or release of a held one.

    Impact: the port velocity is reversed with restitution ``e`` and the lift put exactly on
    the contact, through modal jumps along phi; slower than the rest speed the valve is held
    (``e = 0``). Returns ``(new state, EventKind, impact speed)``; y is changed in place.
    """
    if state != FREE:
        return FREE, SEAT_RELEASE if state == SEAT else STOP_RELEASE, 0.0
    at_stop = side == AT_STOP
    target = vp[k, VP_STOP] if at_stop else 0.0
    e = vp[k, VP_ESTOP] if at_stop else vp[k, VP_ESEAT]
    x = 0.0
    xd = 0.0
    sphi2 = 0.0
    for i in range(n):
        ph = modes[k, i, M_PHI]
        x += ph * y[o + i]
        xd += ph * y[o + n + i]
        sphi2 += ph * ph
    speed = abs(xd)
    rest = speed < vp[k, VP_VREST]
    if rest:
        e = 0.0
    for i in range(n):
        ph = modes[k, i, M_PHI]
        y[o + i] += (target - x) * ph / sphi2
        y[o + n + i] += -(1.0 + e) * xd * ph / sphi2
    if rest:
        return (STOP if at_stop else SEAT), (STOP_REST if at_stop else SEAT_REST), speed
    return FREE, (STOP_IMPACT if at_stop else SEAT_IMPACT), speed
