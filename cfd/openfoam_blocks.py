"""Structured block meshes of a rectilinear flow-section polygon, nested across levels.

One concept: a closed CCW polygon in (x, z) whose edges are all horizontal or vertical (every
reed section and port-only section of :mod:`geometry.sections` and :mod:`cfd.canonical` without
an entrance chamfer) is cut by the lines through its vertices (plus the edges of a "near box"
around the sharp corners) into rectangular blocks. Every line has one 1D point distribution,
``x = F(xi)`` with ``xi`` uniform, from a size function that is

* ``first`` at a clustered line (a wall edge or a sharp corner inside the near box) and grows
  linearly with slope ``growth`` away from it (cell-to-cell ratio about ``1 + growth``);
* at most ``core`` inside the near box, growing with slope ``far_growth`` outside it, at most
  ``far``.

Level ``n`` has ``N_0 2^n`` cells on every interval, so every node of level ``n`` is a node of
level ``n + 1`` (exactly: the same ``F`` evaluated at the same ``xi``) and every cell size,
the first cell at the walls included, halves per level: a nested family of constant ratio 2,
as the Richardson / GCI procedure wants (Celik et al., J. Fluids Eng. 130 (2008) 078001).

Blocks away from the features take every 2nd point (every 4th beyond a second band, if
``coarsen_bands`` has two) of the lines that cross them (the fine rows of the gap and the
fine columns of the port edge are not carried to the far field);
where a coarser block meets a finer one the coarse cells get the fine block's points on their
edge (hanging nodes: polygonal cells, 2:1 at most), as snappyHexMesh does. The coarsening
pattern is the same on every level, so the family stays nested.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cfd.errors import FlowError

CLUSTER_TAGS = ("wall", "seat", "reed")


@dataclass(frozen=True)
class BlockSizes:
    """Sizes of level 1 in port diameters (level n: times 2^(1 - n), slopes unchanged)."""

    first: float = 1.2e-3  # wall-normal cell size at the gap walls and the port bore
    corner: float = 8.5e-3  # cell size at the other clustered lines (sharp corners, walls)
    growth: float = 0.28  # size slope away from a clustered line
    core: float = 0.07  # largest cell inside the near box
    far_growth: float = 0.14  # size slope outside the near box
    far: float = 0.25  # largest cell anywhere
    margin: float = 0.5  # near box = sharp corners' bounding box + margin
    reach: float = 0.15  # fine points of a feature are kept this far beyond its extent
    coarsen_bands: tuple[float, ...] = (0.3,)  # beyond the reach: 2x, then 4x coarser
    min_interval: float = 0.15  # a cut line closer than this to another line is left out


BLOCK_SIZES = BlockSizes()


def is_rectilinear(vertices) -> bool:
    v = np.asarray(vertices, dtype=float)
    w = np.roll(v, -1, axis=0)
    scale = float(np.ptp(v, axis=0).max())
    tol = 1e-9 * scale
    return bool(np.all((np.abs(v[:, 0] - w[:, 0]) <= tol) | (np.abs(v[:, 1] - w[:, 1]) <= tol)))


@dataclass(frozen=True)
class BlockMesh2D:
    """The 2D mesh: node coordinates, polygon cells (CCW node lists), tagged boundary edges."""

    nodes: np.ndarray
    cells: list
    edge_lines: list  # (node a, node b, tag)


def block_mesh(vertices, edge_tags, sharp_corners, *, level: int,
               sizes: BlockSizes = BLOCK_SIZES) -> BlockMesh2D:
    """The structured 2D mesh of a rectilinear polygon at ``level`` (see the module doc)."""
    v = np.asarray(vertices, dtype=float)
    if not is_rectilinear(v):
        raise FlowError("structured block mesh: the section has an edge that is neither "
                        "horizontal nor vertical")
    tags = list(edge_tags)
    scale = float(np.ptp(v, axis=0).max())
    corners = v[list(sharp_corners)] if len(sharp_corners) else v
    box = np.array([corners.min(axis=0) - sizes.margin, corners.max(axis=0) + sizes.margin])
    features = [_features(v, tags, sharp_corners, axis, box, sizes) for axis in (0, 1)]
    lines = []
    for axis in (0, 1):
        coords = _unique_sorted(v[:, axis], 1e-9 * scale)
        cuts = [box[0, axis], box[1, axis]]
        for _, lo, hi, _ in features[1 - axis]:  # reach bands of the other axis' features
            for b in (0.0, *sizes.coarsen_bands):
                cuts += [lo - sizes.reach - b, hi + sizes.reach + b]
        extra = [c for c in cuts if coords[0] < c < coords[-1]]
        lines.append(_thin(coords, extra, sizes.min_interval))
    clustered = [_clustered(features[a]) for a in (0, 1)]
    blocks = _fluid_blocks(v, lines)
    factor = {b: _block_factor(b, lines, features, sizes) for b in blocks}
    grids, offsets = [], []
    for axis in (0, 1):
        natural = [_integral(lines[axis][k], lines[axis][k + 1], clustered[axis],
                             box[:, axis], sizes) for k in range(len(lines[axis]) - 1)]
        cap = [2 ** int(math.floor(math.log2(max(1.0, 0.5 * i)))) for i in natural]
        for b in blocks:  # no interval is thinned below one cell on level 0
            f = list(factor[b])
            f[axis] = min(f[axis], cap[b[axis]])
            factor[b] = tuple(f)
        need = [1] * len(natural)
        for b, f in factor.items():
            need[b[axis]] = max(need[b[axis]], f[axis])
        pts, off = _line_points(lines[axis], clustered[axis], box[:, axis], need, level, sizes)
        grids.append(pts)
        offsets.append(off)
    return _assemble(v, tags, blocks, factor, grids, offsets)


def _thin(coords, extra, gap):
    """The vertex lines plus the cut lines that are at least ``gap`` from every other line."""
    out = list(coords)
    for c in sorted(extra):
        if min(abs(c - x) for x in out) >= gap:
            out.append(c)
    return np.array(sorted(out))


def _features(v, tags, sharp_corners, axis, box, sizes):
    """``(c, lo, hi)``: lines ``axis = c`` the mesh clusters to, over ``lo <= other <= hi``:
    wall edges at constant ``axis`` coordinate (clipped to the near box) and sharp corners."""
    out = [(float(v[i, axis]), float(v[i, 1 - axis]), float(v[i, 1 - axis]), sizes.corner)
           for i in sharp_corners]
    n = len(v)
    other = 1 - axis
    for k, tag in enumerate(tags):
        a, b = v[k], v[(k + 1) % n]
        if tag not in CLUSTER_TAGS or abs(a[axis] - b[axis]) > 0.0:
            continue
        lo, hi = sorted((a[other], b[other]))
        lo, hi = max(lo, box[0, other]), min(hi, box[1, other])
        if lo <= hi and box[0, axis] <= a[axis] <= box[1, axis]:
            first = sizes.first if _resolved(v, tags, sharp_corners, k) else sizes.corner
            out.append((float(a[axis]), float(lo), float(hi), first))
    return out


def _resolved(v, tags, sharp_corners, k) -> bool:
    """Whether wall edge ``k`` gets the wall-normal size ``first`` (y+ ~ 1): the seat land,
    the reed face and a wall between two sharp corners (the port bore)."""
    n = len(v)
    return tags[k] in ("seat", "reed") or (k in sharp_corners and (k + 1) % n in sharp_corners)


def _clustered(features):
    """``{line: first size}``, the smallest first size of the features on each line."""
    out: dict = {}
    for c, _, _, first in features:
        out[c] = min(out.get(c, math.inf), first)
    return out


def _block_factor(block, lines, features, sizes):
    """``(fx, fz)``: the block takes every ``fx``-th x point and ``fz``-th z point. The x
    points are fine near x-features (vertical walls, corners) within ``reach`` of the block's
    x range; they are needed only where the block's z range is within ``reach`` of the
    feature's z extent: factor 1 there, 2 within the first coarsening band, 4 beyond."""
    out = []
    for axis in (0, 1):
        other = 1 - axis
        k, m = block[axis], block[other]
        a0, a1 = lines[axis][k], lines[axis][k + 1]
        b0, b1 = lines[other][m], lines[other][m + 1]
        best = len(sizes.coarsen_bands)
        for c, lo, hi, _ in features[axis]:
            if c < a0 - sizes.reach or c > a1 + sizes.reach:
                continue
            mid = 0.5 * (b0 + b1)
            dist = max(lo - mid, mid - hi, 0.0) - sizes.reach
            best = min(best, int(sum(dist > b for b in sizes.coarsen_bands)) if dist > 0.0
                       else 0)
        out.append(2**best)
    return tuple(out)


def _unique_sorted(values, tol):
    out = []
    for x in np.sort(np.asarray(values, dtype=float)):
        if not out or x - out[-1] > tol:
            out.append(float(x))
    return np.array(out)


def size_function(x, clustered, span, sizes: BlockSizes):
    """Level-1 target cell size at coordinates ``x`` (1D, see the module doc)."""
    x = np.asarray(x, dtype=float)
    dist_box = np.maximum(np.maximum(span[0] - x, x - span[1]), 0.0)
    cap = np.minimum(sizes.core + sizes.far_growth * dist_box, sizes.far)
    if clustered:
        c = np.array(list(clustered))
        first = np.array(list(clustered.values()))
        local = np.min(first[None, :] + sizes.growth * np.abs(x[:, None] - c[None, :]), axis=1)
        return np.minimum(local, cap)
    return cap


def _samples(x0, x1, clustered, span, sizes):
    step = min(min(clustered.values(), default=sizes.first) / 4.0, (x1 - x0) / 200.0)
    xs = np.linspace(x0, x1, max(int(math.ceil((x1 - x0) / step)) + 1, 3))
    inv = 1.0 / size_function(xs, clustered, span, sizes)
    return xs, np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(xs))])


def _integral(x0, x1, clustered, span, sizes) -> float:
    """Cells of level 1 on ``[x0, x1]`` (the integral of 1 / size)."""
    return float(_samples(x0, x1, clustered, span, sizes)[1][-1])


def _line_points(line, clustered, span, need, level, sizes):
    """All points of one direction at ``level`` and the index where each interval starts."""
    pts, offsets = [np.array([line[0]])], [0]
    count = 0
    for k in range(len(line) - 1):
        x0, x1 = line[k], line[k + 1]
        xs, xi = _samples(x0, x1, clustered, span, sizes)
        integral = xi[-1]  # cells of level 1 on this interval
        m = int(need[k])
        n0 = m * max(1, math.ceil(integral / (2.0 * m)))  # level 0, a multiple of m
        n = n0 * 2**level
        targets = np.arange(1, n + 1) / n * integral
        inner = np.interp(targets, xi, xs)
        inner[-1] = x1
        pts.append(inner)
        count += n
        offsets.append(count)
    return np.concatenate(pts), offsets


def _fluid_blocks(v, lines):
    blocks = []
    xs, zs = lines
    for i in range(len(xs) - 1):
        for j in range(len(zs) - 1):
            c = (0.5 * (xs[i] + xs[i + 1]), 0.5 * (zs[j] + zs[j + 1]))
            if _inside(v, c):
                blocks.append((i, j))
    return blocks


def _inside(v, p) -> bool:
    x, z = p
    inside = False
    n = len(v)
    for k in range(n):
        (x0, z0), (x1, z1) = v[k], v[(k + 1) % n]
        if (z0 > z) != (z1 > z) and x < x0 + (z - z0) * (x1 - x0) / (z1 - z0):
            inside = not inside
    return inside


def _assemble(v, tags, blocks, factor, grids, offsets):
    gx, gz = grids
    raw = []  # cells as (ix0, ix1, iz0, iz1) in global fine indices
    used = set()
    for (i, j) in blocks:
        fx, fz = factor[(i, j)]
        ix = range(offsets[0][i], offsets[0][i + 1] + 1, fx)
        iz = range(offsets[1][j], offsets[1][j + 1] + 1, fz)
        for a0, a1 in zip(ix[:-1], ix[1:], strict=True):
            for b0, b1 in zip(iz[:-1], iz[1:], strict=True):
                raw.append((a0, a1, b0, b1))
                used.update(((a0, b0), (a1, b0), (a1, b1), (a0, b1)))
    index = {key: k for k, key in enumerate(sorted(used))}
    nodes = np.array([(gx[a], gz[b]) for a, b in sorted(used)])
    cells = []
    for a0, a1, b0, b1 in raw:
        ring = [(a, b0) for a in range(a0, a1)] + [(a1, b) for b in range(b0, b1)] + \
               [(a, b1) for a in range(a1, a0, -1)] + [(a0, b) for b in range(b1, b0, -1)]
        cells.append([index[k] for k in ring if k in used])
    return BlockMesh2D(nodes=nodes, cells=cells, edge_lines=_boundary_edges(v, tags, nodes,
                                                                             cells))


def _boundary_edges(v, tags, nodes, cells):
    count: dict = {}
    for c in cells:
        for k in range(len(c)):
            a, b = c[k], c[(k + 1) % len(c)]
            key = (min(a, b), max(a, b))
            count[key] = count.get(key, 0) + 1
    edges = [key for key, n in count.items() if n == 1]
    mids = np.array([0.5 * (nodes[a] + nodes[b]) for a, b in edges])
    owner = np.full(len(edges), -1)
    scale = float(np.ptp(v, axis=0).max())
    tol = 1e-9 * scale
    n = len(v)
    for k in range(n):
        p, q = v[k], v[(k + 1) % n]
        lo, hi = np.minimum(p, q) - tol, np.maximum(p, q) + tol
        on = np.all((mids >= lo) & (mids <= hi), axis=1)
        owner[on & (owner < 0)] = k
    if np.any(owner < 0):
        raise FlowError(f"structured block mesh: {int(np.sum(owner < 0))} boundary edges lie on "
                        "no polygon edge")
    return [(a, b, tags[int(k)]) for (a, b), k in zip(edges, owner, strict=True)]
