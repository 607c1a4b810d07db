"""Modes and static stiffness of a clamped Kirchhoff plate (the reed), referred to the port.

Entry points: :func:`solve_plate` (a plain scikit-fem ``MeshTri`` in metres plus tags) and
:func:`solve_modes` (a ``geometry.ReedMesh``). The generalised eigenproblem
``K phi = omega^2 M phi`` is solved by shift-invert Lanczos (``scipy.sparse.linalg.eigsh``,
shift 0) with one sparse LU factorisation of ``K``, which also gives the static solutions.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from fem.assembly import assemble_plate, facets_from_edges, locate_or_raise, scaled_mesh
from fem.classify import classify
from fem.elements import get_element
from fem.errors import FEMError
from fem.fields import PlateFields
from fem.locate import locate, point_operators
from fem.model import Mode, StructuralModel

logger = logging.getLogger(__name__)

#: |phi_port| below this fraction of the mode's largest vertex value counts as 0 (a nodal line
#: through the port centre): such a mode has no port mass, stiffness or eta
PHI_PORT_ZERO_RTOL = 1e-3

#: fill-reducing column ordering of the sparse LU of the stiffness matrix
LU_ORDERING = "COLAMD"


@dataclass(frozen=True)
class PlateMaterial:
    """Isotropic plate: thickness and elastic and inertial constants (SI)."""

    thickness_m: float
    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float

    def __post_init__(self):
        for name in ("thickness_m", "youngs_modulus_pa", "density_kg_m3"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise FEMError(f"{name}: expected a finite number > 0, got {value!r}")
        nu = self.poisson_ratio
        if not (isinstance(nu, int | float) and 0.0 <= nu < 0.5):
            raise FEMError(f"poisson_ratio: expected a number in [0, 0.5), got {nu!r}")

    @property
    def bending_stiffness_n_m(self) -> float:
        """``D = E h^3 / (12 (1 - nu^2))``."""
        return self.youngs_modulus_pa * self.thickness_m**3 / (12.0 * (1.0 - self.poisson_ratio**2))

    @property
    def mass_per_area_kg_m2(self) -> float:
        return self.density_kg_m3 * self.thickness_m


def _check_modes(n_modes) -> int:
    if isinstance(n_modes, bool) or not isinstance(n_modes, int | np.integer) or n_modes < 1:
        raise FEMError(f"n_modes: expected an integer >= 1, got {n_modes!r}")
    return int(n_modes)


def solve_modes(mesh, *, youngs_modulus_pa: float, poisson_ratio: float, density_kg_m3: float,
                n_modes: int = 6, element: str = "morley") -> StructuralModel:
    """Solve a ``geometry.ReedMesh``: clamp from its clamp edges, port from its first port."""
    geometry = mesh.geometry
    if not getattr(geometry, "ports", None):
        raise FEMError("mesh.geometry.ports: the reed has no port to refer the modes to")
    port = geometry.ports[0]
    if len(mesh.clamp_edges) == 0:
        raise FEMError("mesh.clamp_edges: the reed mesh has no clamp tag")
    triangles = np.asarray(mesh.triangles)[:, :3]
    n_vertices = int(triangles.max()) + 1  # vertices come first; order-2 mid-nodes are unused
    skmesh = scaled_mesh(np.asarray(mesh.points_m)[:n_vertices], triangles, 1.0)
    clamp = facets_from_edges(skmesh, np.asarray(mesh.clamp_edges))
    center = np.asarray(port.center_m, dtype=float)
    node = getattr(mesh, "port_center_node", None)
    if node is not None:
        at = np.asarray(mesh.points_m)[int(node), :2]
        if not np.allclose(at, center, rtol=0, atol=1e-9 * np.ptp(skmesh.p, axis=1).max()):
            raise FEMError(f"mesh.port_center_node {node} at {at} is not at the port centre "
                           f"{tuple(center)}")
        center = at
    material = PlateMaterial(geometry.thickness_m, youngs_modulus_pa, poisson_ratio, density_kg_m3)
    return solve_plate(skmesh, clamp_facets=clamp, port_center_m=tuple(center),
                       port_elements=np.asarray(mesh.port_triangles), material=material,
                       n_modes=n_modes, element=element)


def solve_plate(mesh, *, clamp_facets, port_center_m, port_elements, material: PlateMaterial,
                n_modes: int = 6, element: str = "morley") -> StructuralModel:
    """Modes, port referral, static stiffness and bending fields of a clamped plate.

    ``mesh``: scikit-fem ``MeshTri`` in metres; ``clamp_facets``: indices of clamped facets;
    ``port_center_m``: the point where lift is measured; ``port_elements``: indices of the
    triangles of the port disk (the pressure load and ``gamma_port``).
    """
    n_modes = _check_modes(n_modes)
    spec = get_element(element)
    clamp_facets = np.unique(np.asarray(clamp_facets, dtype=np.int64))
    port_elements = np.unique(np.asarray(port_elements, dtype=np.int64))
    _check_tags(mesh, clamp_facets, port_elements)
    scale = float(np.ptp(mesh.p, axis=1).max())
    ms = scaled_mesh(mesh.p.T, mesh.t.T, scale)
    system = assemble_plate(ms, spec.factory(), material.poisson_ratio, port_elements,
                            spec.intorder)
    center = np.asarray(port_center_m, dtype=float).reshape(2, 1)
    cells = locate_or_raise(ms, center / scale, "port centre", center)
    probe = point_operators(system.element, ms, system.dofs, center / scale, cells)[0]
    T, fixed = spec.clamp(ms, system.dofs, clamp_facets)
    free = np.setdiff1d(np.arange(system.N), fixed)
    if free.size <= n_modes + 1:
        raise FEMError(f"n_modes: {n_modes} modes need a finer mesh ({free.size} free dofs)")
    Tf = T[:, free].tocsc()
    return _solve(scale, spec, system, Tf, probe, material, n_modes, center[:, 0])


def _check_tags(mesh, clamp_facets, port_elements):
    if clamp_facets.size == 0:
        raise FEMError("clamp: no clamped facets (the mesh has no clamp tag)")
    nf, nt = mesh.facets.shape[1], mesh.t.shape[1]
    if clamp_facets.min() < 0 or clamp_facets.max() >= nf:
        raise FEMError(f"clamp: facet indices must be in [0, {nf}), got "
                       f"{clamp_facets.min()}..{clamp_facets.max()}")
    if port_elements.size == 0:
        raise FEMError("port: no port elements (the mesh has no port tag)")
    if port_elements.min() < 0 or port_elements.max() >= nt:
        raise FEMError(f"port: element indices must be in [0, {nt}), got "
                       f"{port_elements.min()}..{port_elements.max()}")


def _eigen(Kr, Mr, n_modes):
    from scipy.sparse.linalg import LinearOperator, eigsh, splu

    lu = splu(Kr.tocsc(), permc_spec=LU_ORDERING)
    op = LinearOperator(Kr.shape, matvec=lu.solve, dtype=float)
    # a fixed start vector: ARPACK's default is random, and the same reed must give the same
    # numbers run after run (cached results are keyed on inputs, not on luck)
    v0 = np.random.default_rng(20120716).standard_normal(Kr.shape[0])
    lam, vec = eigsh(Kr, k=n_modes, M=Mr, sigma=0.0, which="LM", OPinv=op, v0=v0)
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    vec /= np.sqrt(np.einsum("ij,ij->j", vec, Mr @ vec))
    return lam, vec, lu


def _solve(scale, spec, system, Tf, probe, material, n_modes, center):
    Kr = (Tf.T @ system.stiffness @ Tf).tocsc()
    Mr = (Tf.T @ system.mass @ Tf).tocsc()
    lam, vec, lu = _eigen(Kr, Mr, n_modes)
    D, mu = material.bending_stiffness_n_m, material.mass_per_area_kg_m2
    omega = np.sqrt(np.maximum(lam, 0.0) * D / (mu * scale**4))
    phi = (Tf @ vec) / math.sqrt(mu * scale**2)  # mass-normalised, physical [kg^-1/2]
    phi_port = np.asarray(probe @ phi).ravel()
    g = system.port_load * scale**2  # int_port v dA [m^2]
    vmax = np.abs(phi[system.dofs.nodal_dofs[0]]).max(axis=0)
    zero = np.abs(phi_port) < PHI_PORT_ZERO_RTOL * vmax
    gamma_raw = g @ phi
    sign = np.where(zero, np.where(gamma_raw < 0, -1.0, 1.0), np.sign(phi_port))
    phi, phi_port, gamma = phi * sign, np.where(zero, 0.0, phi_port * sign), gamma_raw * sign
    area = system.port_area * scale**2
    static, k_point, k_port = _statics(Tf, lu, probe, g, area, scale, D)
    types = _mode_types(system, phi, center / scale)
    modes = tuple(
        Mode(float(w / (2 * math.pi)), float(pp), float(gg), t, area)
        for w, pp, gg, t in zip(omega, phi_port, gamma, types, strict=True)
    )
    fields = _fields(system, scale, spec, phi, static, material)
    ones = system.unit_field()
    total_mass = mu * scale**2 * float(ones @ (system.mass @ ones))
    logger.info("plate %s: %d free dofs, f = %s Hz", spec.name, Kr.shape[0],
                np.array2string(omega / (2 * math.pi), precision=1))
    return StructuralModel(modes, area, k_point, k_port, total_mass, spec.name, int(Kr.shape[0]),
                           (float(center[0]), float(center[1])), fields)


def _statics(Tf, lu, probe, g, port_area, scale, D):
    """Point force (1 N) and port pressure (1 Pa) solutions, returned per metre of lift."""
    # physical K = D K' / L^2 on the scaled dofs; a 1 N point force has load vector probe^T
    f_point = np.asarray(probe.todense()).ravel()
    u_point = Tf @ lu.solve(Tf.T @ f_point) * scale**2 / D
    u_port = Tf @ lu.solve(Tf.T @ g) * scale**2 / D
    lift_point = float(f_point @ u_point)
    lift_port = float(f_point @ u_port)
    if lift_point <= 0 or lift_port <= 0:
        raise FEMError("clamp: the static lift at the port is not positive; is the plate clamped?")
    static = np.column_stack([u_port / lift_port, u_point / lift_point])
    return static, 1.0 / lift_point, port_area / lift_port


def _mode_types(system, phi, center):
    ms = system.mesh
    values = phi[system.dofs.nodal_dofs[0]]
    weights = np.bincount(ms.t.ravel(), np.repeat(system.areas / 3.0, 3), ms.p.shape[1])
    mirror = np.array([ms.p[0], 2.0 * center[1] - ms.p[1]])
    cells = locate(ms.p, ms.t, mirror)
    mirrored = np.full_like(values, np.nan)
    inside = cells >= 0
    if inside.any():
        op = point_operators(system.element, ms, system.dofs, mirror[:, inside], cells[inside])[0]
        mirrored[inside] = op @ phi
    return classify(ms.p[0], values, mirrored, weights)


def sample_curvature(element, mesh, dofs, X, fields: np.ndarray) -> np.ndarray:
    """Curvatures (n_fields, 3, e * q) of dof vectors ``fields`` (N, n) at reference points X."""
    _, _, hess = element.evaluate(mesh, X)  # (2, 2, nb, e, q)
    local = fields[dofs.element_dofs]  # (nb, e, n)
    out = [np.einsum("beq,ben->neq", hess[a, b], local) for a, b in ((0, 0), (1, 1), (0, 1))]
    n = fields.shape[1]
    return np.stack(out, axis=1).reshape(n, 3, -1)


def _fields(system, scale, spec, phi, static, material):
    ms, X = system.mesh, spec.stress_points
    curv = sample_curvature(system.element, ms, system.dofs, X, np.hstack([phi, static]))
    curv /= scale**2
    v = ms.p[:, ms.t]  # (2, 3, e)
    pts = (v[:, 0, :, None] + (v[:, 1] - v[:, 0])[:, :, None] * X[0]
           + (v[:, 2] - v[:, 0])[:, :, None] * X[1]).reshape(2, -1).T * scale
    n = phi.shape[1]
    return PlateFields(
        points_m=ms.p.T * scale, triangles=ms.t.T.copy(), element=spec.name,
        length_scale_m=scale, thickness_m=material.thickness_m,
        youngs_modulus_pa=material.youngs_modulus_pa, poisson_ratio=material.poisson_ratio,
        mode_dofs=phi, static_dofs=static, sample_points_m=pts,
        modal_curvature=curv[:n], static_curvature=curv[n:],
    )
