"""Figures of the reed meshes, the plate modes and the flow fields (matplotlib, Agg canvas).

The reed is a flat plate and the flow sections are planar, so the mesh and the flow fields are
drawn square-on in their own plane (``tripcolor`` / ``tricontourf`` on the FEM or field mesh,
equal axes, mm). The modes are the one genuinely 3D view: each mode is drawn warped
(exaggerated) and coloured by deflection from an off-axis camera (:mod:`mpl_toolkits.mplot3d`),
and beside it on the planform with its nodal lines (``w = 0``), where the shape can be read
without perspective. No VTK window is opened (issue 16: the first VTK offscreen window alone
cost 1.2-1.6 s and 190 MB of a 19 s run). A figure that comes back as one flat colour is an
error, never a figure.
"""

from __future__ import annotations

import io
import math

import numpy as np

from reedcore.errors import ReedsimError

#: format number of the renders (bump to invalidate cached renders)
RENDER_FORMAT = 5
MODE_COUNT = 4
DPI = 110
#: off-axis view of the warped modes: elevation and azimuth [deg] (the direction
#: (0.9, -1.5, 1.25) from the focal point toward the camera of the earlier VTK views)
VIEW_ELEVATION_DEG = math.degrees(math.atan2(1.25, math.hypot(0.9, -1.5)))
VIEW_AZIMUTH_DEG = math.degrees(math.atan2(-1.5, 0.9))
REGION_NAMES = ("plate", "port", "land")
REGION_COLOURS = ("#b0bec5", "#ef8a62", "#67a9cf")


class RenderError(ReedsimError, RuntimeError):
    """A report figure could not be drawn or came back as an empty picture."""


def _figure(width_in: float, height_in: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), dpi=DPI)


def _png(fig, what: str) -> bytes:
    """PNG bytes of ``fig``; :class:`RenderError` for a picture of one flat colour."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    try:
        canvas.draw()
        img = np.asarray(canvas.buffer_rgba())
    except (ValueError, RuntimeError, MemoryError) as exc:
        raise RenderError(f"drawing {what} failed ({exc}); use --no-figures for a numeric "
                          "report") from None
    # the drawn buffer encoded as savefig would, without redrawing
    return image_png(img, f"drawing {what} produced an empty picture; use --no-figures for "
                     "a numeric report", origin="upper", dpi=fig.dpi)


def image_png(img, empty_message: str, **imsave_options) -> bytes:
    """PNG bytes of the image array ``img``; :class:`RenderError` with ``empty_message``
    when it is empty or of one flat colour (a broken renderer, never a figure)."""
    from matplotlib.image import imsave

    if img is None or img.size == 0 or float(np.asarray(img)[..., :3].std()) < 1.0:
        raise RenderError(empty_message)
    buf = io.BytesIO()
    imsave(buf, img, format="png", **imsave_options)
    return buf.getvalue()


def _mm_axes(ax, *, fontsize: int = 7) -> None:
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]", fontsize=fontsize)
    ax.set_ylabel("y [mm]", fontsize=fontsize)
    ax.tick_params(labelsize=fontsize - 1)


def render_mesh(mesh, *, title: str) -> bytes:
    """The reed mesh on its planform (plate, port disk, seat land coloured, element edges),
    the clamp line in red."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    pts = np.asarray(mesh.points_m)[:, :2] * 1e3
    tri = np.asarray(mesh.triangles)[:, :3]
    region = np.zeros(len(tri), float)
    region[np.asarray(mesh.land_triangles, int)] = 2
    region[np.asarray(mesh.port_triangles, int)] = 1
    fig = _figure(6.6, 4.0)
    ax = fig.add_axes((0.1, 0.12, 0.62, 0.78))
    ax.tripcolor(pts[:, 0], pts[:, 1], tri, facecolors=region,
                 cmap=ListedColormap(REGION_COLOURS), vmin=-0.5, vmax=2.5,
                 edgecolors="#444444", linewidth=0.15)
    clamp = np.asarray(mesh.clamp_edges, int)
    if clamp.size:
        ax.add_collection(LineCollection(pts[clamp], colors="red", linewidths=2.5))
    _mm_axes(ax)
    ax.set_title(f"{title} reed: {len(tri)} triangles, {len(pts)} nodes", fontsize=9)
    handles = [Patch(color=c, label=n) for c, n in zip(REGION_COLOURS, ("plate", "port disk",
                                                                       "seat land"),
                                                        strict=True)]
    handles.append(Patch(color="red", label="clamp line"))
    fig.legend(handles=handles, loc="center left", bbox_to_anchor=(0.74, 0.5), fontsize=8,
               frameon=False)
    return _png(fig, f"the {title} mesh")


def _boundary_edges(tri: np.ndarray) -> np.ndarray:
    """The edges that belong to one triangle only (the planform outline and holes)."""
    edges = np.sort(np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    return unique[counts == 1]


def nodal_segments(pts: np.ndarray, tri: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Segments ``(n, 2, 2)`` of the zero line of the piecewise-linear field ``w`` on the
    triangles ``tri``: in every triangle whose vertices change sign, the line between the two
    edge crossings (linear interpolation)."""
    crossings = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        wa, wb = w[tri[:, a]], w[tri[:, b]]
        cut = wa * wb < 0.0
        t = np.where(cut, wa / np.where(cut, wa - wb, 1.0), 0.0)
        crossings.append((cut, pts[tri[:, a]] + t[:, None] * (pts[tri[:, b]] - pts[tri[:, a]])))
    segs = []
    for (c1, p1), (c2, p2) in ((crossings[0], crossings[1]), (crossings[1], crossings[2]),
                               (crossings[2], crossings[0])):
        both = c1 & c2
        segs.append(np.stack([p1[both], p2[both]], axis=1))
    return np.concatenate(segs, axis=0) if segs else np.zeros((0, 2, 2))


def render_modes(model, *, title: str, count: int = MODE_COUNT) -> bytes:
    """The first ``count`` plate modes, warped (exaggerated) and coloured by deflection, seen
    off-axis, over the flat planform outline (grey), nodal lines (``w = 0``) in black."""
    from matplotlib.tri import Triangulation
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    from fem.export import mode_shape_arrays

    fields = model.fields
    shapes = mode_shape_arrays(model)
    pts = np.asarray(fields.points_m)[:, :2] * 1e3
    tri = np.asarray(fields.triangles)[:, :3]
    mesh = Triangulation(pts[:, 0], pts[:, 1], tri)
    size = float(np.ptp(pts, axis=0).max())
    outline = pts[_boundary_edges(tri)]
    n = min(count, len(model.modes))
    fig = _figure(3.4 * n, 3.1)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.86, wspace=0.0)
    for k in range(n):
        w = np.asarray(shapes[f"mode_{k + 1}"], float)
        w = w / max(float(np.abs(w).max()), 1e-300)
        m = model.modes[k]
        ax = fig.add_subplot(1, n, k + 1, projection="3d", computed_zorder=False)
        surf = ax.plot_trisurf(mesh, 0.25 * size * w, cmap="coolwarm", vmin=-1.0, vmax=1.0,
                               linewidth=0.0, antialiased=False, shade=False, zorder=1)
        surf.set_array(w[tri].mean(axis=1))
        ax.add_collection3d(Line3DCollection(
            [np.column_stack([e, np.zeros(2)]) for e in outline], colors="0.55",
            linewidths=0.6, zorder=0))
        nodal = nodal_segments(pts, tri, w)
        if len(nodal):
            ax.add_collection3d(Line3DCollection(
                [np.column_stack([sg, np.zeros(2)]) for sg in nodal], colors="k",
                linewidths=1.2, zorder=2))
        ax.view_init(elev=VIEW_ELEVATION_DEG, azim=VIEW_AZIMUTH_DEG)
        ax.set_box_aspect((np.ptp(pts[:, 0]), np.ptp(pts[:, 1]), 0.5 * size), zoom=1.35)
        ax.set_axis_off()
        ax.set_title(f"{title} mode {k + 1}\n{m.frequency_hz:.0f} Hz, {m.mode_type}",
                     fontsize=9, y=0.98)
    fig.text(0.5, 0.01, "deflection: red up, blue down (normalised, exaggerated); grey: flat "
             "planform; black: nodal lines", ha="center", va="bottom", fontsize=8)
    return _png(fig, f"the {title} modes")


def _field_scalars(mesh) -> tuple[str | None, np.ndarray | None]:
    """A speed-like point array: a scalar named *speed*, else the magnitude of a vector."""
    data = mesh.point_data
    for name, arr in data.items():
        if "speed" in name and np.asarray(arr).ndim == 1:
            return name, np.asarray(arr, float)
    for name, arr in data.items():
        arr = np.asarray(arr, float)
        if arr.ndim == 2 and arr.shape[1] in (2, 3):
            return f"|{name}|", np.linalg.norm(arr, axis=1)
    for name, arr in data.items():
        return name, np.asarray(arr, float)
    return None, None


def _triangles(mesh) -> np.ndarray:
    """The cells of a meshio mesh as triangles (quads split along a diagonal)."""
    out = []
    for block in mesh.cells:
        data = np.asarray(block.data)
        if block.type == "triangle":
            out.append(data[:, :3])
        elif block.type == "quad":
            out += [data[:, [0, 1, 2]], data[:, [0, 2, 3]]]
    if not out:
        raise RenderError("flow field: no triangle or quad cells to draw")
    return np.vstack(out)


def render_fields(fields, *, title: str, focus) -> bytes:
    """2D flow fields at a few lifts (``[(lift_m, meshio mesh)]``, section coordinates), side
    by side, seen square-on and coloured by speed on one colour scale; ``focus(lift_m) ->
    (x0, x1, y0, y1)`` [m] frames the gap at that lift."""
    from matplotlib.tri import Triangulation

    frames = [np.asarray(focus(lift), float) * 1e3 for lift, _ in fields]
    scalars = [_field_scalars(mesh) for _, mesh in fields]
    names = {name for name, _ in scalars if name is not None}
    high = max((float(np.max(v)) for _, v in scalars if v is not None), default=1.0)
    height = 2.6                                    # axes height [in]; widths from the aspect
    widths = [min(max(height * (x1 - x0) / (y1 - y0), 1.2), 5.0) for x0, x1, y0, y1 in frames]
    left, gap, right, bottom, top = 0.5, 0.3, 1.0, 0.45, 0.5
    fig = _figure(left + sum(widths) + gap * (len(widths) - 1) + right, bottom + height + top)
    W, H = fig.get_size_inches()
    x = left
    shown = None
    for (lift, mesh), (_name, values), (x0, x1, y0, y1), w in zip(fields, scalars, frames,
                                                                 widths, strict=True):
        ax = fig.add_axes((x / W, bottom / H, w / W, height / H))
        x += w + gap
        pts = np.asarray(mesh.points, float)[:, :2] * 1e3
        grid = Triangulation(pts[:, 0], pts[:, 1], _triangles(mesh))
        if values is None:
            ax.triplot(grid, color="0.3", lw=0.2)
        else:
            shown = ax.tripcolor(grid, values, shading="gouraud", cmap="viridis", vmin=0.0,
                                 vmax=high)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        _mm_axes(ax)
        if ax is not fig.axes[0]:
            ax.set_ylabel("")
        ax.set_title(f"lift {lift * 1e3:.2f} mm", fontsize=8)
    if shown is not None:
        cax = fig.add_axes(((x - gap + 0.15) / W, bottom / H, 0.14 / W, height / H))
        fig.colorbar(shown, cax=cax).set_label(", ".join(sorted(names)), fontsize=8)
        cax.tick_params(labelsize=7)
    fig.suptitle(title, fontsize=9, y=1.0 - 0.06 / H, va="top")
    return _png(fig, title)
