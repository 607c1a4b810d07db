"""The cycle's own valve inputs against closed forms: the analytic flow table's limits, the
monotone table interpolation against scipy, and the beam reed against cantilever theory."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate
from scipy.interpolate import PchipInterpolator

from rom import _dynamics as dyn
from rom.flow import ValveFlow, analytic_flow, pchip_slopes
from rom.valve import beam_modes, cantilever_shape

D = 0.0065
A_PORT = np.pi * D**2 / 4
#: Kirchhoff's free jet from a sharp-edged slot: Cc = pi / (pi + 2) = 0.611 (von Mises 1917;
#: e.g. Batchelor, An Introduction to Fluid Dynamics, sec. 6.13).
CC_KIRCHHOFF = np.pi / (np.pi + 2)


def test_analytic_table_small_lift_is_the_sharp_edge_curtain():
    """At small lift the curtain controls: A_ef / (pi d x) -> Cc = 0.611. At x = 5e-5 d the
    port term shifts it by (4 Cc x / d)^2 / 2 = 8e-9; tolerance 1e-7."""
    t = analytic_flow(D, max_lift_m=1e-4 * D, n=3)
    assert t.effective_flow_area_m2[0] == 0.0
    x = t.lift_m[1]
    assert t.effective_flow_area_m2[1] / (np.pi * D * x) == pytest.approx(CC_KIRCHHOFF, rel=1e-7)
    assert 0.6110 < CC_KIRCHHOFF < 0.6111


def test_analytic_table_series_rule_and_force_area():
    """Curtain and port in series, ``1/A_ef^2 = 1/(Cc pi d x)^2 + 1/A_port^2``: where the
    curtain equals the port area (x* = d / (4 Cc)) A_ef = A_port / sqrt 2; at large lift
    A_ef -> A_port. Force area ``A_port (1 + (A_ef/A_port)^2)``: A_port at lift 0 (stagnant
    port gas, INTERFACES.md's potential-flow limit), 1.5 A_port at x*, -> 2 A_port at large lift
    (INTERFACES.md, wide reed). Exact expressions: tolerance 1e-12; large-lift limits at
    x = 100 d: (A_port / curtain)^2 = 7e-6, tolerance 1e-5."""
    xs = D / (4 * CC_KIRCHHOFF)
    t = analytic_flow(D, max_lift_m=2 * xs, n=3)
    assert t.lift_m[1] == pytest.approx(xs, rel=1e-15)
    assert t.effective_flow_area_m2[1] == pytest.approx(A_PORT / np.sqrt(2), rel=1e-12)
    assert t.effective_force_area_m2[0] == pytest.approx(A_PORT, rel=1e-12)
    assert t.effective_force_area_m2[1] == pytest.approx(1.5 * A_PORT, rel=1e-12)
    big = analytic_flow(D, max_lift_m=100 * D, n=2)
    assert big.effective_flow_area_m2[-1] == pytest.approx(A_PORT, rel=1e-5)
    assert big.effective_force_area_m2[-1] == pytest.approx(2 * A_PORT, rel=1e-5)


def test_table_interpolation_is_scipy_pchip_on_uneven_lifts():
    """Fritsch-Carlson slopes and the Hermite evaluation (Python and kernel) against scipy's
    PchipInterpolator on uneven, partly non-monotone data (fixed seed). Same algorithm:
    tolerance 1e-12 relative to the data range."""
    rng = np.random.default_rng(12)
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2e-4, 3e-4, 14))])
    aef = np.sqrt(x) * 1e-4 + 2e-6 * np.sin(x / 2e-4)   # rises, with wiggles
    afe = 3e-5 * (1 + x / x[-1]) + 1e-6 * np.cos(x / 1e-4)
    t = ValveFlow(x, np.abs(aef), np.abs(afe), A_PORT)
    xq = np.sort(rng.uniform(0.0, x[-1], 400))
    for col, y in ((1, np.abs(aef)), (3, np.abs(afe))):
        ref = PchipInterpolator(x, y)
        scale = np.ptp(y)
        assert np.allclose(pchip_slopes(x, y) * np.ptp(x), ref.derivative()(x) * np.ptp(x),
                           rtol=0, atol=1e-12 * scale)
        python = t.flow_area(xq) if col == 1 else t.force_area(xq)
        assert np.allclose(python, ref(xq), rtol=0, atol=1e-12 * scale)
        table = np.ascontiguousarray(t.hermite_table[np.newaxis])  # the kernel's (valve, row, col)
        kernel = np.array([dyn.hermite(v, table, 0, x.size, col) for v in xq])
        assert np.allclose(kernel, ref(xq), rtol=0, atol=1e-12 * scale)


def _default_beam(default_case):
    v = default_case.suction_valve
    reed, mat, port = v.reed, v.material, v.port
    kw = dict(free_length_m=reed.free_length_m, width_m=reed.width_m,
              thickness_m=reed.thickness_m, youngs_modulus_pa=mat.youngs_modulus_pa,
              density_kg_m3=mat.density_kg_m3, port_center_m=port.center_from_clamp_m,
              port_diameter_m=port.diameter_m, damping_ratio=0.02, shape=reed.shape)
    return kw, beam_modes(**kw)


def test_beam_reed_frequency_is_the_cantilever_formula(default_case):
    """First clamped-free mode (Blevins, Formulas for Natural Frequency and Mode Shape,
    Table 8-1): f = (1.87510)^2 / (2 pi L^2) sqrt(E I / (rho A)), I = W h^3 / 12, A = W h,
    a tongue as the rectangle of equal area (L - (W/2)(1 - pi/4), docs/rom.md). Static port
    stiffness 3 E I / a^3. Exact: tolerance 1e-9 (beta L to 9 digits)."""
    kw, ((mode,), static, info) = _default_beam(default_case)
    w, h, e, rho = kw["width_m"], kw["thickness_m"], kw["youngs_modulus_pa"], kw["density_kg_m3"]
    length = kw["free_length_m"] - w / 2 * (1 - np.pi / 4)
    assert info["equivalent_length_m"] == pytest.approx(length, rel=1e-15)
    inertia = w * h**3 / 12
    f = 1.87510407**2 / (2 * np.pi * length**2) * np.sqrt(e * inertia / (rho * w * h))
    assert mode.frequency_hz == pytest.approx(f, rel=1e-9)
    assert static == pytest.approx(3 * e * inertia / kw["port_center_m"] ** 3, rel=1e-12)
    # mass-normalised: int_0^L rho A phi^2 dx = 1
    norm = mode.phi_port / cantilever_shape(kw["port_center_m"] / length)
    m = integrate.quad(lambda s: rho * w * h * (norm * cantilever_shape(s / length)) ** 2,
                       0, length, epsabs=0, epsrel=1e-12)[0]
    assert m == pytest.approx(1.0, rel=1e-8)  # measured 2e-9: beta L is given to 9 digits


def test_beam_port_integral_over_the_disk(default_case):
    """gamma_port = integral of phi over the port disk, here by scipy's adaptive 2D
    quadrature in polar coordinates to 1e-12; the code uses 48-point Gauss-Legendre over
    chords, whose chord weight sqrt(1 - s^2) has square-root end points: measured 4.6e-6
    relative, tolerance 5e-5. eta = gamma / (A_port phi_port) slightly above 1 (phi is convex
    near the tip: docs/rom.md gives 1.001)."""
    kw, ((mode,), _s, info) = _default_beam(default_case)
    length, a, r = info["equivalent_length_m"], kw["port_center_m"], kw["port_diameter_m"] / 2
    norm = mode.phi_port / cantilever_shape(a / length)
    gamma = integrate.dblquad(
        lambda rr, th: norm * cantilever_shape((a + rr * np.cos(th)) / length) * rr,
        0, 2 * np.pi, 0, r, epsabs=0, epsrel=1e-12)[0]
    assert mode.gamma_port == pytest.approx(gamma, rel=5e-5)
    eta = mode.gamma_port / (np.pi * r**2 * mode.phi_port)
    assert 1.0 < eta < 1.01
