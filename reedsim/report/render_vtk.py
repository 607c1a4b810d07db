"""Offscreen pyvista (VTK) views of the warped plate modes: ``reedsim run --renderer pyvista``.

The default report draws every figure with matplotlib (:mod:`reedsim.report.render`; issue 16:
the first VTK window alone cost 1.2-1.6 s and 190 MB of a 19 s run). This renderer replaces the
mode figure by a VTK scene: the warped plate, smooth-shaded and coloured by deflection, over
the flat mesh as a wireframe, seen from the same off-axis direction. Worth it when the
shape's curvature must be read (torsion against bending, edge modes); the other figures stay
2D (they are planar).

Offscreen rendering is set before VTK is imported: with no ``DISPLAY`` the EGL render window
is chosen (``VTK_DEFAULT_OPENGL_WINDOW``, overridable; OSMesa via
``VTK_DEFAULT_OPENGL_WINDOW=vtkOSOpenGLRenderWindow``). A render that comes back as one flat
colour is an error, never a figure.
"""

from __future__ import annotations

import os

import numpy as np

from reedsim.report.render import MODE_COUNT, RenderError, image_png

#: off-axis view direction (from the focal point toward the camera); the matplotlib mode
#: figure's elevation and azimuth are taken from it
VIEW_DIRECTION = np.array([0.9, -1.5, 1.25])


def _pyvista():
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    try:
        import pyvista as pv
    except ImportError as exc:  # pragma: no cover - a dependency
        raise RenderError(f"--renderer pyvista: cannot import pyvista/VTK ({exc}); use the "
                          "default renderer (matplotlib)") from None
    pv.OFF_SCREEN = True
    return pv


def _screenshot(plotter, what: str) -> bytes:
    try:
        img = plotter.screenshot(return_img=True)
    except Exception as exc:  # noqa: BLE001 - VTK raises many kinds
        raise RenderError(f"offscreen rendering of {what} failed ({exc}); install libegl1 or "
                          "libosmesa6 (see .ci/run), or use the default renderer") from None
    finally:
        plotter.close()
    if img is not None:
        img = np.ascontiguousarray(img[..., :3])
    return image_png(img, f"offscreen rendering of {what} produced an empty picture (no "
                     "working OpenGL: install libegl1 or libosmesa6, see .ci/run)")


def _surface(pv, points_xy, triangles, z=None):
    pts = np.column_stack([points_xy, np.zeros(len(points_xy)) if z is None else z])
    faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
    return pv.PolyData(pts, faces)


def render_modes(model, *, title: str, count: int = MODE_COUNT,
                 window_size=(1500, 420)) -> bytes:
    """The first ``count`` plate modes, warped (a quarter of the reed's size at the largest
    deflection) and coloured by deflection (red up, blue down), off-axis, one VTK window."""
    from fem.export import mode_shape_arrays

    pv = _pyvista()
    fields = model.fields
    shapes = mode_shape_arrays(model)
    pts = np.asarray(fields.points_m)[:, :2]
    tri = np.asarray(fields.triangles)[:, :3]
    size = float(np.ptp(pts, axis=0).max())
    d = tuple(VIEW_DIRECTION / np.linalg.norm(VIEW_DIRECTION))
    n = min(count, len(model.modes))
    p = pv.Plotter(off_screen=True, shape=(1, n), window_size=list(window_size), border=False)
    p.set_background("white")
    for k in range(n):
        p.subplot(0, k)
        w = np.asarray(shapes[f"mode_{k + 1}"], float)
        w = w / max(float(np.abs(w).max()), 1e-300)
        flat = _surface(pv, pts, tri)
        warped = _surface(pv, pts, tri, z=0.25 * size * w)
        warped.point_data["deflection"] = w
        p.add_mesh(flat, style="wireframe", color="#bbbbbb", line_width=0.3, opacity=0.4)
        p.add_mesh(warped, scalars="deflection", cmap="coolwarm", clim=[-1, 1],
                   show_scalar_bar=False, smooth_shading=True)
        m = model.modes[k]
        p.add_text(f"{title} mode {k + 1}\n{m.frequency_hz:.0f} Hz, {m.mode_type}",
                   font_size=9, color="black")
        p.view_vector(d, viewup=(0.0, 0.0, 1.0))    # looks along -d, fits the scene
        p.camera.zoom(1.1)
    return _screenshot(p, f"the {title} modes")


def pyvista_version() -> str:
    from importlib import metadata

    try:
        return metadata.version("pyvista")
    except metadata.PackageNotFoundError:  # pragma: no cover - a dependency
        return "missing"
