"""Steady incompressible Navier-Stokes core: Taylor-Hood P2/P1, Newton, continuation in Re.

Non-dimensional equations (lengths by a reference length, velocity by a reference speed,
pressure by rho U^2, viscosity 1/Re):

    (u . grad) u + grad p - (1/Re) lap u = 0,    div u = 0.

Planar (x, y) or axisymmetric (r, z) without swirl; in the axisymmetric case every integral
carries the weight r, the vector Laplacian has the extra term -u_r / r^2 and the divergence
the term u_r / r. Weak form (Laplacian, "do-nothing" form):

    (1/Re) (grad u, grad v) [+ (1/Re) (u_r / r^2, v_r)] + ((u . grad) u, v) - (p, div v) = 0
    (q, div u) = 0

so that free boundaries (``outlet`` tags) carry the pseudo-traction condition
(1/Re) du/dn - p n = 0 (Heywood, Rannacher & Turek, Int. J. Numer. Meth. Fluids 22 (1996)
325-352), which a developed profile satisfies exactly with p = 0: that is the sense of
"traction-free outlet" here. Dirichlet velocity on the tagged boundaries, ``u_x = 0`` on
symmetry lines and on the axis r = 0 (which must be vertical lines x = const).

Newton's method with backtracking on the residual norm and continuation in Re (Stokes start,
geometric Re steps, halved on failure); direct sparse solves (SuperLU via scipy).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from cfd import navier_stokes_linear as linear
from cfd.errors import FlowConvergenceError, FlowError
from cfd.navier_stokes_assembly import Assembler, Outflow

logger = logging.getLogger(__name__)

VelocityData = Callable[[np.ndarray], np.ndarray] | None


class NavierStokesError(FlowError):
    """Invalid input to the Navier-Stokes backend (names the field and what was expected)."""


class NavierStokesConvergenceError(FlowConvergenceError):
    """Newton/continuation did not converge (the message says where, e.g. which lift).

    ``reynolds_number_reached`` is the largest Re at which the continuation converged (0 if
    none), ``reynolds_number_failed`` the Re it could not reach: a solve at or below
    ``reynolds_number_reached`` follows the same branch and converges. ``state`` is the
    converged state (velocity then pressure DOFs) at ``reynolds_number_reached`` (None when no
    continuation step converged), a start for a retry on the same mesh (:func:`solve`,
    ``start``).
    """

    def __init__(self, message: str, *, reynolds_number_reached: float = 0.0,
                 reynolds_number_failed: float = float("nan"), state=None):
        super().__init__(message)
        self.reynolds_number_reached = float(reynolds_number_reached)
        self.reynolds_number_failed = float(reynolds_number_failed)
        self.state = state


@dataclass(frozen=True)
class FlowProblem:
    """Boundary-value problem on a tagged :class:`skfem.MeshTri`.

    ``velocity_bc`` maps a boundary tag to a function of the points ``x`` (2, n) returning the
    velocity (2, n), or to ``None`` for no slip. ``symmetry`` tags get ``u_x = 0`` (natural
    condition on the tangential component). Tags in neither are free (do-nothing) boundaries.
    ``pin_pressure`` fixes one pressure value when no boundary is free.
    """

    mesh: object
    axisymmetric: bool = False
    velocity_bc: Mapping[str, VelocityData] = field(default_factory=dict)
    symmetry: tuple[str, ...] = ()
    pin_pressure: bool = False
    backflow: float = 1.0  # beta of the backflow term on free boundaries (0: pure do-nothing)
    grad_div: float = 0.0  # gamma of the grad-div term gamma (div u, div v) (0: none)
    # where the grad-div term acts: a function of the points x (2, ...) with values in [0, 1]
    # multiplying gamma (None: everywhere)
    grad_div_region: Callable[[np.ndarray], np.ndarray] | None = field(default=None,
                                                                        compare=False)

    def __post_init__(self):
        known = set(self.mesh.boundaries or {})
        for tag in list(self.velocity_bc) + list(self.symmetry):
            if tag not in known:
                raise NavierStokesError(
                    f"boundary '{tag}' is not a tag of the mesh (tags: {sorted(known)})")


@dataclass(frozen=True)
class FlowSolution:
    """Converged steady state, non-dimensional."""

    problem: FlowProblem
    basis_u: object = field(repr=False)
    basis_p: object = field(repr=False)
    velocity: np.ndarray = field(repr=False)
    pressure: np.ndarray = field(repr=False)
    reynolds_number: float = 0.0
    newton_iterations: int = 0
    continuation: tuple[float, ...] = ()
    wall_time_s: float = 0.0

    @property
    def n_unknowns(self) -> int:
        return int(self.velocity.size + self.pressure.size)

    def velocity_at(self, x: np.ndarray) -> np.ndarray:
        """Velocity (2, n) at points ``x`` (2, n)."""
        return self.basis_u.interpolator(self.velocity)(np.asarray(x, dtype=float))

    def pressure_at(self, x: np.ndarray) -> np.ndarray:
        """Pressure (n,) at points ``x`` (2, n)."""
        return self.basis_p.interpolator(self.pressure)(np.asarray(x, dtype=float))


@dataclass(frozen=True)
class NewtonOptions:
    """Tolerances of the nonlinear solve (non-dimensional)."""

    tolerance: float = 1e-9  # max-norm of the last velocity update (velocity scale 1)
    # the same on intermediate continuation steps (1e-4 until session 8; both reach the same
    # state at every default lift, docs/cfd.md "Nonlinear solve")
    step_tolerance: float = 1e-3
    max_iterations: int = 12  # per continuation step
    first_reynolds: float = 30.0  # first continuation step after Stokes (capped at the target)
    growth: float = 3.0  # largest Re ratio between continuation steps
    # give up when the step ratio falls below this (1.1 was tried in session 8: it lost the
    # ratio-1.071 step that discharge h/Rp 0.08 needs; docs/cfd.md "Time per lift")
    min_ratio: float = 1.02
    chord_contraction: float = 0.5  # reuse a factorisation while |r| falls at least this much
    chord_steps: int = 12  # at most this many steps per factorisation
    linear_solver: str = "auto"  # cfd.navier_stokes_linear: "auto", "pardiso" or "superlu"


# ---------------------------------------------------------------------------------------------
# assembly
# ---------------------------------------------------------------------------------------------


def _forms(axisymmetric: bool, region=None):
    from skfem import BilinearForm, LinearForm
    from skfem.helpers import ddot, div, dot, grad

    def weight(w):
        return w.x[0] if axisymmetric else 1.0

    def advect(a, b):  # (a . grad) b, components i: a_j d_j b_i
        return np.einsum("j...,ij...->i...", np.asarray(a), b.grad)

    @BilinearForm
    def viscous(u, v, w):
        out = ddot(grad(u), grad(v)) * weight(w)
        if axisymmetric:
            out = out + u[0] * v[0] / w.x[0]
        return out

    @BilinearForm
    def grad_div(u, v, w):
        du, dv = div(u), div(v)
        if axisymmetric:
            du, dv = du + u[0] / w.x[0], dv + v[0] / w.x[0]
        return du * dv * weight(w) * (1.0 if region is None else region(w.x))

    @BilinearForm
    def divergence(u, q, w):
        d = div(u) * weight(w)
        if axisymmetric:
            d = d + u[0]
        return -q * d

    @BilinearForm
    def convection_jacobian(du, v, w):
        u = w["u"]
        return dot(advect(u, du) + advect(du, u), v) * weight(w)

    @LinearForm
    def convection_residual(v, w):
        u = w["u"]
        return dot(advect(u, u), v) * weight(w)

    return viscous, divergence, convection_jacobian, convection_residual, grad_div


class _System:
    """Assembled constant blocks and the Dirichlet split of one problem."""

    def __init__(self, problem: FlowProblem, linear_solver: str = "auto"):
        from skfem import Basis, ElementTriP1, ElementTriP2, ElementVector, asm

        self.problem = problem
        self.linear = linear.make(linear_solver)
        mesh = problem.mesh
        self.basis_u = Basis(mesh, ElementVector(ElementTriP2()), intorder=5)
        self.basis_p = self.basis_u.with_element(ElementTriP1())
        self.nu, self.np_ = self.basis_u.N, self.basis_p.N
        forms = _forms(problem.axisymmetric, problem.grad_div_region)
        self.viscous, self.divergence, self.jac_form, self.res_form, grad_div = forms
        self.K = asm(self.viscous, self.basis_u).tocsr()
        # grad-div term: zero for the exact solution (div u = 0), a penalty on the discrete
        # divergence (Olshanskii & Reusken 2004); constant, so part of the linear operator
        self.G = (float(problem.grad_div) * asm(grad_div, self.basis_u)).tocsr() \
            if problem.grad_div > 0.0 else None
        self.B = asm(self.divergence, self.basis_u, self.basis_p).tocsr()
        self.x0, fixed = self._dirichlet()
        n = self.nu + self.np_
        self.fixed = fixed
        self.free = np.setdiff1d(np.arange(n), fixed)
        self.outflow = self._outflow_basis()
        self.assembler = Assembler(self)

    def _outflow_basis(self):
        """Facet basis on the free (do-nothing) boundaries, for the backflow term."""
        from skfem import FacetBasis

        p = self.problem
        tags = [t for t in (p.mesh.boundaries or {})
                if t not in p.velocity_bc and t not in p.symmetry]
        if p.backflow <= 0.0 or not tags:
            return None
        facets = np.concatenate([p.mesh.boundaries[t] for t in tags])
        basis = FacetBasis(p.mesh, self.basis_u.elem, facets=facets, intorder=5)
        return Outflow(basis, self.nu, p.axisymmetric)

    def _backflow(self, u, jacobian):
        """Backflow stabilisation -beta ((u.n)_-) u on free boundaries (Bazilevs et al.,
        Comput. Mech. 43 (2009) 3-37; Moghadam et al., Comput. Mech. 48 (2011) 277-291): zero
        where the flow leaves, dissipative where it enters, so the do-nothing outlet cannot
        feed energy into the domain. Residual (velocity DOFs) and, if asked, the Jacobian as a
        COO matrix, from the facet arrays of
        :class:`~cfd.navier_stokes_assembly.Outflow` (the same integrals as the
        scikit-fem forms of :meth:`reference_backflow`, to round-off)."""
        return self.outflow.terms(u, self.problem.backflow, jacobian)

    def reference_backflow(self, u, jacobian):
        """The backflow terms from scikit-fem forms (the reference of the tests)."""
        from skfem import BilinearForm, LinearForm, asm
        from skfem.helpers import dot

        fb, beta, axi = self.outflow.basis, self.problem.backflow, self.problem.axisymmetric
        w = fb.interpolate(u)

        def weight(w):
            return w.x[0] if axi else 1.0

        @LinearForm
        def res(v, w):
            un = dot(w["u"], w.n)
            return -beta * np.minimum(un, 0.0) * dot(w["u"], v) * weight(w)

        r = asm(res, fb, u=w)
        if not jacobian:
            return r, None

        @BilinearForm
        def jac(du, v, w):
            un = dot(w["u"], w.n)
            inflow = (un < 0.0).astype(float)
            return -beta * (inflow * dot(du, w.n) * dot(w["u"], v)
                            + np.minimum(un, 0.0) * dot(du, v)) * weight(w)

        return r, asm(jac, fb, u=w)

    def _dirichlet(self):
        p, bu = self.problem, self.basis_u
        x = np.zeros(self.nu + self.np_)
        fixed = []
        for tag in p.symmetry:
            self._check_vertical(tag)
            fixed.append(bu.get_dofs(tag).all("u^1"))
        # no-slip last so that walls win at corners shared with an inflow
        order = sorted(p.velocity_bc, key=lambda t: p.velocity_bc[t] is None)
        for tag in order:
            data = p.velocity_bc[tag]
            dofs = bu.get_dofs(tag)
            for comp, name in enumerate(("u^1", "u^2")):
                d = dofs.all(name)
                x[d] = 0.0 if data is None else np.asarray(data(bu.doflocs[:, d]))[comp]
                fixed.append(d)
        if p.pin_pressure:
            fixed.append(np.array([self.nu]))
        fixed = np.unique(np.concatenate(fixed)) if fixed else np.zeros(0, dtype=np.int64)
        return x, fixed

    def _check_vertical(self, tag):
        mesh = self.problem.mesh
        f = mesh.boundaries[tag]
        xs = mesh.p[0, mesh.facets[:, f]]
        if np.ptp(xs) > 1e-9 * max(1.0, float(np.ptp(mesh.p[0]))):
            raise NavierStokesError(
                f"symmetry/axis boundary '{tag}' must be a vertical line x = const "
                f"(x spans {xs.min():.3g} to {xs.max():.3g})")

    def residual_and_jacobian(self, x, viscosity, *, jacobian=True):
        """Residual (all DOFs) and, if asked, the Jacobian of the free DOFs (CSR)."""
        u, p = x[: self.nu], x[self.nu:]
        ru = viscosity * (self.K @ u) + self.assembler.convection_residual(u) + self.B.T @ p
        if self.G is not None:
            ru = ru + self.G @ u
        bf_r, bf_j = self._backflow(u, jacobian) if self.outflow is not None else (0.0, None)
        r = np.concatenate([ru + bf_r, self.B @ u])
        if not jacobian:
            return r, None
        return r, self.assembler.jacobian(u, viscosity, extra=bf_j)

    def reference_residual_and_jacobian(self, x, viscosity):
        """The same from the scikit-fem forms and sparse block algebra (full Jacobian), the
        reference the vectorised assembly is tested against."""
        import scipy.sparse as sp
        from skfem import asm

        u, p = x[: self.nu], x[self.nu:]
        w = self.basis_u.interpolate(u)
        ru = viscosity * (self.K @ u) + asm(self.res_form, self.basis_u, u=w) + self.B.T @ p
        bf_r, bf_j = self.reference_backflow(u, True) if self.outflow is not None else (0.0, None)
        A = viscosity * self.K + asm(self.jac_form, self.basis_u, u=w)
        if self.G is not None:
            ru, A = ru + self.G @ u, A + self.G
        if bf_j is not None:
            A = A + bf_j
        J = sp.bmat([[A, self.B.T], [self.B, None]], format="csr")
        return np.concatenate([ru + bf_r, self.B @ u]), J

    def stokes(self, viscosity):
        """Stokes flow: one solve with the Jacobian at u = 0 (no convection, no backflow), in
        the fixed pattern of every later Jacobian (a PARDISO analysis serves them all)."""
        x = self.x0.copy()
        u = x[: self.nu]
        ru = viscosity * (self.K @ u) + self.B.T @ x[self.nu:]
        if self.G is not None:
            ru = ru + self.G @ u
        r = np.concatenate([ru, self.B @ u])
        J = self.assembler.jacobian(np.zeros(self.nu), viscosity)
        x[self.free] = self.factor(J).solve(-r[self.free])
        return x

    def factor(self, J):
        return self.linear.factor(J)


# ---------------------------------------------------------------------------------------------
# nonlinear solve
# ---------------------------------------------------------------------------------------------


def _newton(system: _System, x, viscosity, opts: NewtonOptions, tolerance: float):
    """Damped Newton (backtracking on the residual norm) that reuses a factorised Jacobian
    while it contracts the residual by ``opts.chord_contraction`` per step (a chord step costs
    one residual and one triangular solve, about a tenth of a factorisation); a step that
    contracts less is redone with the Jacobian of the current state. Returns
    (x, iterations, factorisation), or (None, iterations, None) when the residual cannot be
    reduced (the factorisation is the last one used, for the tangent predictor). ``iterations``
    counts factorisations (the ``max_iterations`` budget); chord steps are capped at
    ``opts.chord_steps`` per factorisation."""
    free = system.free
    r, J = system.residual_and_jacobian(x, viscosity)
    lu, fresh, chord = system.factor(J), True, 0
    rnorm = float(np.linalg.norm(r[free]))
    its = 1
    while True:
        dx = np.zeros_like(x)
        dx[free] = lu.solve(-r[free])
        step = 1.0
        while True:
            trial = x + step * dx
            r_t, _ = system.residual_and_jacobian(trial, viscosity, jacobian=False)
            rn_t = float(np.linalg.norm(r_t[free]))
            if not fresh or (np.isfinite(rn_t) and (rn_t < rnorm or rn_t < 1e-14
                                                     or step < 0.1)):
                break
            step *= 0.5
        du = step * float(np.max(np.abs(dx[: system.nu])))
        scale = max(1.0, float(np.max(np.abs(x[: system.nu]))))
        if not fresh and not (np.isfinite(rn_t) and (rn_t <= opts.chord_contraction * rnorm
                                                     or du <= tolerance * scale)):
            # the old factorisation no longer contracts: Jacobian of the current state
            if its >= opts.max_iterations:
                return None, its, None
            _, J = system.residual_and_jacobian(x, viscosity)
            lu, fresh, chord = system.factor(J), True, 0
            its += 1
            continue
        logger.debug("Newton it %d%s: |du| %.3e |r| %.3e step %.3g", its,
                     "" if fresh else " (chord)", du, rn_t, step)
        if not np.isfinite(rn_t) or (step < 0.1 and rn_t > rnorm):
            return None, its, None
        x, r, rnorm = trial, r_t, rn_t
        if step == 1.0 and du <= tolerance * scale:
            return x, its, lu
        chord += 1
        fresh = False
        if step < 1.0 or chord >= opts.chord_steps:
            if its >= opts.max_iterations:
                return None, its, None
            _, J = system.residual_and_jacobian(x, viscosity)
            lu, fresh, chord = system.factor(J), True, 0
            its += 1


def solve(problem: FlowProblem, reynolds_number: float, *, options: NewtonOptions | None = None,
          where: str = "", start: tuple[float, np.ndarray] | None = None) -> FlowSolution:
    """Steady solution at ``reynolds_number``, starting from Stokes flow.

    Continuation in Re: geometric steps from ``first_reynolds`` (ratio ``growth``, shrunk on
    failure, regrown on success) with a secant predictor, damped Newton at each step.
    ``where`` is added to the convergence error message (e.g. ``"lift 0.5 mm"``).
    ``start = (re, state)``: instead of Stokes flow, the continuation starts with a Newton solve
    at ``re`` from ``state`` (DOFs of this problem's bases, e.g. the ``state`` of a
    :class:`NavierStokesConvergenceError` of the same mesh with another grad-div coefficient);
    when that solve does not converge, :class:`NavierStokesConvergenceError` with
    ``reynolds_number_reached = 0``.
    """
    opts = options or NewtonOptions()
    re_target = float(reynolds_number)
    if not (np.isfinite(re_target) and re_target > 0.0):
        raise NavierStokesError(f"Reynolds number must be positive and finite, got {re_target}")
    t0 = time.perf_counter()
    system = _System(problem, opts.linear_solver)
    try:
        total, path, states = 0, [], []
        re_now, re_first = 0.0, min(opts.first_reynolds, re_target)
        if start is None:
            x = system.stokes(1.0 / re_target)
        else:
            x, re_now, total, lu = _start(system, start, re_target, opts, where)
            states = [(re_now, x, _tangent(system, x, lu))]
            path.append(re_now)
        ratio = opts.growth
        while re_now < re_target:
            re_next = min(re_target, re_first if re_now == 0.0 else re_now * ratio)
            guess = _predict(system, states, x, re_next)
            tol = opts.tolerance if re_next == re_target else opts.step_tolerance
            x_new, its, lu = _newton(system, guess, 1.0 / re_next, opts, tol)
            total += its
            if x_new is None:
                logger.debug("continuation: failed at Re %.4g (from %.4g)", re_next, re_now)
                if re_now == 0.0:
                    re_first = re_next / opts.growth
                    if re_first < 1.0:
                        _fail(where, re_next, re_now)
                else:
                    ratio = np.sqrt(ratio)
                    if ratio < opts.min_ratio:
                        _fail(where, re_next, re_now, x)
                continue
            x, re_now = x_new, re_next
            states = [*states[-1:], (re_now, x, _tangent(system, x, lu))]
            path.append(re_now)
            ratio = min(opts.growth, ratio * ratio)
    finally:
        system.linear.close()
    return FlowSolution(problem=problem, basis_u=system.basis_u, basis_p=system.basis_p,
                        velocity=x[: system.nu], pressure=x[system.nu:],
                        reynolds_number=re_target, newton_iterations=total,
                        continuation=tuple(path), wall_time_s=time.perf_counter() - t0)


def solve_from(problem: FlowProblem, reynolds_number: float, initial,
               *, options: NewtonOptions | None = None) -> FlowSolution | None:
    """Steady solution at ``reynolds_number`` by Newton's method from a given initial state,
    without continuation in Re (``None`` when that Newton iteration does not converge; the
    caller then solves cold with :func:`solve`).

    ``initial(basis_u, basis_p)`` returns the state (velocity then pressure DOFs); its values
    on the Dirichlet DOFs are replaced by the problem's data. The converged state meets the
    same tolerance as :func:`solve` (``options.tolerance``), so it is the same discrete
    solution to that tolerance."""
    opts = options or NewtonOptions()
    t0 = time.perf_counter()
    system = _System(problem, opts.linear_solver)
    try:
        x = np.asarray(initial(system.basis_u, system.basis_p), dtype=float).copy()
        if x.shape != system.x0.shape or not np.all(np.isfinite(x)):
            return None
        x[system.fixed] = system.x0[system.fixed]
        x_new, its, _ = _newton(system, x, 1.0 / float(reynolds_number), opts, opts.tolerance)
    finally:
        system.linear.close()
    if x_new is None:
        logger.debug("warm start: Newton did not converge at Re %.4g (%d factorisations)",
                     reynolds_number, its)
        return None
    return FlowSolution(problem=problem, basis_u=system.basis_u, basis_p=system.basis_p,
                        velocity=x_new[: system.nu], pressure=x_new[system.nu:],
                        reynolds_number=float(reynolds_number), newton_iterations=its,
                        continuation=(float(reynolds_number),),
                        wall_time_s=time.perf_counter() - t0)


def _tangent(system: _System, x, lu):
    """dx/d(1/Re) at a converged state: J dx = -dr/d(1/Re) = -(K u, 0) on the free DOFs (the
    Dirichlet data do not depend on Re), with the last factorisation of the Newton solve."""
    rhs = np.zeros_like(x)
    rhs[: system.nu] = system.K @ x[: system.nu]
    t = np.zeros_like(x)
    t[system.free] = lu.solve(-rhs[system.free])
    return t


def _predict(system: _System, states, x, re_next):
    """Initial guess at ``re_next``: of the last state, its tangent (Euler) predictor linear in
    1/Re, and the secant predictor in log Re from the last two states, the one with the
    smallest residual."""
    guesses = [x]
    if states:
        re1, x1, t1 = states[-1]
        guesses.append(x1 + (1.0 / re_next - 1.0 / re1) * t1)
    if len(states) == 2:
        (re0, x0, _), (re1, x1, _) = states
        t = np.log(re_next / re1) / np.log(re1 / re0)
        guesses.append(x1 + t * (x1 - x0))
    free = system.free
    worst = [float(np.max(np.abs(system.residual_and_jacobian(g, 1.0 / re_next,
                                                              jacobian=False)[0][free])))
             for g in guesses]
    return guesses[int(np.argmin(worst))]


def _start(system: _System, start, re_target, opts: NewtonOptions, where):
    """Newton at ``start[0]`` from the state ``start[1]`` (its Dirichlet values replaced by the
    problem's): (state, Re, factorisations, last factorisation) of a continuation that starts
    there."""
    re_start, state = float(start[0]), np.asarray(start[1], dtype=float)
    if not (0.0 < re_start <= re_target) or state.shape != system.x0.shape:
        raise NavierStokesError(f"start state does not fit this problem (Re {re_start:g}, "
                                f"{state.size} values for {system.x0.size} DOFs)")
    x = state.copy()
    x[system.fixed] = system.x0[system.fixed]
    tol = opts.tolerance if re_start == re_target else opts.step_tolerance
    x_new, its, lu = _newton(system, x, 1.0 / re_start, opts, tol)
    if x_new is None:
        at = f" at {where}" if where else ""
        raise NavierStokesConvergenceError(
            f"Navier-Stokes Newton iteration did not converge{at} from the given state at "
            f"Re = {re_start:.4g}", reynolds_number_reached=0.0,
            reynolds_number_failed=re_start)
    return x_new, re_start, its, lu


def _fail(where, re_next, re_now, state=None):
    at = f" at {where}" if where else ""
    if re_now > 0.0:
        advice = (" (at small lifts: where the steady laminar branch turns back, a fold; "
                  "docs/cfd.md 'Limits'); lower [<valve>.flow] reynolds_number to at most "
                  f"{math.floor(re_now):d} for this lift, or refine the mesh")
    else:
        advice = "; no continuation step converged: refine the mesh or check the set-up"
    raise NavierStokesConvergenceError(
        f"Navier-Stokes Newton iteration did not converge{at}: stuck at Re = {re_next:.4g} "
        f"(last converged Re = {re_now:.4g}){advice}",
        reynolds_number_reached=re_now, reynolds_number_failed=re_next, state=state)


def boundary_points(mesh, tags: Sequence[str]) -> np.ndarray:
    """Unique mesh nodes (2, n) on the given boundary tags."""
    nodes = np.unique(np.concatenate([mesh.facets[:, mesh.boundaries[t]].ravel() for t in tags]))
    return mesh.p[:, nodes]
