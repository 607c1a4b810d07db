"""Clamp constraints: invariance under rotation (the Argyris Hessian dofs are rotated to the
clamp's normal/tangent frame) and the clamp moment (w_nn stays free at the clamp)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.fem.conftest import cantilever, material, square_mesh, strip_mesh

A = 0.05


@pytest.mark.parametrize("element", ["argyris", "morley"])
def test_frequencies_do_not_depend_on_the_clamp_direction(element):
    """The same plate rotated by 30 degrees gives the same discrete frequencies (same mesh up
    to a rotation, so to round-off: rtol 1e-8)."""
    from skfem import MeshTri

    from fem import solve_plate

    mesh = square_mesh(4, A)
    base = cantilever(mesh, port_center=(0.75 * A, 0.5 * A), port_radius=0.2 * A,
                      element=element, n_modes=5)
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    R = np.array([[c, -s], [s, c]])
    rot = MeshTri(R @ mesh.p, mesh.t)
    clamp = mesh.facets_satisfying(lambda x: np.abs(x[0]) < 1e-9 * A)  # same facet numbering
    mid = mesh.p[:, mesh.t].mean(axis=1)
    port = np.flatnonzero(np.hypot(mid[0] - 0.75 * A, mid[1] - 0.5 * A) < 0.2 * A)
    turned = solve_plate(rot, clamp_facets=clamp, port_center_m=tuple(R @ [0.75 * A, 0.5 * A]),
                         port_elements=port, material=material(), n_modes=5, element=element)
    np.testing.assert_allclose(turned.frequencies_hz, base.frequencies_hz, rtol=1e-8)
    assert turned.static_stiffness_point_n_per_m == pytest.approx(
        base.static_stiffness_point_n_per_m, rel=1e-8)


def test_argyris_clamp_carries_the_clamp_moment():
    """With w_nn free, the curvature at the clamp is the largest along the strip (the clamp
    moment F L); fixing every second derivative would force it to zero there."""
    width, ratio = 0.002, 10
    L = ratio * width
    model = cantilever(strip_mesh(ratio, width), port_center=(L, 0.0), port_radius=width / 2,
                       element="argyris", n_modes=1, mat=material(thickness=1e-4))
    k_clamp = model.fields.curvature_at([(0.0, 0.0)])[-1, 0, 0]  # point load, per metre lift
    k_mid = model.fields.curvature_at([(L / 2, 0.0)])[-1, 0, 0]
    # beam theory: kappa(x) / lift = 3 (L - x) / L^3, so kappa(0) / kappa(L/2) = 2; the plate's
    # clamp concentrates the moment at the centreline (observed 2.18).
    assert 1.9 < k_clamp / k_mid < 2.4
    peak = model.static_stress(1e-3, load="point")
    assert peak.location_m[0] == pytest.approx(0.0, abs=1e-12)
