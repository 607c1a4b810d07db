"""Offscreen pyvista renders of the reed meshes, the warped plate modes and flow fields.

Offscreen rendering is set before VTK is imported: with no ``DISPLAY`` the EGL render window
is chosen (``VTK_DEFAULT_OPENGL_WINDOW``, overridable), which needs only libEGL (or OSMesa via
``VTK_DEFAULT_OPENGL_WINDOW=vtkOSOpenGLRenderWindow``). Every scene is seen from an off-axis
camera (a broken renderer or a wrong projection cannot pass as a plausible picture), and a
render that comes back as one flat colour is an error, never a figure.
"""

from __future__ import annotations

import io
import os

import numpy as np

from reedcore.errors import ReedsimError

#: format number of the renders (bump to invalidate cached renders)
RENDER_FORMAT = 4
MODE_COUNT = 4
#: off-axis view direction (from the focal point toward the camera)
VIEW_DIRECTION = np.array([0.9, -1.5, 1.25])
REGION_NAMES = ("plate", "port", "land")


class RenderError(ReedsimError, RuntimeError):
    """Offscreen rendering is not available or produced an empty picture."""


def _pyvista():
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    try:
        import pyvista as pv
    except ImportError as exc:  # pragma: no cover - a dependency
        raise RenderError(f"cannot import pyvista/VTK for the report figures ({exc}); "
                          "use --no-figures for a numeric report") from None
    pv.OFF_SCREEN = True
    return pv


def _png(img: np.ndarray, what: str) -> bytes:
    from matplotlib.image import imsave

    if img is None or img.size == 0 or float(np.asarray(img, float).std()) < 1.0:
        raise RenderError(f"offscreen rendering of {what} produced an empty picture (no working "
                          "OpenGL: install libegl1 or libosmesa6, see .ci/run), or run with "
                          "--no-figures for a numeric report")
    buf = io.BytesIO()
    imsave(buf, np.ascontiguousarray(img[..., :3]), format="png")
    return buf.getvalue()


def _screenshot(plotter, what: str) -> bytes:
    try:
        img = plotter.screenshot(return_img=True)
    except Exception as exc:  # noqa: BLE001 - VTK raises many kinds
        raise RenderError(f"offscreen rendering of {what} failed ({exc}); install libegl1 or "
                          "libosmesa6 (see .ci/run), or use --no-figures") from None
    finally:
        plotter.close()
    return _png(img, what)


def _surface(pv, points_xy, triangles, z=None):
    pts = np.column_stack([points_xy, np.zeros(len(points_xy)) if z is None else z])
    faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
    return pv.PolyData(pts, faces)


def _off_axis(plotter, bounds_center, size):
    d = VIEW_DIRECTION / np.linalg.norm(VIEW_DIRECTION)
    focal = np.asarray(bounds_center, float)
    plotter.camera_position = [tuple(focal + 1.55 * size * d), tuple(focal), (0.0, 0.0, 1.0)]


def render_mesh(mesh, *, title: str, window_size=(720, 440)) -> bytes:
    """The reed mesh (plate, port disk, seat land coloured), clamp line in red, off-axis."""
    pv = _pyvista()
    tri = np.asarray(mesh.triangles)[:, :3]
    surf = _surface(pv, np.asarray(mesh.points_m)[:, :2], tri)
    region = np.zeros(len(tri), int)
    region[np.asarray(mesh.land_triangles, int)] = 2
    region[np.asarray(mesh.port_triangles, int)] = 1
    surf.cell_data["region"] = region
    p = pv.Plotter(off_screen=True, window_size=list(window_size))
    p.set_background("white")
    p.add_mesh(surf, scalars="region", categories=True, show_edges=True, edge_color="#444444",
               line_width=0.5, cmap=["#b0bec5", "#ef8a62", "#67a9cf"], show_scalar_bar=False)
    clamp = np.asarray(mesh.clamp_edges, int)
    if clamp.size:
        pts = np.column_stack([np.asarray(mesh.points_m)[:, :2], np.zeros(len(mesh.points_m))])
        lines = np.column_stack([np.full(len(clamp), 2), clamp]).ravel()
        p.add_mesh(pv.PolyData(pts, lines=lines), color="red", line_width=5)
    p.add_text(f"{title} reed\ngrey plate, orange port disk, blue seat land, red clamp",
               font_size=9, color="black")
    size = float(np.ptp(surf.points[:, :2], axis=0).max())
    _off_axis(p, surf.center, size)
    return _screenshot(p, f"the {title} mesh")


def render_modes(model, *, title: str, count: int = MODE_COUNT,
                 window_size=(1500, 420)) -> bytes:
    """The first ``count`` plate modes, warped and coloured by deflection, off-axis."""
    from fem.export import mode_shape_arrays

    pv = _pyvista()
    fields = model.fields
    shapes = mode_shape_arrays(model)
    pts = np.asarray(fields.points_m)[:, :2]
    tri = np.asarray(fields.triangles)[:, :3]
    size = float(np.ptp(pts, axis=0).max())
    n = min(count, len(model.modes))
    p = pv.Plotter(off_screen=True, shape=(1, n), window_size=list(window_size), border=False)
    p.set_background("white")
    for k in range(n):
        p.subplot(0, k)
        w = np.asarray(shapes[f"mode_{k + 1}"], float)
        scale = 0.25 * size / max(float(np.abs(w).max()), 1e-300)
        flat = _surface(pv, pts, tri)
        warped = _surface(pv, pts, tri, z=w * scale)
        warped.point_data["deflection"] = w / max(float(np.abs(w).max()), 1e-300)
        p.add_mesh(flat, style="wireframe", color="#bbbbbb", line_width=0.3, opacity=0.4)
        p.add_mesh(warped, scalars="deflection", cmap="coolwarm", clim=[-1, 1],
                   show_scalar_bar=False, smooth_shading=True)
        m = model.modes[k]
        p.add_text(f"{title} mode {k + 1}\n{m.frequency_hz:.0f} Hz, {m.mode_type}",
                   font_size=9, color="black")
        _off_axis(p, flat.center, size)
    return _screenshot(p, f"the {title} modes")


def _field_scalars(grid) -> str | None:
    """A speed-like point array: a scalar named *speed*, else the magnitude of a vector."""
    names = list(grid.point_data)
    for name in names:
        if "speed" in name and np.asarray(grid.point_data[name]).ndim == 1:
            return name
    for name in names:
        arr = np.asarray(grid.point_data[name])
        if arr.ndim == 2 and arr.shape[1] in (2, 3):
            grid.point_data[f"|{name}|"] = np.linalg.norm(arr, axis=1)
            return f"|{name}|"
    return names[0] if names else None


def render_field(mesh, *, title: str, focus=None, window_size=(520, 400)) -> bytes:
    """A 2D flow field (meshio mesh, section coordinates) seen square-on, parallel projection,
    coloured by speed; ``focus = (x0, x1, y0, y1)`` [m] frames the gap (else the whole field)."""
    pv = _pyvista()
    grid = pv.from_meshio(mesh)
    scalars = _field_scalars(grid)
    p = pv.Plotter(off_screen=True, window_size=list(window_size))
    p.set_background("white")
    p.add_mesh(grid, scalars=scalars, cmap="viridis", show_scalar_bar=scalars is not None,
               scalar_bar_args={"title": scalars or "", "vertical": True, "position_x": 0.86,
                                "position_y": 0.1, "height": 0.75, "width": 0.07,
                                "color": "black", "title_font_size": 12,
                                "label_font_size": 11})
    p.add_text(title, font_size=8, color="black")
    x0, x1, y0, y1 = focus if focus is not None else grid.bounds[:4]
    x1 += 0.3 * (x1 - x0)                     # room on the right for the colour bar
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    p.enable_parallel_projection()
    p.camera_position = [(cx, cy, 10.0 * max(x1 - x0, y1 - y0)), (cx, cy, 0.0), (0, 1, 0)]
    aspect = window_size[0] / window_size[1]
    p.camera.parallel_scale = 0.5 * max(y1 - y0, (x1 - x0) / aspect) * 1.05
    return _screenshot(p, title)
