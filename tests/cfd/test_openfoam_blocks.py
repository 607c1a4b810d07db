"""Structured nested block meshes of the openfoam backend (cfd.openfoam_blocks); no OpenFOAM.

The properties the Richardson / GCI procedure needs (Roache 1998; Celik et al., J. Fluids Eng.
130 (2008) 078001): a constant refinement ratio of every cell size (here 2, the first cell at
the walls included) and a systematic (here nested) family; checked by invariants, not bytes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cfd.canonical import plenum_orifice
from cfd.openfoam_blocks import BLOCK_SIZES, block_mesh, is_rectilinear
from geometry.sections import flow_section

D, W, S = 6.5e-3, 9e-3, 5e-4


def _reed(h=0.1, inlet="plenum", **kw):
    return flow_section("axisymmetric", lift_m=h * D, port_diameter_m=D, reed_width_m=W,
                        seat_land_width_m=S, inlet=inlet, **kw)


def _mesh(sec, level):
    v = np.asarray(sec.vertices_m) / D
    return v, block_mesh(v, sec.edge_tags, sec.sharp_corners, level=level)


def _area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


@pytest.mark.parametrize("sec", [_reed(0.1), _reed(0.4), _reed(0.1, inlet="developed"),
                                 plenum_orifice(port_diameter_m=D, plate_thickness_m=0.1 * D),
                                 plenum_orifice(port_diameter_m=D, plate_thickness_m=2 * D)],
                         ids=["reed0.1", "reed0.4", "developed", "orifice", "tube"])
def test_levels_are_nested_with_ratio_2_and_fill_the_section(sec):
    """Every node of level n is a node of level n + 1 (exactly), each level has 4 x the
    cells (every cell split in four), the cells are CCW and tile the polygon (areas to
    1e-12), and every boundary edge carries its polygon edge's tag."""
    v, coarse = _mesh(sec, 0)
    _, fine = _mesh(sec, 1)
    assert len(fine.cells) == 4 * len(coarse.cells)
    fine_nodes = {tuple(p) for p in fine.nodes}
    assert all(tuple(p) in fine_nodes for p in coarse.nodes)
    for m in (coarse, fine):
        areas = np.array([_area(m.nodes[c]) for c in m.cells])
        assert np.all(areas > 0.0)
        assert areas.sum() == pytest.approx(_area(v), rel=1e-12)
        assert max(len(c) for c in m.cells) <= 8  # quads with at most one hanging node a side
        length = {}
        for a, b, tag in m.edge_lines:
            length[tag] = length.get(tag, 0.0) + float(np.linalg.norm(m.nodes[a] - m.nodes[b]))
        n = len(v)
        for tag in set(sec.edge_tags):
            exact = sum(float(np.linalg.norm(v[k] - v[(k + 1) % n]))
                        for k, t in enumerate(sec.edge_tags) if t == tag)
            assert length[tag] == pytest.approx(exact, rel=1e-12), tag


def test_wall_cells_halve_per_level():
    """The wall-normal first cell on the reed face is BLOCK_SIZES.first on level 1 (the size
    function's value at the wall, up to the rounding of the interval's cell count: within
    15 %); a level-n cell is exactly two level-(n + 1) cells (nested points), so the first
    cell shrinks by 2 (1 + growth / 2) per level, tending to 2 as the growth does."""
    sec = _reed(0.1)
    h = sec.lift_m / D
    gaps = []
    for level in (0, 1, 2):
        _, m = _mesh(sec, level)
        z = np.unique(m.nodes[:, 1])
        gaps.append(h - np.sort(z[z < h - 1e-12])[::-1][:2])  # the two nodes below the face
    firsts = [g[0] for g in gaps]
    assert firsts[1] == pytest.approx(BLOCK_SIZES.first, rel=0.15)
    for coarse, fine in ((0, 1), (1, 2)):
        assert firsts[coarse] == pytest.approx(gaps[fine][1], rel=1e-12)  # two fine cells
        assert 2.0 <= firsts[coarse] / firsts[fine] <= 2.0 * (1.0 + BLOCK_SIZES.growth)


def test_chamfered_entrance_is_not_rectilinear():
    """A 45-degree entrance chamfer is meshed by the gmsh fallback (cfd.openfoam.build_mesh)."""
    assert is_rectilinear(np.asarray(_reed(0.1).vertices_m))
    chamfered = _reed(0.1, entrance_chamfer_m=0.5e-3)
    assert not is_rectilinear(np.asarray(chamfered.vertices_m))


def test_default_level_cell_budget():
    """The default level stays inside the one-lift cost target (issue 11: <= 60 s on 2 cores;
    about 11 us of solver CPU per cell and iteration, at most AVERAGE_AFTER = 1000 iterations
    for a lift that does not settle: 5024 cells x 1000 iterations = 54 s measured): the
    plenum reed section at h = 0.1 d has 5024 cells on level 1, held to +-10 %."""
    _, m = _mesh(_reed(0.1), 1)
    assert len(m.cells) == pytest.approx(5024, rel=0.1)
    assert math.isfinite(float(m.nodes.sum()))


def test_build_mesh_uses_blocks_for_rectilinear_sections_and_gmsh_otherwise():
    """cfd.openfoam.build_mesh: the default reed section gets the block mesh (every cell a
    quad, possibly with hanging nodes: no triangles), a chamfered entrance gets gmsh's quads
    and triangles; both are closed polyMeshes with the section's patches."""
    from cfd.openfoam import build_mesh

    blocks = build_mesh(_reed(0.1), D, 0)
    _, direct = _mesh(_reed(0.1), 0)
    assert blocks.n_cells == len(direct.cells)
    chamfered = build_mesh(_reed(0.1, entrance_chamfer_m=0.5e-3), D, 0)
    for m in (blocks, chamfered):
        assert {"inlet", "outlet", "wall", "seat", "reed"} <= set(m.patches)
        assert m.n_cells > 500
