"""Post-processing of a Navier-Stokes solution (non-dimensional): the pressures that define dp0
(developed passage extrapolated to the seat plane, upstream plenum total pressure, outlet mean)
and the reed forces (reed-face pressure, pressure + shear, momentum balance). Used by
:mod:`cfd.navier_stokes`; every function takes a :class:`~cfd.navier_stokes_solver.FlowSolution`.
"""

from __future__ import annotations

import numpy as np

from cfd.navier_stokes_solver import FlowSolution, NavierStokesError

#: developed part of the port passage starts this many port diameters upstream of the seat
DEVELOPED_FROM_SEAT = 1.0


def _inlet_geometry(mesh, axisymmetric):
    """Half width a (nondim) and z of the inlet edge."""
    f = mesh.boundaries["inlet"]
    pts = mesh.p[:, mesh.facets[:, f].ravel()]
    if np.ptp(pts[1]) > 1e-9:
        raise NavierStokesError("the inlet edge must be horizontal (z = const, across the port)")
    if abs(pts[0].min()) > 1e-9:
        raise NavierStokesError("the inlet edge must start on the symmetry line / axis (x = 0)")
    return float(pts[0].max()), float(pts[1].min())


def seat_plane_pressure(sol: FlowSolution, *, reynolds_number: float) -> float:
    """Section-mean pressure of the developed passage flow extrapolated to z = 0."""
    mesh = sol.problem.mesh
    axi = sol.problem.axisymmetric
    a, z_in = _inlet_geometry(mesh, axi)
    z_top = -DEVELOPED_FROM_SEAT
    if z_in > z_top - 0.5:
        raise NavierStokesError(
            f"port passage too short: {-z_in:.3g} d, needs at least {-z_top + 0.5:.3g} d "
            "(INTERFACES: at least 3 port diameters)")
    gradient = (32.0 if axi else 12.0 / 0.25) / reynolds_number  # -dp/dz, d_2D = d / 2
    xg, wg = np.polynomial.legendre.leggauss(8)
    x = 0.5 * a * (xg + 1.0)
    w = 0.5 * a * wg * (x if axi else 1.0)
    zs = np.linspace(z_in + 0.05, z_top, 9)
    X, Z = np.meshgrid(x, zs)
    p = sol.pressure_at(np.vstack([X.ravel(), Z.ravel()])).reshape(X.shape)
    return float(np.mean((p + gradient * Z) @ w / w.sum()))


def plenum_total_pressure(sol: FlowSolution) -> float:
    """Upstream plenum total pressure: the energy-flux mean of ``p + |u|^2 / 2`` over the
    inlet (the plenum's far boundary), ``int (p + |u|^2/2) (-u.n) / int (-u.n)``."""
    from skfem import Functional

    fbu = _facet_basis(sol, ("inlet",), "u")
    fbp = fbu.with_element(sol.basis_p.elem)
    axi = sol.problem.axisymmetric

    def flux(w):
        u = w["u"]
        return -(u[0] * w.n[0] + u[1] * w.n[1]) * (w.x[0] if axi else 1.0)

    def energy(w):
        u = w["u"]
        return (w["p"] + 0.5 * (u[0] ** 2 + u[1] ** 2)) * flux(w)

    fields = dict(u=fbu.interpolate(sol.velocity), p=fbp.interpolate(sol.pressure))
    return float(Functional(energy).assemble(fbu, **fields)
                 / Functional(flux).assemble(fbu, **fields))


def _facet_basis(sol, tags, element="u"):
    from skfem import FacetBasis

    mesh = sol.problem.mesh
    facets = np.concatenate([mesh.boundaries[t] for t in tags if t in mesh.boundaries])
    base = sol.basis_u if element == "u" else sol.basis_p
    return FacetBasis(mesh, base.elem, facets=facets, intorder=5)


def outlet_pressure(sol: FlowSolution) -> float:
    """Mean pressure on the outlet (length- or area-weighted)."""
    from skfem import Functional

    fb = _facet_basis(sol, ("outlet",), "p")
    weight = (lambda w: w.x[0]) if sol.problem.axisymmetric else (lambda w: 1.0 + 0.0 * w.x[0])
    num = Functional(lambda w: w["p"] * weight(w)).assemble(fb, p=fb.interpolate(sol.pressure))
    den = Functional(lambda w: weight(w)).assemble(fb)
    return float(num / den)


def _traction_z(sol, tags, p_ref, *, face_only=False, pressure_only=False, flux=False):
    """Integral over ``tags`` of the z-component of the force the fluid exerts on the boundary,
    (p - p_ref) n_z - nu (grad u n)_z, optionally only where n_z > 0.5 (the face toward the
    port) and optionally minus the momentum flux u_z (u . n). Per radian for axisymmetric."""
    from skfem import Functional

    fbu = _facet_basis(sol, tags, "u")
    fbp = fbu.with_element(sol.basis_p.elem)
    nu = 1.0 / sol.reynolds_number
    axi = sol.problem.axisymmetric

    def form(w):
        n = w.n
        u, p = w["u"], w["p"]
        t = (p - p_ref) * n[1]
        if not pressure_only:
            t = t - nu * (u.grad[1, 0] * n[0] + u.grad[1, 1] * n[1])
        if flux:
            t = t + u[1] * (u[0] * n[0] + u[1] * n[1])
        if face_only:
            t = t * (n[1] > 0.5)
        return t * (w.x[0] if axi else 1.0)

    return float(Functional(form).assemble(fbu, u=fbu.interpolate(sol.velocity),
                                           p=fbp.interpolate(sol.pressure)))


def reed_forces(sol: FlowSolution, p_ref: float) -> dict[str, float]:
    """Non-dimensional reed forces (per unit depth of the half section or per radian).

    ``face``: pressure over the reed face toward the port (the table's definition);
    ``total``: pressure + shear over every reed edge; ``momentum``: the same from the momentum
    balance over all the other boundaries."""
    tags = set(sol.problem.mesh.boundaries)
    others = [t for t in tags if t != "reed"]
    return {
        "face": _traction_z(sol, ("reed",), p_ref, face_only=True, pressure_only=True),
        "total": _traction_z(sol, ("reed",), p_ref),
        "momentum": -_traction_z(sol, others, p_ref, flux=True),
    }
