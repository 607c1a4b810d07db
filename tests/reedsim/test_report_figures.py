"""The report's figures of meshes, modes and flow (reedsim/report/render.py, plots.py) and the
free streamlines the flow stage keeps for them (issue 16: no VTK window, no re-solved
sections).

* The nodal lines of the mode figure are the exact zero line of a linear field on a
  triangulated square (closed form: the line x = 0.37, length 1), and the planform outline
  is the square's perimeter (length 4).
* The free streamlines the flow stage keeps (``FlowResult.curves``) are bit for bit the ones a
  fresh solve of the same section gives (what the figure drew before by re-solving), and the
  flow-sections figure drawn from them is byte-identical to the one drawn by re-solving.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from reedsim import case as casemod
from reedsim.report import plots, render
from tests.integration.cases import case_text


def _square(n: int = 7):
    """The unit square as ``n x n`` cells, each split into two triangles."""
    x, y = np.meshgrid(np.linspace(0.0, 1.0, n + 1), np.linspace(0.0, 1.0, n + 1))
    pts = np.column_stack([x.ravel(), y.ravel()])
    k = np.arange(n * (n + 1)).reshape(n, n + 1)[:, :n].ravel()   # lower-left corners
    tri = np.vstack([np.column_stack([k, k + 1, k + n + 2]),
                     np.column_stack([k, k + n + 2, k + n + 1])])
    return pts, tri


def test_nodal_lines_of_a_linear_field_are_its_exact_zero_line():
    pts, tri = _square()
    w = pts[:, 0] - 0.37                      # zero on the line x = 0.37 (no vertex on it)
    segs = render.nodal_segments(pts, tri, w)
    # rounding of the edge interpolation only: 1e-15 against coordinates of order 1
    assert np.abs(segs[..., 0] - 0.37).max() < 1e-15
    length = np.linalg.norm(segs[:, 1] - segs[:, 0], axis=1).sum()
    assert abs(length - 1.0) < 1e-14          # the line crosses the square once
    assert len(render.nodal_segments(pts, tri, pts[:, 0] + 1.0)) == 0   # no sign change


def test_planform_outline_is_the_boundary():
    pts, tri = _square()
    edges = render._boundary_edges(tri)
    length = np.linalg.norm(pts[edges[:, 1]] - pts[edges[:, 0]], axis=1).sum()
    assert len(edges) == 4 * 7 and abs(length - 4.0) < 1e-14


@pytest.fixture(scope="module")
def flow_result():
    """Both valves of the coarse default case with the potential backend at three lifts."""
    from reedsim.case.settings import flow_settings
    from reedsim.pipeline import Context, flow_stage, geometry_stage

    case = casemod.from_text(case_text())
    ctx = Context()
    geometries = geometry_stage(case, ctx=ctx)
    settings = {v: flow_settings(case, v, reed_width_m=float(g.width_m), backend="potential",
                                 lifts_m=(0.0, 2e-4, 5e-4, 8e-4))
                for v, g in geometries.valves.items()}
    flows = flow_stage(case, geometries, ctx=ctx, settings=settings)
    return SimpleNamespace(case=case, geometries=geometries, flows=flows)


def test_kept_free_streamlines_are_the_solved_ones(flow_result):
    from cfd.potential import solve_section
    from geometry.sections import flow_section

    for valve, flow in flow_result.flows.valves.items():
        s = flow_result.flows.settings[valve]
        assert [lift for lift, _ in flow.curves] == list(flow.table.lift_m[1:])
        for lift, curves in flow.curves:
            sol = solve_section(flow_section("planar", lift_m=lift,
                                             port_diameter_m=s.port_diameter_m,
                                             reed_width_m=s.reed_width_m,
                                             seat_land_width_m=s.seat_land_width_m))
            for side in ("a", "b"):
                z = sol.free_streamline(side)
                kept = curves[f"free_streamline_{side}"]
                assert kept.shape == (len(z), 2)
                assert np.array_equal(kept[:, 0], z.real) and np.array_equal(kept[:, 1], z.imag)


def test_flow_sections_figure_draws_the_kept_curves_without_solving(flow_result, monkeypatch):
    import cfd.potential

    calls = []
    solve = cfd.potential.solve_section

    def counting(*args, **kwargs):
        calls.append(args)
        return solve(*args, **kwargs)

    monkeypatch.setattr(cfd.potential, "solve_section", counting)
    kept = plots.flow_sections(flow_result)
    assert calls == []                         # nothing solved again
    # a flow entry cached before the curves were kept: the figure solves them again and
    # draws the same picture, byte for byte
    valves = {v: f.__class__(f.table, f.fields, f.notes, ())
              for v, f in flow_result.flows.valves.items()}
    old = SimpleNamespace(case=flow_result.case, geometries=flow_result.geometries,
                          flows=flow_result.flows.__class__(
                              valves, flow_result.flows.keys, flow_result.flows.geometries,
                              flow_result.flows.settings))
    again = plots.flow_sections(old)
    assert len(calls) == 2 * 3                 # two valves, three lifts each
    assert again == kept and kept.startswith(b"\x89PNG")


def _modes_model():
    """The plate modes of the coarse default suction reed (FEM stage, no cache)."""
    from reedsim.pipeline import Context, geometry_stage, mesh_stage, modes_stage

    case = casemod.from_text(case_text())
    ctx = Context()
    meshes = mesh_stage(case, geometry_stage(case, ctx=ctx), ctx=ctx)
    return modes_stage(case, meshes, ctx=ctx).valves["suction"]


def test_pyvista_renderer_draws_the_modes():
    """``run --renderer pyvista``: the VTK scene of the modes is a real picture (not one flat
    colour) with both signs of deflection (coolwarm: red up, blue down: the second mode of a
    cantilever reed has a nodal line, so both colours must appear), and differs from the
    matplotlib figure it replaces. Skips without offscreen OpenGL unless
    ``REEDSIM_REQUIRE_VTK`` is set (CI)."""
    import io
    import os

    from matplotlib.image import imread

    from reedsim.report import render_vtk

    model = _modes_model()
    try:
        png = render_vtk.render_modes(model, title="suction")
    except render.RenderError as exc:
        if os.environ.get("REEDSIM_REQUIRE_VTK"):
            raise
        pytest.skip(f"no offscreen VTK here: {exc}")
    img = imread(io.BytesIO(png))[..., :3]
    assert img.shape[:2] == (420, 1500)
    red = (img[..., 0] > 0.6) & (img[..., 2] < 0.45)
    blue = (img[..., 2] > 0.6) & (img[..., 0] < 0.45)
    assert red.sum() > 500 and blue.sum() > 500    # a few hundred pixels of each sign
    assert png != render.render_modes(model, title="suction")
