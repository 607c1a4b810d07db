"""Surface bending stress and strain of the plate, per mode and per static lift.

Kirchhoff plate, ``z`` along the lift (away from the seat), surface ``z = +-h/2``:
strain ``eps_ij = -z w_,ij``; plane stress ``sigma_xx = -z E/(1-nu^2) (w_xx + nu w_yy)``,
``sigma_yy = -z E/(1-nu^2) (w_yy + nu w_xx)``, ``tau_xy = -z E/(1+nu) w_xy``; von Mises
``sqrt(sxx^2 - sxx syy + syy^2 + 3 txy^2)`` (the same on both faces).

Curvatures are sampled once per element at fixed reference points (the centroid for Morley,
whose curvature is constant per triangle; vertices, edge midpoints and centroid for Argyris),
so the peak at a clamp edge is seen.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fem.errors import FEMError
from fem.model import StressPeak

_CHUNK = 64  # time steps per chunk when sweeping a modal history


def von_mises_pa(curv: np.ndarray, *, thickness_m: float, youngs_modulus_pa: float,
                 poisson_ratio: float) -> np.ndarray:
    """Surface von Mises stress from curvatures ``curv[..., 0:3, :] = (w_xx, w_yy, w_xy)``."""
    kxx, kyy, kxy = curv[..., 0, :], curv[..., 1, :], curv[..., 2, :]
    z = 0.5 * thickness_m
    s = youngs_modulus_pa * z / (1.0 - poisson_ratio**2)
    sxx = s * (kxx + poisson_ratio * kyy)
    syy = s * (kyy + poisson_ratio * kxx)
    txy = youngs_modulus_pa * z / (1.0 + poisson_ratio) * kxy
    return np.sqrt(sxx**2 - sxx * syy + syy**2 + 3.0 * txy**2)


@dataclass(frozen=True, eq=False)
class PlateFields:
    """Stored mesh, dof vectors and sampled curvatures of a solved plate (picklable).

    Dof vectors live on the mesh scaled by ``length_scale_m`` (coordinates / L), in physical
    amplitude units: ``w(x) = u(x / L)``, so ``w_,ij = u_,ij / L^2``.
    """

    points_m: np.ndarray  # (nv, 2)
    triangles: np.ndarray  # (nt, 3)
    element: str
    length_scale_m: float
    thickness_m: float
    youngs_modulus_pa: float
    poisson_ratio: float
    mode_dofs: np.ndarray  # (N, n_modes), mass-normalised modes [kg^-1/2]
    static_dofs: np.ndarray  # (N, 2): port-pressure and point-force solutions per metre lift
    sample_points_m: np.ndarray  # (P, 2)
    modal_curvature: np.ndarray  # (n_modes, 3, P) [1/(m^2 kg^1/2)] per unit modal coordinate
    static_curvature: np.ndarray  # (2, 3, P) [1/m^2] per metre lift: port, point load
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_cache"] = {}
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    def _vm(self, curv):
        return von_mises_pa(curv, thickness_m=self.thickness_m,
                            youngs_modulus_pa=self.youngs_modulus_pa,
                            poisson_ratio=self.poisson_ratio)

    def _peak(self, vm: np.ndarray, scale: float = 1.0, time_index=None) -> StressPeak:
        j = int(np.argmax(vm))
        x, y = self.sample_points_m[j]
        return StressPeak(float(vm[j] * scale), (float(x), float(y)), time_index)

    def static_stress(self, lift_m: float, *, load: str = "port") -> StressPeak:
        loads = {"port": 0, "point": 1}
        if load not in loads:
            raise FEMError(f"load: expected 'port' or 'point', got {load!r}")
        return self._peak(self._vm(self.static_curvature[loads[load]]), abs(float(lift_m)))

    def modal_stress(self, q, mode_indices=None) -> StressPeak:
        q = np.atleast_2d(np.asarray(q, dtype=float))
        idx = np.arange(q.shape[1]) if mode_indices is None else np.asarray(mode_indices)
        if idx.size != q.shape[1] or (idx.size and idx.max() >= self.modal_curvature.shape[0]):
            raise FEMError(
                f"modal coordinates: {q.shape[1]} columns for modes {idx.tolist()}, but the "
                f"model has {self.modal_curvature.shape[0]} modes"
            )
        basis = self.modal_curvature[idx].reshape(idx.size, -1)
        best = (-1.0, 0, 0)
        for start in range(0, q.shape[0], _CHUNK):
            curv = (q[start:start + _CHUNK] @ basis).reshape(-1, 3, basis.shape[1] // 3)
            vm = self._vm(curv)
            k = np.unravel_index(int(np.argmax(vm)), vm.shape)
            if vm[k] > best[0]:
                best = (float(vm[k]), start + int(k[0]), int(k[1]))
        x, y = self.sample_points_m[best[2]]
        return StressPeak(best[0], (float(x), float(y)), best[1])

    def _system(self):
        """Scaled mesh, element and dofs, rebuilt on first use (not pickled)."""
        if "system" not in self._cache:
            from skfem.assembly import Dofs

            from fem.assembly import scaled_mesh
            from fem.elements import get_element

            mesh = scaled_mesh(self.points_m, self.triangles, self.length_scale_m)
            element = get_element(self.element).factory()
            self._cache["system"] = (mesh, element, Dofs(mesh, element))
        return self._cache["system"]

    def curvature_at(self, points_m) -> np.ndarray:
        """Curvatures (n_modes + 2, 3, n) at points: modes, then port and point static loads."""
        from fem.assembly import locate_or_raise
        from fem.locate import point_operators

        mesh, element, dofs = self._system()
        x = np.atleast_2d(np.asarray(points_m, dtype=float)).reshape(-1, 2).T
        xs = x / self.length_scale_m
        cells = locate_or_raise(mesh, xs, "gauge point", x)
        _, pxx, pyy, pxy = point_operators(element, mesh, dofs, xs, cells)
        fields = np.hstack([self.mode_dofs, self.static_dofs])
        curv = np.stack([pxx @ fields, pyy @ fields, pxy @ fields])  # (3, n, nf)
        return np.transpose(curv, (2, 0, 1)) / self.length_scale_m**2

    def surface_strain(self, point_m, angle_rad: float = 0.0, *, surface: str = "seat"):
        sides = {"seat": -1.0, "stop": 1.0}
        if surface not in sides:
            raise FEMError(f"surface: expected 'seat' or 'stop', got {surface!r}")
        z = sides[surface] * 0.5 * self.thickness_m
        c, s = np.cos(angle_rad), np.sin(angle_rad)
        k = self.curvature_at(point_m)[:, :, 0]
        eps = -z * (k[:, 0] * c * c + k[:, 1] * s * s + 2.0 * k[:, 2] * c * s)
        n = self.mode_dofs.shape[1]
        return eps[:n], float(eps[n]), float(eps[n + 1])
