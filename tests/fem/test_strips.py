"""Slender cantilever strips approach Euler-Bernoulli beam theory at the rate O(width/length).

Beam limits: lambda_1 = (beta_1 L)^2 sqrt(1 - nu^2) with beta_1 L = 1.87510407 (Blevins,
Formulas for Natural Frequency and Mode Shape, Table 8-1; tests/data/reference/
beam_cantilever.csv), i.e. 3.354 for nu = 0.3; static tip stiffness 3 E I / L^3 with
I = b h^3 / 12 (any strength-of-materials text). The plate is stiffer near the clamp, where the
clamp suppresses the anticlastic curvature over a length of order the width; this makes the
excess proportional to width/length (the issue quotes lambda_1 of about 3.377 at L/W = 10).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.fem.conftest import (
    E,
    cantilever,
    frequency_parameter,
    material,
    read_reference,
    strip_mesh,
)

WIDTH = 0.002
RATIOS = np.array([10, 20, 40])


@pytest.fixture(scope="module")
def strips():
    mat = material(thickness=1.0e-4)
    out = []
    for r in RATIOS:
        L = r * WIDTH
        model = cantilever(strip_mesh(int(r), WIDTH), port_center=(L, 0.0),
                           port_radius=0.5 * WIDTH, element="argyris", n_modes=1, mat=mat)
        out.append((L, model))
    return mat, out


def _beam_lambda1(nu):
    beta = float(read_reference("beam_cantilever.csv")[0]["beta_L"])
    return beta**2 * np.sqrt(1 - nu**2)


def test_frequency_approaches_beam_limit_at_rate_one(strips):
    mat, models = strips
    lam = np.array([frequency_parameter(m, L, mat)[0] for L, m in models])
    excess = lam / _beam_lambda1(mat.poisson_ratio) - 1
    assert np.all(excess > 0) and np.all(np.diff(excess) < 0)
    rate = np.polyfit(np.log(1.0 / RATIOS), np.log(excess), 1)[0]
    assert rate == pytest.approx(1.0, abs=0.1)


@pytest.mark.pin
def test_frequency_at_aspect_ratio_ten_is_the_stored_value(strips):
    """A pin (the value of an earlier run, not a reference): about 3.377 at L/W = 10; 0.05 %
    covers the mesh error (Argyris, 4 elements across the width; halving the mesh changes
    lambda_1 by 0.03 %)."""
    mat, models = strips
    L, m = models[0]
    assert frequency_parameter(m, L, mat)[0] == pytest.approx(3.377, rel=5e-4)


def test_static_tip_stiffness_approaches_3EI_over_L3(strips):
    mat, models = strips
    inertia = WIDTH * mat.thickness_m**3 / 12
    excess = np.array([m.static_stiffness_point_n_per_m / (3 * E * inertia / L**3) - 1
                       for L, m in models])
    assert np.all(excess > 0)
    assert excess[-1] < 4e-3  # 0.28 % at L/W = 40
    rate = np.polyfit(np.log(1.0 / RATIOS), np.log(excess), 1)[0]
    assert rate == pytest.approx(1.0, abs=0.1)


def test_total_mass_is_rho_h_area(strips):
    """The consistent mass matrix integrates the unit field exactly: m = rho h A (to round-off)."""
    mat, models = strips
    for L, m in models:
        assert m.total_mass_kg == pytest.approx(mat.mass_per_area_kg_m2 * L * WIDTH, rel=1e-12)


def test_static_strain_along_strip_matches_beam_theory(strips):
    """Seat-side surface strain per metre of tip lift at mid-length, point load at the tip:
    eps = (h/2) 3 (L - x) / L^3 (beam theory, independent of E). Tolerance 1 % at L/W = 40
    (plate effects O(W/L), mesh error below 0.1 %)."""
    mat, models = strips
    L, m = models[-1]
    _, _, per_lift_point = m.surface_strain((L / 2, 0.0), 0.0, surface="seat")
    beam = 0.5 * mat.thickness_m * 3 * (L / 2) / L**3
    assert per_lift_point == pytest.approx(beam, rel=1e-2)
    _, _, other_face = m.surface_strain((L / 2, 0.0), 0.0, surface="stop")
    assert other_face == pytest.approx(-per_lift_point, rel=1e-12)
