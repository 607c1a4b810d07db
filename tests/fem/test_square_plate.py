"""Cantilever (C-F-F-F) square plate, nu = 0.3: frequency parameters against the converged Ritz
solution in tests/data/reference/plate_cantilever_square.csv (Legendre-basis Ritz, N = 26; the
Leissa 1969 / Barton 1951 values quoted in its README are about 0.5 % higher)."""

from __future__ import annotations

import numpy as np

from tests.fem.conftest import cantilever, frequency_parameter, material, square_mesh

A = 0.05
MODES = 5  # the check covers modes 1-5


def _lambdas(n, element, pattern):
    mat = material()
    model = cantilever(square_mesh(n, A, pattern=pattern), port_center=(0.75 * A, 0.5 * A),
                       port_radius=0.15 * A, element=element, n_modes=6, mat=mat)
    return frequency_parameter(model, A, mat), model


def test_argyris_matches_ritz_and_converges(square_reference):
    ref = square_reference["lambda"][:MODES]
    ns = (4, 8, 16)
    lams = np.array([_lambdas(n, "argyris", "tensor")[0][:MODES] for n in ns])
    errs = lams / ref - 1
    # The bound: Argyris within 0.05 % of the converged values, here already on the
    # 8 x 8 mesh (641 dofs; the benchmark's reed mesh is comparable).
    assert np.abs(errs[1]).max() < 5e-4, errs[1]
    # Conforming element: the Rayleigh-Ritz bound holds, so frequencies lie above the converged
    # ones (within the 5-digit rounding of the reference, 2e-5 relative).
    assert np.all(errs[:2] > -2e-5)
    # Rate: quintic elements would give h^8 for smooth modes; the clamped-free corner
    # singularities limit it (observed 1.6-2.2 on modes 1-3 and 5, rising with refinement).
    # Mode 4 converges faster and reaches the rounding of the reference (1.5e-5), so it is left
    # out of the fit.
    for k in (0, 1, 2, 4):
        rate = np.polyfit(np.log(1.0 / np.array(ns)), np.log(errs[:, k]), 1)[0]
        assert 1.4 < rate < 3.0, (k, rate)


def test_morley_matches_ritz_and_converges_at_order_two(square_reference):
    ref = square_reference["lambda"][:MODES]
    ns = (8, 16, 32)
    errs = np.array([_lambdas(n, "morley", "symmetric")[0][:MODES] / ref - 1 for n in ns])
    # Default resolution for this check: the crossed 32 x 32 mesh (h = a/32, 8256 dofs); the
    # issue's bound is 0.3 %.
    assert np.abs(errs[-1]).max() < 3e-3, errs[-1]
    # Nonconforming Morley converges from below here, at O(h^2) in the eigenvalues.
    assert np.all(errs < 0)
    for k in range(MODES):
        rate = np.polyfit(np.log(1.0 / np.array(ns)), np.log(-errs[:, k]), 1)[0]
        assert 1.7 < rate < 2.3, (k, rate)


def test_mode_symmetry_matches_reference_types(square_reference):
    """Modes of the symmetric plate are symmetric or antisymmetric (torsion) about y = a/2,
    in the order of the reference table."""
    _, model = _lambdas(8, "argyris", "symmetric")
    expected = ["torsion" if t == "torsion" else "symmetric" for t in square_reference["type"]]
    got = ["torsion" if m.mode_type == "torsion" else "symmetric" for m in model.modes]
    assert got == expected
    assert model.modes[0].mode_type == "bending"
    # Torsion modes have a nodal line through the port centre on the axis: no port mass.
    for m in model.modes:
        if m.mode_type == "torsion":
            assert m.phi_port == 0.0 and m.modal_mass_kg is None and m.eta_port is None
