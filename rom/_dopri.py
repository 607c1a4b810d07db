"""Dormand-Prince 5(4) tableau and its dense output, shared by the cycle and rig kernels.

Dormand & Prince, J. Comput. Appl. Math. 6 (1980) 19-26; dense output coefficients from
Hairer, Norsett and Wanner, *Solving Ordinary Differential Equations I*, sec. II.6.
"""

from __future__ import annotations

from numba import njit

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


@njit(cache=True)
def dense(rc, s, out):
    for i in range(out.size):
        inner = rc[2, i] + s * (rc[3, i] + (1 - s) * rc[4, i])
        out[i] = rc[0, i] + s * (rc[1, i] + (1 - s) * inner)
