"""Result objects of the plate FEM: the mode table of docs/interfaces.md and the bending fields.

Everything here is plain data (floats, strings, numpy arrays), so a :class:`StructuralModel`
pickles and hashes cheaply; the scikit-fem basis needed for evaluating fields at arbitrary
points is rebuilt on demand from the stored mesh (see :mod:`fem.fields`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: the static port contribution |phi gamma| / omega^2 a mode needs, relative to the largest,
#: to enter a port-driven valve model (docs/interfaces.md, mode table)
PORT_CONTRIBUTION_RTOL = 0.01

MODE_TYPES = ("bending", "torsion", "other")


@dataclass(frozen=True)
class Mode:
    """One mass-normalised plate mode referred to the port (docs/interfaces.md, mode table).

    ``phi_port`` [kg^-1/2] is the mode at the port centre (>= 0; exactly 0 where the mode has a
    nodal line through the port centre, e.g. torsion of a symmetric reed), ``gamma_port``
    [m^2 kg^-1/2] its integral over the meshed port disk of area ``port_area_m2``.
    """

    frequency_hz: float
    phi_port: float
    gamma_port: float
    mode_type: str
    port_area_m2: float | None = None

    @property
    def angular_frequency_rad_s(self) -> float:
        return 2.0 * math.pi * self.frequency_hz

    @property
    def modal_mass_kg(self) -> float | None:
        """Mass referred to the port centre, ``1 / phi_port^2`` (None if phi_port is 0)."""
        return None if self.phi_port == 0.0 else 1.0 / self.phi_port**2

    @property
    def modal_stiffness_n_per_m(self) -> float | None:
        """``omega^2 m`` referred to the port centre (None if phi_port is 0)."""
        m = self.modal_mass_kg
        return None if m is None else self.angular_frequency_rad_s**2 * m

    @property
    def eta_port(self) -> float | None:
        """Port-mean over centre value of the mode, ``gamma / (A_port phi)``."""
        if self.phi_port == 0.0 or not self.port_area_m2:
            return None
        return self.gamma_port / (self.port_area_m2 * self.phi_port)

    @property
    def static_port_contribution(self) -> float:
        """``|phi_port gamma_port| / omega^2``: static port lift per unit port pressure [m/Pa]."""
        return abs(self.phi_port * self.gamma_port) / self.angular_frequency_rad_s**2


@dataclass(frozen=True)
class StressPeak:
    """Largest surface von Mises bending stress and where it occurs."""

    von_mises_pa: float
    location_m: tuple[float, float]
    time_index: int | None = None


@dataclass(frozen=True)
class StructuralModel:
    """Modes and static stiffness of a reed plate, referred to the port centre."""

    modes: tuple[Mode, ...]
    port_area_m2: float
    static_stiffness_point_n_per_m: float
    static_stiffness_port_n_per_m: float
    total_mass_kg: float
    element: str
    ndofs: int
    port_center_m: tuple[float, float]
    fields: object = field(repr=False, compare=False)  # fem.fields.PlateFields

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.array([m.frequency_hz for m in self.modes])

    def port_mode_indices(self, n: int | None = None) -> tuple[int, ...]:
        """Indices of the modes entering a port-driven model (first ``n`` of them)."""
        contrib = np.array([m.static_port_contribution for m in self.modes])
        if contrib.max(initial=0.0) <= 0.0:
            return ()
        keep = np.flatnonzero(contrib > PORT_CONTRIBUTION_RTOL * contrib.max())
        return tuple(int(i) for i in keep[: (None if n is None else n)])

    def port_modes(self, n: int | None = None) -> tuple[Mode, ...]:
        """The modes that enter a port-driven model (static port contribution above 1 % of the
        largest, docs/interfaces.md), the first ``n`` of them."""
        return tuple(self.modes[i] for i in self.port_mode_indices(n))

    # --- stress and strain (delegated to the stored fields) ---------------------------------
    def static_stress(self, lift_m: float, *, load: str = "port") -> StressPeak:
        """Peak surface von Mises stress for a static lift at the port centre.

        ``load="port"``: uniform pressure on the port disk (the physical load; default);
        ``load="point"``: point force at the port centre (its stress is singular under the
        load, so the peak there grows with mesh refinement).
        """
        return self.fields.static_stress(lift_m, load=load)

    def modal_stress(self, modal_coordinates, mode_indices=None) -> StressPeak:
        """Peak surface von Mises stress over a history of modal coordinates.

        ``modal_coordinates``: (n_modes_used,) or (n_times, n_modes_used) [m kg^1/2], for the
        modes ``mode_indices`` (default: the first n_modes_used modes).
        """
        return self.fields.modal_stress(modal_coordinates, mode_indices)

    def surface_strain(self, point_m, angle_rad: float = 0.0, *, surface: str = "seat"):
        """Normal strain at a gauge point along direction ``angle_rad`` from the reed axis.

        Returns ``(per_mode, per_lift_port, per_lift_point)``: strain per unit modal
        coordinate of each mode [1/(m kg^1/2)], and per metre of static lift at the port
        (port-pressure and point-force loads) [1/m]. ``surface``: "seat" (the face toward
        the port, z = -h/2) or "stop" (the other face). Divide a measured static strain by
        ``per_lift_port`` to get the lift.
        """
        return self.fields.surface_strain(point_m, angle_rad, surface=surface)

    def to_dict(self) -> dict:
        """The mode table and static values as plain JSON-ready data."""
        ms = self.modes
        return {
            "element": self.element,
            "ndofs": self.ndofs,
            "frequencies_hz": [m.frequency_hz for m in ms],
            "mode_types": [m.mode_type for m in ms],
            "phi_port": [m.phi_port for m in ms],
            "gamma_port": [m.gamma_port for m in ms],
            "eta_port": [m.eta_port for m in ms],
            "modal_mass_kg": [m.modal_mass_kg for m in ms],
            "modal_stiffness_n_per_m": [m.modal_stiffness_n_per_m for m in ms],
            "port_modes": list(self.port_mode_indices()),
            "port_area_m2": self.port_area_m2,
            "port_center_m": list(self.port_center_m),
            "static_stiffness_point_n_per_m": self.static_stiffness_point_n_per_m,
            "static_stiffness_port_n_per_m": self.static_stiffness_port_n_per_m,
            "total_mass_kg": self.total_mass_kg,
        }
