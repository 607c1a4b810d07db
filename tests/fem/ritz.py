"""An independent reference for cantilever (C-F-F-F) rectangular plates: the Ritz method with
a Legendre polynomial basis, the method of Leissa (1973) with polynomials for beam functions.

Plate ``0 <= x <= L`` (clamped at ``x = 0``), ``-W/2 <= y <= W/2``; ``xi = 2 x / L - 1``,
``eta = 2 y / W``; trial functions ``(1 + xi)^2 P_i(xi) P_j(eta)`` satisfy ``w = w_x = 0`` on
the clamp; every other edge is free (natural). Kirchhoff energy
``U = D/2 int w_xx^2 + w_yy^2 + 2 nu w_xx w_yy + 2 (1 - nu) w_xy^2``, kinetic ``rho h w^2``.
Being Rayleigh-Ritz, the eigenvalues converge from above, monotonically in the basis size.
Returns ``lambda = omega L^2 sqrt(rho h / D)``. Shares no code with ``fem/``.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre as leg
from scipy.linalg import eigh


def _basis_1d(n: int, q: int, clamped: bool):
    """Values and first two derivatives (w.r.t. the [-1, 1] coordinate) at q Gauss points."""
    s, w = leg.leggauss(q)
    vals = np.zeros((3, n, q))
    for i in range(n):
        c = np.zeros(i + 1)
        c[-1] = 1.0
        p = leg.legval(s, c)
        dp = leg.legval(s, leg.legder(c, 1)) if i >= 1 else np.zeros_like(s)
        ddp = leg.legval(s, leg.legder(c, 2)) if i >= 2 else np.zeros_like(s)
        if clamped:
            t = 1.0 + s
            vals[0, i] = t * t * p
            vals[1, i] = 2 * t * p + t * t * dp
            vals[2, i] = 2 * p + 4 * t * dp + t * t * ddp
        else:
            vals[:, i] = p, dp, ddp
    return vals, w


def _gram(a, b, w):
    return (a * w) @ b.T


def cantilever_lambdas(aspect: float, *, n_length: int, n_width: int, nu: float = 0.3,
                       n_modes: int = 6) -> np.ndarray:
    """First ``n_modes`` frequency parameters of a C-F-F-F plate of aspect L / W."""
    fx, wx = _basis_1d(n_length, n_length + 6, clamped=True)
    gy, wy = _basis_1d(n_width, n_width + 6, clamped=False)
    # derivatives per unit physical length with L = 2 (xi scale 1) and W = 2 / aspect
    sx, sy = 1.0, aspect
    a0, a1, a2 = (_gram(fx[k], fx[k], wx) for k in (0, 1, 2))
    a02 = _gram(fx[0], fx[2], wx)
    b0, b1, b2 = (_gram(gy[k], gy[k], wy) for k in (0, 1, 2))
    b02 = _gram(gy[0], gy[2], wy)
    stiff = (sx**4 * np.kron(a2, b0) + sy**4 * np.kron(a0, b2)
             + nu * sx**2 * sy**2 * (np.kron(a02.T, b02) + np.kron(a02, b02.T))
             + 2 * (1 - nu) * sx**2 * sy**2 * np.kron(a1, b1))
    mass = np.kron(a0, b0)
    ev = eigh(stiff, mass, eigvals_only=True, subset_by_index=(0, n_modes - 1))
    # eigenvalues are omega^2 rho h / D for L = 2: lambda = omega L^2 sqrt(rho h / D)
    return 4.0 * np.sqrt(ev)
