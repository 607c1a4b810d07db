"""Cantilever (C-F-F-F) plates of aspect ratio L/W = 1 to 5, first six modes, against an
independent Ritz solution (tests/fem/ritz.py; values in tests/data/reference/
plate_cantilever_rectangles.csv, convergence spread <= 1.1e-4; for the square it reproduces
plate_cantilever_square.csv, whose source notes Leissa's / Barton's older 3.492, 8.525, ...).
Leissa's tables (NASA SP-160, 1969; J. Sound Vib. 31, 1973) give C-F-F-F only at a/b = 0.4,
2/3, 1, 1.5, 2.5 and were not at hand here, hence the computed reference.

Measured (docs/verification.md): Argyris, 4 elements across: max error 0.063 % (square) to
0.013 % (L/W = 5), from above; Morley, 16 across (about the default reed mesh, 0.5 mm on a
9 mm reed): -2.7 % (square, mode 6) to -0.39 % (L/W = 5); 32 across: -0.74 % to -0.10 %.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest

from tests.fem.conftest import REFERENCE, cantilever, frequency_parameter, material, strip_mesh

WIDTH = 0.01
ASPECTS = (1, 2, 3, 4, 5)


def _reference() -> dict[int, np.ndarray]:
    with open(REFERENCE / "plate_cantilever_rectangles.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    out: dict[int, list] = {}
    for r in rows:
        out.setdefault(int(r["aspect"]), []).append(float(r["lambda"]))
    return {k: np.array(v) for k, v in out.items()}


def _errors(aspect, element, across):
    mat = material()
    length = aspect * WIDTH
    model = cantilever(strip_mesh(aspect, WIDTH, across), port_center=(0.8 * length, 0.0),
                       port_radius=0.15 * WIDTH, element=element, n_modes=6, mat=mat)
    return frequency_parameter(model, length, mat) / _reference()[aspect] - 1


def test_ritz_reference_reproduces_the_square_plate():
    """The Ritz module against the stored square-plate reference (a different Ritz run, N = 26):
    measured 2e-5 at n = 14; tolerance 1e-4."""
    from tests.fem.conftest import read_reference
    from tests.fem.ritz import cantilever_lambdas

    square = np.array([float(r["lambda_ritz_converged"])
                       for r in read_reference("plate_cantilever_square.csv")])
    lam = cantilever_lambdas(1.0, n_length=14, n_width=14)
    assert np.allclose(lam, square, rtol=1e-4, atol=0)
    assert np.allclose(_reference()[1], square, rtol=1e-4, atol=0)


@pytest.mark.parametrize("aspect", ASPECTS)
def test_argyris_first_six_modes(aspect):
    """Argyris, 4 elements across: within 0.1 % (measured <= 0.063 %), from above (conforming
    Rayleigh-Ritz; allowance 2e-4 for the reference's own spread)."""
    err = _errors(aspect, "argyris", 4)
    assert np.all(err > -2e-4) and np.all(err < 1e-3), err


@pytest.mark.slow
@pytest.mark.parametrize("aspect", ASPECTS)
def test_morley_converges_from_below_at_second_order(aspect):
    """Morley, 16 and 32 elements across: below the reference, error ratio about 4 (O(h^2));
    measured ratios 3.15 to 3.89 over the six modes and five aspect ratios: bounds 2.8 to 4.5."""
    e16, e32 = _errors(aspect, "morley", 16), _errors(aspect, "morley", 32)
    assert np.all(e16 < 0) and np.all(e32 < 0)
    ratio = e16 / e32
    assert np.all((ratio > 2.8) & (ratio < 4.5)), ratio


@pytest.mark.slow
@pytest.mark.xfail(reason="the default plate element, Morley, at the default reed resolution "
                   "(about 16 elements across) is 2.7 % off on the square plate's mode 6 and "
                   "0.39 % at L/W = 5; Argyris meets 0.5 % with 4 across (issue 12 item 4: "
                   "the lead decides on the default)", strict=True)
def test_morley_at_reed_resolution_reaches_half_a_percent_on_six_modes():
    worst = max(np.max(np.abs(_errors(a, "morley", 16))) for a in ASPECTS)
    assert worst < 5e-3
