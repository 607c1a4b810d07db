"""Label plate modes as bending, torsion or other.

About the reed axis ``y = y_axis`` (through the port centre), a mode is split into its
symmetric and antisymmetric parts by sampling it at the mesh vertices and at their mirror
images. Mostly antisymmetric: "torsion". Mostly symmetric and nearly independent of ``y``
(a longitudinal bending shape ``w(x)``): "bending". Anything else (chordwise bending, mixed
shapes of an asymmetric reed): "other".
"""

from __future__ import annotations

import numpy as np

#: a mode is (anti)symmetric when the other part has less than this share of its L2 norm
SYMMETRY_RTOL = 0.1
#: a symmetric mode is longitudinal bending when its y-dependent part is below this share
BENDING_RTOL = 0.4
_BINS = 40


def symmetry_parts(values: np.ndarray, mirrored: np.ndarray, weights: np.ndarray):
    """L2 norms of the symmetric and antisymmetric parts (per column of ``values``)."""
    sym = 0.5 * (values + mirrored)
    anti = 0.5 * (values - mirrored)
    w = weights[:, None]
    return np.sqrt((w * sym**2).sum(0)), np.sqrt((w * anti**2).sum(0))


def y_dependent_share(x: np.ndarray, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Share of each column's L2 norm not explained by a function of ``x`` alone.

    ``x`` is cut into bins; in each bin the mode is fitted by ``a + b x`` (weighted least
    squares) and the residual is the y-dependent part.
    """
    edges = np.linspace(x.min(), x.max(), _BINS + 1)
    which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, _BINS - 1)
    resid = np.zeros(values.shape[1])
    for b in range(_BINS):
        sel = which == b
        if sel.sum() < 3:
            continue
        w = np.sqrt(weights[sel])[:, None]
        A = np.column_stack([np.ones(sel.sum()), x[sel] - x[sel].mean()]) * w
        coef, *_ = np.linalg.lstsq(A, values[sel] * w, rcond=None)
        resid += ((values[sel] * w - A @ coef) ** 2).sum(0)
    total = (weights[:, None] * values**2).sum(0)
    return np.sqrt(resid / np.where(total > 0, total, 1.0))


def classify(x: np.ndarray, values: np.ndarray, mirrored: np.ndarray,
             weights: np.ndarray) -> list[str]:
    """Mode types for columns of ``values`` sampled at points with abscissa ``x``.

    ``mirrored`` holds the same modes at the mirror images of the points (NaN where a mirror
    image falls outside the mesh); ``weights`` are area weights of the points.
    """
    ok = np.isfinite(mirrored).all(axis=1)
    sym, anti = symmetry_parts(values[ok], mirrored[ok], weights[ok])
    share = y_dependent_share(x[ok], values[ok], weights[ok])
    types = []
    for s, a, r in zip(sym, anti, share, strict=True):
        norm = np.hypot(s, a)
        if a < SYMMETRY_RTOL * norm and r < BENDING_RTOL:
            types.append("bending")
        elif s < SYMMETRY_RTOL * norm:
            types.append("torsion")
        else:
            types.append("other")
    return types
