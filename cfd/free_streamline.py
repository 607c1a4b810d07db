"""Planar free-streamline flow past polygonal walls: a numerical Kirchhoff hodograph method.

Steady, incompressible, inviscid, irrotational flow enters through a straight channel (the
inlet edge of the section, continued upstream to infinity) and leaves as one jet whose two
boundaries are free streamlines (speed ``U``, pressure ``p_d``) springing from given sharp
corners. Walls are straight segments of any number and angle. Everything past a separation
corner is dead water at ``p_d``.

Formulation (Kirchhoff 1869, Levi-Civita 1907; e.g. Gurevich, *Theory of Jets in Ideal
Fluids*, 1965, ch. I; Milne-Thomson, *Theoretical Hydrodynamics*, ch. XI). The flow domain is
mapped conformally onto the strip ``0 < Im(sigma) < pi/2`` of a parameter ``sigma`` such
that the walls lie on ``Im(sigma) = 0``, the free streamlines on ``Im(sigma) = pi/2``, the
jet far downstream at ``sigma = i pi/2``, the inlet at ``sigma = s0`` (real) and the two
separation corners at ``Re(sigma) = +inf`` (side A, fluid on the left looking downstream) and
``-inf`` (side B). With ``kappa = exp(sigma)`` this is the first quadrant of ``kappa``. The
log-hodograph ``Omega = log(dw/dz / U) = log(q/U) - i theta`` has ``Re Omega = 0`` on the
free streamlines and ``Im Omega = -theta`` (the wall angle, piecewise constant) on the
walls; reflecting about the imaginary ``kappa`` axis and using Schwarz's formula gives, for
wall corners at ``s_j`` with turns ``Delta_j`` (flow angle increase in increasing ``s``)::

    Omega(sigma) = -i theta_inf + (1/pi) sum_j Delta_j log tanh((sigma - s_j) / 2)

(the unique solution bounded at the separation corners), and the complex potential
``w = (Q/pi) [log(kappa^2 - kappa0^2) - log(1 + kappa^2)]`` gives

    dz/dsigma = (delta/pi) exp(-Omega) cosh(s0) / (sinh(sigma - s0) cosh(sigma)),

``delta = Q/U`` the asymptotic jet width. The unknowns ``s0``, the ``s_j`` and ``delta``
follow from the geometry: every finite wall length, the inlet channel width and the
along-channel offset of the first corners of the two sides (as many equations as unknowns);
they are solved by Levenberg-Marquardt on log-spaced parameters (ordered by construction).
Integrals along the walls use composite Gauss-Legendre panels graded toward the corners, with
Gauss-Jacobi end panels for the corner singularities ``|s - s_j|^(-Delta_j/pi)``; tails
decay like ``exp(-2|s|)`` and are truncated at ``e^-40``. No closed form of any particular
geometry is used: a slot, a Borda mouthpiece and a reed section are the same code.

A side that reaches the outlet without a sharp corner must be a straight symmetry line; the
domain is then mirrored about it (both sides then separate), as for a symmetric slot.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from functools import cache

import numpy as np
from scipy.optimize import least_squares
from scipy.special import roots_jacobi, roots_legendre

from cfd.errors import FlowConvergenceError, FlowError

logger = logging.getLogger(__name__)

#: nodes per quadrature panel
_NODES = 12
#: geometric grading levels toward each end of a wall segment
_GRADING = 10
#: largest panel width in the parameter s
_PANEL = 0.75
#: tails beyond the outermost parameter point are cut where exp(-2 |s|) < e^-40
_TAIL = 20.0


@dataclass(frozen=True)
class Wall:
    """A straight wall segment in the flow direction: start point, angle, length, tag."""

    start: complex
    angle: float
    length: float
    tag: str
    edge: int  # polygon edge index (-1 for a mirrored copy)


@dataclass(frozen=True)
class Side:
    """The walls of one boundary streamline from the inlet to its separation corner."""

    walls: tuple[Wall, ...]

    @property
    def end(self) -> complex:
        w = self.walls[-1]
        return w.start + w.length * np.exp(1j * w.angle)


@dataclass(frozen=True, eq=False)
class Solution:
    """A converged free-streamline solution (all lengths in the section's units).

    ``jet_width`` is ``Q/U`` of the solved domain (the full, mirrored domain when
    ``mirrored``); ``half_factor`` is 0.5 when mirrored (values for the section as given are
    half the solved ones) and 1 otherwise.
    """

    side_a: Side
    side_b: Side
    s0: float
    corners_a: np.ndarray
    corners_b: np.ndarray
    jet_width: float
    inlet_width: float
    mirrored: bool
    residual: float
    evaluations: int
    unknowns: int
    info: dict = field(default_factory=dict)

    @property
    def half_factor(self) -> float:
        return 0.5 if self.mirrored else 1.0

    @property
    def jumps(self) -> tuple[np.ndarray, np.ndarray]:
        """All corner parameters ``s_j`` and turns ``Delta_j`` (increasing-s sense)."""
        return _corner_data(self.side_a, self.side_b, self.corners_a, self.corners_b)

    @property
    def theta_inf(self) -> float:
        return self.side_a.walls[-1].angle

    def omega(self, sigma):
        """The log-hodograph ``log(q/U) - i theta`` at parameter points ``sigma``."""
        s_j, d_j = self.jumps
        return _omega(np.asarray(sigma, dtype=complex), s_j, d_j, self.theta_inf)

    def dz_dsigma(self, sigma):
        sigma = np.asarray(sigma, dtype=complex)
        return (self.jet_width / math.pi * np.exp(-self.omega(sigma))
                * _dw_factor(sigma, self.s0))

    @property
    def jet_angle(self) -> float:
        """Flow angle of the jet far downstream [rad]."""
        return float(-self.omega(0.5j * math.pi).imag)

    @property
    def inlet_speed_ratio(self) -> float:
        """``q_inlet / U`` far upstream in the inlet channel."""
        return self.jet_width / self.inlet_width

    def wall_pressure_force(self, select=None) -> complex:
        """``integral (p - p_d)/dp0 n ds`` over the finite wetted walls (force on the walls).

        ``n`` points out of the fluid; ``select(wall) -> bool`` picks walls (default: all
        finite walls, i.e. all but the first of each side). Planar, per unit depth, of the
        solved (possibly mirrored) domain.
        """
        total = 0j
        for side_name, side, corners in (("a", self.side_a, self.corners_a),
                                         ("b", self.side_b, self.corners_b)):
            for k, wall in enumerate(side.walls):
                if k == 0 or (select is not None and not select(wall)):
                    continue
                total += self._wall_force(side_name, k, corners, wall)
        return total

    def _wall_force(self, side_name, k, corners, wall) -> complex:
        # (1 - (q/U)^2) |dz/ds| = (delta/pi) (e^-ls - e^+ls) |dw|: the two terms have corner
        # exponents -Delta/pi and +Delta/pi, so each gets its own Gauss-Jacobi rule
        s_j, d_j = self.jumps
        lo, hi = _segment_bounds(side_name, k, corners, len(corners))
        e_lo, e_hi = _exponent(side_name, lo, hi, s_j, d_j)
        span, singular = _span(s_j, self.s0), np.append(s_j, self.s0)
        total = 0.0
        for sign in (-1.0, 1.0):
            ends = tuple(None if e is None else -sign * e for e in (e_lo, e_hi))
            nodes, weights = _panel_rule(lo, hi, ends, span, singular)
            term = np.exp(sign * _log_speed_real(nodes, s_j, d_j) + _log_dw_abs(nodes, self.s0))
            total -= sign * float(np.dot(weights, term))
        normal = -1j if side_name == "a" else 1j  # fluid on the left of A, right of B
        return complex(self.jet_width / math.pi * total * normal * np.exp(1j * wall.angle))

    def momentum_force(self) -> complex:
        """Wall force from the momentum balance, projected on the inlet direction.

        ``P . e_in = W_in (1 + r^2) - 2 delta cos(theta_jet - theta_in)``, ``r = q_in/U``: the
        inlet pressure and momentum minus the jet momentum; the semi-infinite inlet walls carry
        no force along the inlet direction. Returned as a vector along ``e_in``.
        """
        theta_in = self.side_a.walls[0].angle
        r = self.inlet_speed_ratio
        along = (self.inlet_width * (1.0 + r * r)
                 - 2.0 * self.jet_width * math.cos(self.jet_angle - theta_in))
        return along * np.exp(1j * theta_in)

    def free_streamline(self, side: str, *, points: int = 200, reach: float = 3.0):
        """Points of the free streamline of side ``"a"`` or ``"b"`` from its separation corner
        downstream, up to ``reach`` inlet widths of arc length (complex coordinates)."""
        s_j, _ = self.jumps
        span = _span(s_j, self.s0)
        start = self.side_a.end if side == "a" else self.side_b.end
        sign = 1.0 if side == "a" else -1.0
        far = sign * span
        # arc length on the free line: |dz/dsigma| ds. Far down the jet z ~ (delta/pi) log s,
        # so reaching an arc length L needs s down to about exp(-pi L / delta)
        tiny = math.exp(-min(700.0, math.pi * reach * self.inlet_width / self.jet_width + 5.0))
        s = sign * np.geomspace(abs(far), tiny, 6000)
        sig = s + 0.5j * math.pi
        dz = self.dz_dsigma(sig)
        ds = np.diff(s)
        steps = 0.5 * (dz[1:] + dz[:-1]) * ds
        z = start + np.concatenate([[0.0], np.cumsum(steps)])
        arc = np.concatenate([[0.0], np.cumsum(np.abs(steps))])
        keep = arc <= reach * self.inlet_width
        z, arc = z[keep], arc[keep]
        if len(z) > points:
            idx = np.unique(np.linspace(0, len(z) - 1, points).astype(int))
            z = z[idx]
        return z


# ---------------------------------------------------------------------------------------
# hodograph kernels


def _omega(sigma, s_j, d_j, theta_inf):
    out = np.full(sigma.shape, -1j * theta_inf, dtype=complex)
    for s, d in zip(s_j, d_j, strict=True):
        out += (d / math.pi) * np.log(np.tanh(0.5 * (sigma - s)))
    return out


def _log_speed_real(s, s_j, d_j):
    """``log(q/U)`` on the real axis (the walls)."""
    out = np.zeros_like(s)
    for sj, d in zip(s_j, d_j, strict=True):
        out += (d / math.pi) * _log_abs_tanh_half(s - sj)
    return out


def _log_abs_tanh_half(x):
    """``log|tanh(x/2)|`` without overflow or cancellation."""
    ax = np.abs(x)
    small = np.minimum(ax, 1e-3)
    with np.errstate(divide="ignore"):
        return np.where(ax > 1e-3, np.log(-np.expm1(-ax)) - np.log1p(np.exp(-ax)),
                        np.log(0.5 * small) + np.log1p(-small * small / 12.0))


def _lcosh(x):
    ax = np.abs(x)
    return ax + np.log1p(np.exp(-2.0 * ax)) - math.log(2.0)


def _lsinh_abs(x):
    ax = np.abs(x)
    with np.errstate(divide="ignore"):
        return ax + np.log(-np.expm1(-2.0 * ax)) - math.log(2.0)


def _log_dw_abs(s, s0):
    """``log|cosh(s0) / (sinh(s - s0) cosh(s))|`` on the real axis."""
    return _lcosh(s0) - _lsinh_abs(s - s0) - _lcosh(s)


def _dw_factor(sigma, s0):
    """``cosh(s0) / (sinh(sigma - s0) cosh(sigma))`` for complex sigma (moderate s0)."""
    # written as coth(sigma - s0) - tanh(sigma) would cancel; use exponentials scaled by s0
    a = np.exp(-2.0 * np.abs(s0))
    num = 0.5 * (1.0 + a)  # cosh(s0) e^{-|s0|}
    den = 0.5 * (np.exp(sigma - s0 - abs(s0)) - np.exp(s0 - sigma - abs(s0))) * _cosh(sigma)
    return num / den


def _cosh(sigma):
    """``cosh`` that is exactly ``i sinh(s)`` on the free-streamline line ``Im = pi/2``."""
    s, t = sigma.real, sigma.imag
    cos_t = np.where(t == 0.5 * math.pi, 0.0, np.cos(t))
    return np.cosh(s) * cos_t + 1j * np.sinh(s) * np.sin(t)


# ---------------------------------------------------------------------------------------
# quadrature


@cache
def _legendre(n):
    return roots_legendre(n)


@cache
def _jacobi(n, alpha):
    # weight (1 + x)^alpha on [-1, 1] (singularity at the left end)
    return roots_jacobi(n, 0.0, alpha)


def _panel_rule(lo, hi, exponents, span, singular=()):
    """Nodes and weights for ``integral_lo^hi f(s) ds``; ``f ~ |s - end|^e`` at finite ends.

    ``exponents = (e_lo, e_hi)`` (``None`` for a regular or infinite end); infinite ends are
    truncated at ``span`` beyond the outermost parameter points. Panels are graded
    geometrically toward each finite end, down to a quarter of the distance from that end to
    the nearest other singular point of the integrand (``singular``), so a corner or the inlet
    pole just outside the interval is resolved.
    """
    e_lo, e_hi = exponents
    a = lo if math.isfinite(lo) else -span
    b = hi if math.isfinite(hi) else span
    if not b > a:
        return np.zeros(0), np.zeros(0)
    length = b - a
    pts = np.asarray(singular, dtype=float)
    left = _grading(a, +1.0, length, pts) if math.isfinite(lo) else []
    right = _grading(b, -1.0, length, pts) if math.isfinite(hi) else []
    inner_lo = left[-1] if left else a
    inner_hi = right[-1] if right else b
    count = max(1, math.ceil((inner_hi - inner_lo) / _PANEL))
    breaks = sorted(set([a] + left + list(np.linspace(inner_lo, inner_hi, count + 1))
                        + right + [b]))
    nodes, weights = [], []
    for i, (p, q) in enumerate(zip(breaks[:-1], breaks[1:], strict=True)):
        half = 0.5 * (q - p)
        if i == 0 and e_lo is not None:
            x, w = _jacobi(_NODES, e_lo)
            s = p + (x + 1.0) * half
            nodes.append(s)
            weights.append(w * half ** (1.0 + e_lo) / (s - p) ** e_lo)
        elif i == len(breaks) - 2 and e_hi is not None:
            x, w = _jacobi(_NODES, e_hi)
            s = q - (x + 1.0) * half
            nodes.append(s)
            weights.append(w * half ** (1.0 + e_hi) / (q - s) ** e_hi)
        else:
            x, w = _legendre(_NODES)
            nodes.append(p + (x + 1.0) * half)
            weights.append(w * half)
    return np.concatenate(nodes), np.concatenate(weights)


def _grading(end, direction, length, pts):
    """Break points ``end + direction * g_k`` with ``g_k`` halving toward the end."""
    top = min(0.5 * length, 1.0)
    others = np.abs(pts - end)
    others = others[others > 1e-13 * max(1.0, abs(end))]
    nearest = float(others.min()) if others.size else top
    levels = int(np.clip(math.ceil(math.log2(top / max(0.25 * nearest, 1e-300))), 2, 60))
    widths = [top * 0.5 ** k for k in range(levels)]
    return [end + direction * g for g in widths]


def _span(s_j, s0):
    pts = np.concatenate([np.atleast_1d(s_j), [s0, 0.0]])
    return float(np.max(np.abs(pts))) + _TAIL


def _exponent(side_name, lo, hi, s_j, d_j):
    def at(point):
        if not math.isfinite(point):
            return None
        hit = np.flatnonzero(np.abs(s_j - point) <= 1e-14 * max(1.0, abs(point)))
        if hit.size == 0:
            return None
        return float(-d_j[hit[0]] / math.pi)

    return at(lo), at(hi)


def _segment_bounds(side_name, k, corners, m):
    """Parameter interval of wall ``k`` (k >= 1) of a side."""
    if side_name == "a":
        lo = corners[k - 1]
        hi = corners[k] if k < m else math.inf
    else:
        hi = corners[k - 1]
        lo = corners[k] if k < m else -math.inf
    return lo, hi


# ---------------------------------------------------------------------------------------
# the parameter problem


def _corner_data(side_a, side_b, corners_a, corners_b):
    wa, wb = side_a.walls, side_b.walls
    d_a = [wa[k].angle - wa[k - 1].angle for k in range(1, len(wa))]
    d_b = [wb[k - 1].angle - wb[k].angle for k in range(1, len(wb))]
    return (np.concatenate([corners_a, corners_b]), np.array(d_a + d_b, dtype=float))


def _unpack(x, m, n):
    # a wild trial step must neither overflow nor ask for an absurd parameter range
    x = np.concatenate([[np.clip(x[0], -200.0, 400.0)], np.clip(x[1:-1], -60.0, 6.0),
                        [np.clip(x[-1], -600.0, 600.0)]])
    s0 = x[0]
    corners_a = s0 + np.cumsum(np.exp(x[1:1 + m]))
    corners_b = s0 - np.cumsum(np.exp(x[1 + m:1 + m + n]))
    delta = math.exp(x[-1])
    return s0, corners_a, corners_b, delta


class _Problem:
    def __init__(self, side_a: Side, side_b: Side):
        self.a, self.b = side_a, side_b
        self.m, self.n = len(side_a.walls) - 1, len(side_b.walls) - 1
        theta_in = side_a.walls[0].angle
        self.e_in = np.exp(1j * theta_in)
        first_a = side_a.walls[1].start if self.m else side_a.end
        first_b = side_b.walls[1].start if self.n else side_b.end
        offset = (first_a - first_b) / self.e_in
        self.width = float(-offset.imag)
        if self.width <= 0.0:
            raise FlowError("free-streamline section: the inlet walls are in the wrong order "
                            "(the domain must lie to the left of the polygon edges)")
        self.along = float(offset.real)
        self.lengths_a = np.array([w.length for w in side_a.walls[1:]])
        self.lengths_b = np.array([w.length for w in side_b.walls[1:]])
        self.evaluations = 0

    def residual(self, x):
        self.evaluations += 1
        with np.errstate(all="ignore"):
            res = self._residual(x)
        # a trial point outside the solvable range: a large, finite residual steers back
        return np.where(np.isfinite(res), res, 1e6)

    def _residual(self, x):
        s0, ca, cb, delta = _unpack(x, self.m, self.n)
        s_j, d_j = _corner_data(self.a, self.b, ca, cb)
        span = _span(s_j, s0)
        singular = np.append(s_j, s0)
        res = []
        for name, corners, lengths in (("a", ca, self.lengths_a), ("b", cb, self.lengths_b)):
            for k in range(1, len(lengths) + 1):
                lo, hi = _segment_bounds(name, k, corners, len(corners))
                nodes, weights = _panel_rule(lo, hi, _exponent(name, lo, hi, s_j, d_j), span,
                                             singular)
                integrand = np.exp(-_log_speed_real(nodes, s_j, d_j) + _log_dw_abs(nodes, s0))
                length = delta / math.pi * float(np.dot(weights, integrand))
                res.append(math.log(length / lengths[k - 1]))
        log_speed0 = float(_log_speed_real(np.array([s0]), s_j, d_j)[0])
        res.append(math.log(delta * math.exp(-log_speed0) / self.width))
        res.append((self._along(s0, ca, cb, delta, s_j, d_j, span) - self.along) / self.width)
        return np.array(res)

    def _along(self, s0, ca, cb, delta, s_j, d_j, span):
        """Along-channel offset from side B's first corner to side A's (real-axis PV).

        ``dz/ds = H(s) / sinh(s - s0)`` has a simple pole at the inlet ``s0``; next to ``s0``
        the pole is subtracted (``H(s0) / sinh``, integrated in closed form), away from it
        the integrand is taken as it is, so that the corner singularities at the ends are not
        mixed with the regular subtraction term.
        """
        lo = cb[0] if self.n else -math.inf
        hi = ca[0] if self.m else math.inf
        singular = np.append(s_j, s0)
        h0 = math.exp(-float(_log_speed_real(np.array([s0]), s_j, d_j)[0]))
        mid_lo = 0.5 * (lo + s0) if math.isfinite(lo) else -math.inf
        mid_hi = 0.5 * (hi + s0) if math.isfinite(hi) else math.inf
        exps_lo = _exponent("", lo, hi, s_j, d_j)
        total = 0.0
        pieces = [(mid_lo, s0, True), (s0, mid_hi, True)]
        if math.isfinite(lo):
            pieces.append((lo, mid_lo, False))
        if math.isfinite(hi):
            pieces.append((mid_hi, hi, False))
        for p, q, subtract in pieces:
            ends = (exps_lo[0] if p == lo else None, exps_lo[1] if q == hi else None)
            nodes, weights = _panel_rule(p, q, ends, span, singular)
            h = np.exp(-_log_speed_real(nodes, s_j, d_j) + _lcosh(s0) - _lcosh(nodes))
            inv_sinh = np.sign(nodes - s0) * np.exp(-_lsinh_abs(nodes - s0))
            total += float(np.dot(weights, (h - h0 if subtract else h) * inv_sinh))
        ends = 0.0
        if math.isfinite(mid_hi):
            ends += float(_log_abs_tanh_half(np.array([mid_hi - s0]))[0])
        if math.isfinite(mid_lo):
            ends -= float(_log_abs_tanh_half(np.array([mid_lo - s0]))[0])
        return delta / math.pi * (total + h0 * ends)

    def initial_guesses(self):
        base = [0.0] * (self.m + self.n)
        for s0 in (1.0, 3.0, 0.3, 8.0, 20.0, 50.0, 120.0):
            for spacing in (0.0, 1.5, -1.5):
                yield np.array([s0] + [spacing + b for b in base]
                               + [math.log(0.5 * self.width)])


def solve_sides(side_a: Side, side_b: Side, *, mirrored: bool = False, tolerance: float = 1e-11,
                initial: np.ndarray | None = None, label: str = "",
                max_starts: int | None = None) -> Solution:
    """Solve the parameter problem for two sides; raise FlowConvergenceError on failure.

    Starts: ``initial`` (if given and of the right size), then the fixed list of
    :meth:`_Problem.initial_guesses` (the first ``max_starts`` of it when given).
    """
    problem = _Problem(side_a, side_b)
    guesses = ([np.asarray(initial, dtype=float)] if initial is not None
               and len(initial) == problem.m + problem.n + 2 else [])
    guesses += list(problem.initial_guesses())[:max_starts]
    best = None
    for x0 in guesses:
        try:
            fit = least_squares(problem.residual, x0, method="lm", xtol=1e-15, ftol=1e-15,
                                gtol=1e-15, max_nfev=400 * len(x0))
        except (FloatingPointError, ValueError, ZeroDivisionError, OverflowError):
            continue
        if not np.all(np.isfinite(fit.fun)):
            continue
        err = float(np.max(np.abs(fit.fun)))
        if best is None or err < best[0]:
            best = (err, fit.x)
        if err < tolerance:
            break
    if best is None or best[0] >= tolerance:
        worst = "no finite residual" if best is None else f"residual {best[0]:.2e}"
        raise FlowConvergenceError(f"free-streamline solve did not converge{label} ({worst}, "
                                   f"tolerance {tolerance:g})")
    s0, ca, cb, delta = _unpack(best[1], problem.m, problem.n)
    logger.debug("free streamline%s: residual %.2e after %d evaluations", label, best[0],
                 problem.evaluations)
    return Solution(side_a=side_a, side_b=side_b, s0=float(s0), corners_a=ca, corners_b=cb,
                    jet_width=delta, inlet_width=problem.width, mirrored=mirrored,
                    residual=best[0], evaluations=problem.evaluations,
                    unknowns=problem.m + problem.n + 2, info={"x": best[1].tolist()})
