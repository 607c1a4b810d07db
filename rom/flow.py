"""Effective flow and force areas against lift (the flow table of docs/interfaces.md).

The cycle takes any table with ``lift_m``, ``effective_flow_area_m2`` and
``effective_force_area_m2`` (a :class:`ValveFlow`, or the flow stage's ``FlowTable``:
:func:`as_valve_flow` accepts either). Tables are interpolated monotonically (PCHIP) and
clamped to their range; the forward table also serves reverse flow (an assumption).

The "analytic" table is the textbook model of a reed over a round port:

* flow: the curtain ``pi d x`` with the sharp-edge contraction ``Cc = pi / (pi + 2)``
  (Kirchhoff's free jet) in series with the port itself (lossless, ``Cd_port = 1``):
  ``1 / A_ef^2 = 1 / (Cc pi d x)^2 + 1 / A_port^2`` (e.g. Soedel, *Design and Mechanics of
  Compressor Valves*, 1984; the series rule of orifices);
* force: stagnant gas on the port area at small lift plus the momentum of the port jet
  turned by the reed: ``A_fe = A_port (1 + (A_ef / A_port)^2)``, which runs from ``A_port``
  at lift 0 to ``2 A_port`` at large lift (the limits of docs/interfaces.md for a wide reed).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from rom.errors import ModelError

CONTRACTION_SHARP_EDGE = np.pi / (np.pi + 2.0)


@dataclass(frozen=True)
class ValveFlow:
    """Flow table of one valve, 3D SI units; lift 0 first."""

    lift_m: np.ndarray
    effective_flow_area_m2: np.ndarray
    effective_force_area_m2: np.ndarray
    port_area_m2: float
    backend: str = "analytic"
    section: str = "axisymmetric"
    reynolds_number: float | None = None

    def __post_init__(self):
        x = np.asarray(self.lift_m, float)
        if x.ndim != 1 or x.size < 2 or np.any(np.diff(x) <= 0) or x[0] < 0:
            raise ModelError("flow table lift_m: expected >= 2 increasing lifts from 0")
        for name in ("effective_flow_area_m2", "effective_force_area_m2"):
            a = np.asarray(getattr(self, name), float)
            if a.shape != x.shape or not np.all(np.isfinite(a)) or np.any(a < 0):
                raise ModelError(f"flow table {name}: expected {x.size} finite values >= 0")

    @cached_property
    def hermite_table(self) -> np.ndarray:
        """(n, 5): lift, A_ef, dA_ef/dx, A_fe, dA_fe/dx with PCHIP slopes."""
        x = np.asarray(self.lift_m, float)
        aef = np.asarray(self.effective_flow_area_m2, float)
        afe = np.asarray(self.effective_force_area_m2, float)
        return np.column_stack([x, aef, pchip_slopes(x, aef), afe, pchip_slopes(x, afe)])

    def flow_area(self, lift_m):
        return _hermite_eval(self.hermite_table, lift_m, 1)

    def force_area(self, lift_m):
        return _hermite_eval(self.hermite_table, lift_m, 3)


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fritsch-Carlson monotone slopes (as scipy's PchipInterpolator), numpy only."""
    h = np.diff(x)
    delta = np.diff(y) / h
    d = np.zeros_like(y)
    if x.size == 2:
        return np.full_like(y, delta[0])
    w1 = 2 * h[1:] + h[:-1]
    w2 = h[1:] + 2 * h[:-1]
    same = (delta[:-1] * delta[1:]) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        hm = (w1 + w2) / (w1 / delta[:-1] + w2 / delta[1:])
    d[1:-1] = np.where(same, hm, 0.0)
    d[0] = _edge_slope(h[0], h[1], delta[0], delta[1])
    d[-1] = _edge_slope(h[-1], h[-2], delta[-1], delta[-2])
    return d


def _edge_slope(h0, h1, m0, m1):
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > abs(3 * m0):
        return 3 * m0
    return d


def _hermite_eval(tbl, xq, col):
    x = tbl[:, 0]
    xq = np.clip(np.asarray(xq, float), x[0], x[-1])
    i = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.size - 2)
    h = x[i + 1] - x[i]
    s = (xq - x[i]) / h
    h00, h10 = (1 + 2 * s) * (1 - s) ** 2, s * (1 - s) ** 2
    h01, h11 = s * s * (3 - 2 * s), s * s * (s - 1)
    return (h00 * tbl[i, col] + h10 * h * tbl[i, col + 1] + h01 * tbl[i + 1, col]
            + h11 * h * tbl[i + 1, col + 1])


def analytic_flow(port_diameter_m: float, *, max_lift_m: float, n: int = 41) -> ValveFlow:
    """The textbook reed-over-port table (module docstring), lifts 0 to ``max_lift_m``."""
    if port_diameter_m <= 0 or max_lift_m <= 0:
        raise ModelError("analytic flow table: expected port diameter and lift range > 0")
    d = port_diameter_m
    a_port = np.pi * d**2 / 4
    x = np.linspace(0.0, max_lift_m, n)
    curtain = CONTRACTION_SHARP_EDGE * np.pi * d * x
    with np.errstate(divide="ignore"):
        aef = np.where(x > 0, 1 / np.sqrt(1 / np.maximum(curtain, 1e-300) ** 2 + 1 / a_port**2), 0)
    afe = a_port * (1 + (aef / a_port) ** 2)
    return ValveFlow(x, aef, afe, a_port, "analytic", "axisymmetric", None)


def as_valve_flow(table) -> ValveFlow:
    """A :class:`ValveFlow` from any object with the flow-table columns of docs/interfaces.md."""
    if isinstance(table, ValveFlow):
        return table
    try:
        return ValveFlow(
            np.asarray(table.lift_m, float), np.asarray(table.effective_flow_area_m2, float),
            np.asarray(table.effective_force_area_m2, float), float(table.port_area_m2),
            str(getattr(table, "backend", "table")), str(getattr(table, "section", "")),
            getattr(table, "reynolds_number", None))
    except AttributeError as exc:
        raise ModelError(f"flow table: missing column ({exc})") from None
