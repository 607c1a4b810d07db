"""Shared set-up of the navier_stokes tests: the default suction valve's section and the
coarse mesh the quick tests use."""

from __future__ import annotations

from cfd.navier_stokes import MeshSettings
from geometry.sections import flow_section

D, W, S = 6.5e-3, 9e-3, 5e-4  # the default suction valve: port, reed width, land
COARSE = MeshSettings(resolution=0.5)


def suction_section(kind, lift_over_d, *, land=S, width=W):
    """The default suction valve's ``kind`` section at lift ``lift_over_d`` port diameters."""
    return flow_section(kind, lift_m=lift_over_d * D, port_diameter_m=D, reed_width_m=width,
                        seat_land_width_m=land)
