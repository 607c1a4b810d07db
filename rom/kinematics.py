"""Exact crank-slider kinematics of the piston.

Crank angle ``theta`` [rad] is 0 at top dead centre (TDC) and increases with rotation.
Piston displacement from TDC, crank radius ``r``, rod ``l``, ``lam = r / l``:

    s(theta) = r (1 - cos theta) + l (1 - sqrt(1 - lam^2 sin^2 theta))

and ``V = V_c + A_p s``;
``ds/dtheta = r sin theta (1 + lam cos theta / sqrt(1 - lam^2 sin^2 theta))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Kinematics:
    """Single-cylinder crank-slider geometry (SI)."""

    bore_m: float
    stroke_m: float
    connecting_rod_m: float
    clearance_volume_m3: float

    @cached_property
    def piston_area_m2(self) -> float:
        return float(np.pi * self.bore_m**2 / 4)

    @cached_property
    def swept_volume_m3(self) -> float:
        return self.piston_area_m2 * self.stroke_m

    @cached_property
    def clearance_ratio(self) -> float:
        return self.clearance_volume_m3 / self.swept_volume_m3

    def displacement_m(self, theta_rad):
        r, rod = self.stroke_m / 2, self.connecting_rod_m
        s2 = (r / rod * np.sin(theta_rad)) ** 2
        return r * (1 - np.cos(theta_rad)) + rod * (1 - np.sqrt(1 - s2))

    def volume_m3(self, theta_rad):
        return self.clearance_volume_m3 + self.piston_area_m2 * self.displacement_m(theta_rad)

    def dvolume_dtheta_m3(self, theta_rad):
        r, lam = self.stroke_m / 2, self.stroke_m / 2 / self.connecting_rod_m
        root = np.sqrt(1 - (lam * np.sin(theta_rad)) ** 2)
        return self.piston_area_m2 * r * np.sin(theta_rad) * (1 + lam * np.cos(theta_rad) / root)
