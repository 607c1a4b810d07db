"""Dormand-Prince 5(4) tableau and its dense output, shared by the cycle and rig kernels.

Dormand & Prince, J. Comput. Appl. Math. 6 (1980) 19-26; dense output coefficients from
Hairer, Norsett and Wanner, *Solving Ordinary Differential Equations I*, sec. II.6.
"""

from __future__ import annotations

import math

import numpy as np

from rom._jit import kernel, kernel_inline

C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = 71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40
D1, D3, D4 = -12715105075 / 11282082432, 87487479700 / 32700410799, -10690763975 / 1880347072
D5, D6, D7 = 701980252875 / 199316789632, -1453857185 / 822651844, 69997945 / 29380423


@kernel
def dense(rc, s, out):
    """The dense-output state at the fraction s of the step (coefficients rc)."""
    for i in range(out.size):
        out[i] = dense_component(rc, s, i)


@kernel_inline
def dense_component(rc, s, i):
    """Component i of the dense-output state at the fraction s of the step."""
    inner = rc[2, i] + s * (rc[3, i] + (1 - s) * rc[4, i])
    return rc[0, i] + s * (rc[1, i] + (1 - s) * inner)


# the stage rows of the tableau (row 5: the 5th-order solution, evaluated as stage 7) and
# the stage times of k2 .. k7
TABLEAU_A = np.array([
    [A21, 0.0, 0.0, 0.0, 0.0, 0.0],
    [A31, A32, 0.0, 0.0, 0.0, 0.0],
    [A41, A42, A43, 0.0, 0.0, 0.0],
    [A51, A52, A53, A54, 0.0, 0.0],
    [A61, A62, A63, A64, A65, 0.0],
    [B1, 0.0, B3, B4, B5, B6]])
TABLEAU_C = np.array([C2, C3, C4, C5, 1.0, 1.0])
N_STAGES = 7
ILLINOIS_ITERATIONS = 60
EVENT_TOLERANCE = 1e-12   # bracket width, as a fraction of the step


def workspace(ny):
    """Work arrays of a step: stages ks[0..6] (k1..k7), stage state, 5th-order solution,
    dense-output state and the dense-output coefficients."""
    # zeros, not empty: stage rows are read with zero weights before they are filled, and
    # 0 * (uninitialised NaN) is NaN
    return (np.zeros((N_STAGES, ny)), np.empty(ny), np.empty(ny), np.empty(ny),
            np.empty((5, ny)))


@kernel_inline
def stage_state(st, h, y, ks, yt, step_scaled_first):
    """The state at which stage st + 2 is evaluated (st = 5: the 5th-order solution).

    ``step_scaled_first``: stage 2 as ``y + (h a21) k1`` (the cycle) rather than
    ``y + h (a21 k1)`` (the rig). The two round differently in the last bit; each kernel keeps
    its own so that its results stay bit for bit those pinned before the kernels were merged.
    """
    if st == 0 and step_scaled_first:
        for i in range(y.size):
            yt[i] = y[i] + h * A21 * ks[0, i]
        return
    # the stage sum a_0 k_1 + a_1 k_2 + ... in the same order for every component, one stage
    # row at a time (contiguous loops), then y + h * sum
    a0 = TABLEAU_A[st, 0]
    for i in range(y.size):
        yt[i] = a0 * ks[0, i]
    for j in range(1, st + 1):
        a = TABLEAU_A[st, j]
        if a != 0.0:
            for i in range(y.size):
                yt[i] += a * ks[j, i]
    for i in range(y.size):
        yt[i] = y[i] + h * yt[i]


@kernel_inline
def error_norm(h, y, y1, ks, atol, rtol):
    """RMS of the embedded error estimate over the components with atol > 0."""
    err = 0.0
    for i in range(y.size):
        if atol[i] <= 0:
            continue
        e = h * (E1 * ks[0, i] + E3 * ks[2, i] + E4 * ks[3, i] + E5 * ks[4, i] + E6 * ks[5, i]
                 + E7 * ks[6, i])
        sc = atol[i] + rtol * max(abs(y[i]), abs(y1[i]))
        err += (e / sc) ** 2
    return math.sqrt(err / y.size)


@kernel_inline
def dense_coefficients(rc, h, y, y1, ks):
    """Coefficients of the dense output over the accepted step from y to y1 (for dense)."""
    for i in range(y.size):
        rc[0, i] = y[i]
        rc[1, i] = y1[i] - y[i]
        rc[2, i] = h * ks[0, i] - rc[1, i]
        rc[3, i] = rc[1, i] - h * ks[6, i] - rc[2, i]
        rc[4, i] = h * (D1 * ks[0, i] + D3 * ks[2, i] + D4 * ks[3, i] + D5 * ks[4, i]
                        + D6 * ks[5, i] + D7 * ks[6, i])


@kernel_inline
def rejected_step(h, err):
    """The next try after a rejected step (a tenth if the error is not a number)."""
    if err != err:
        return h * 0.1
    return h * max(0.2, 0.9 * err ** -0.2)


@kernel_inline
def accepted_step(h, err):
    """The next step after an accepted one (growth between 0.2 and 5)."""
    fac = 0.9 * err ** -0.2 if err > 0 else 5.0
    return h * min(5.0, max(0.2, fac))


@kernel_inline
def accept(t, h, err, y, y1, ks, g0, g1):
    """Take an accepted step without an event: the state and event values advance; returns
    the new time and the next step size."""
    advance(y, y1, ks, g0, g1)
    return t + h, accepted_step(h, err)


@kernel_inline
def advance(y, y1, ks, g0, g1):
    """Accept the step without an event: y = y1, k1 = k7 (FSAL), event values carried."""
    for i in range(y.size):
        y[i] = y1[i]
        ks[0, i] = ks[6, i]
    for j in range(g0.size):
        g0[j] = g1[j]


@kernel_inline
def crossed(g0, g1):
    """An event function went from > 0 to <= 0 (or, just switched at 0, below it)."""
    return (g0 > 0.0 and g1 <= 0.0) or (g0 == 0.0 and g1 < 0.0)


@kernel_inline
def wait_after_switch(g0):
    """After a switch, event functions at or below zero wait until they become positive."""
    for j in range(g0.size):
        if g0[j] <= 0.0:
            g0[j] = 0.0


@kernel_inline
def illinois_start(g_lo, g_hi, br):
    """Bracket [0, 1] of the step with the event values at its ends (Illinois regula falsi)."""
    br[0], br[1], br[2], br[3], br[4] = 0.0, 1.0, g_lo, g_hi, 0.0


@kernel_inline
def illinois_point(br):
    """The next trial fraction of the step: the secant through the bracket."""
    return (br[0] * br[3] - br[1] * br[2]) / (br[3] - br[2])


@kernel_inline
def illinois_update(br, s, gs):
    """Shrink the bracket with the event value gs at s (halving the stale end's value when
    the same side moves twice); True when it is narrower than EVENT_TOLERANCE. br[1] is the
    first fraction at or past the crossing."""
    if gs > 0.0:
        br[0], br[2] = s, gs
        if br[4] == 1.0:
            br[3] *= 0.5
        br[4] = 1.0
    else:
        br[1], br[3] = s, gs
        if br[4] == -1.0:
            br[2] *= 0.5
        br[4] = -1.0
    return br[1] - br[0] < EVENT_TOLERANCE
