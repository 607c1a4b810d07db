"""Axisymmetric free-streamline flow: Stokes stream function FEM with a trial free surface.

Steady, incompressible, inviscid, irrotational flow in the meridian half-plane ``(r, z)``.
The Stokes stream function ``psi`` (``u_r = -(1/r) dpsi/dz``, ``u_z = (1/r) dpsi/dr``, volume
flow ``2 pi`` per unit of ``psi``) solves ``div((1/r) grad psi) = 0`` (``E^2 psi = 0``). It is
discretised with P2 triangles (scikit-fem) on the trial domain, meshed by gmsh once and then
morphed onto each new position of the free streamlines (:mod:`cfd.free_streamline_axi_mesh`).

Boundaries (``U = sqrt(2 dp0 / rho)`` is scaled to 1, ``Psi`` is the unknown flow):

* side B (the axis ``r = 0`` and, for a reed, the reed face): ``psi = 0``;
* side A (the port wall, a plate, a reservoir wall): ``psi = Psi``;
* inlet (a horizontal edge from the axis, far upstream): uniform axial flow
  ``psi = Psi r^2 / r_1^2``;
* free streamlines from the first sharp corner of each side (the separation corners):
  ``psi = const`` and ``|grad psi| / r = U``;
* the jet cut (``r = R`` for outward radial jets, ``z = Z`` for axial jets): natural condition
  (flow normal to the cut), far enough downstream that the jet is straight there.

Trial-free-surface iteration (the "Neumann trial" form, Garabedian's kinematic correction):
the dynamic condition is imposed on the trial free streamlines (``dpsi/dn = +-r U``, a natural
boundary term ``+-U int v ds``), the field is the sum ``psi_0 + Psi psi_1`` of two solves with
one LU factorisation, and every free-streamline node then moves by
``dn = (psi_target - psi) / (dpsi/dn)`` normal to the line, so that it lies on the streamline
it should be. A node moves along a fixed *spine* (the line's normal where it was meshed), so
nodes do not slide along the line and it cannot fold back (a move that would still fold it,
in a tight bend, moves along the current normals and re-bases the line). This alone does not
fix the angle at which a free streamline leaves its corner (the discrete problem accepts any
angle), so the nodes of a *departure zone* at each corner follow the asymptotic tangential
departure ``y = c rho^(3/2)`` off the wall's tangent line (Levi-Civita: the free streamline
leaves a sharp edge tangent to the wall with curvature ``~ rho^(-1/2)``), ``c`` set by the
first node after the zone. At side A's corner (the port edge, where the flow separates first)
the zone is about 1.5 corner cells and ``Psi`` is the value that puts its nodes on
``psi = Psi`` (least squares). At side B's corner (the reed edge) the zone is a fixed
``edge_zone`` fraction of the jet scale: with one ``Psi`` for two corners the height of the
radial jet is set only by the reed-edge condition, which the kinematic correction does not
see, and a zone of a few cells let the jet drift until the upper free streamline curled back
under the reed (h/d >= 0.27 over the default suction reed). The iteration stops when every
free node outside the zones is on its streamline to ``tolerance * Psi``.

References: Garabedian, "Calculation of axially symmetric cavities and jets", Pacific J. Math.
6 (1956) 611-684; Southwell & Vaisey, Phil. Trans. R. Soc. A 240 (1946) 117-161 (relaxation
solutions of free-streamline problems); Gurevich, *Theory of Jets in Ideal Fluids* (1965).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from cfd.errors import FlowConvergenceError, FlowError

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class FreeLine:
    """A free streamline: separation ``corner``, wall ``tangent`` there (flow direction),
    its ``initial`` polyline (from the corner outward) and its side (``"a"``: ``psi = Psi``;
    ``"b"``: ``psi = 0``)."""

    corner: np.ndarray
    tangent: np.ndarray
    initial: np.ndarray
    side: str


@dataclass(frozen=True)
class AxiProblem:
    """The fixed part of an axisymmetric free-streamline domain (lengths in any unit).

    ``wall_a``: vertices from the inlet's outer end along side A to its separation corner
    (``psi = Psi``); ``wall_b``: vertices from the inlet's axis end ``(0, z_in)`` along side B
    to its separation corner (``psi = 0``), or ``None`` when side B is the axis up to the cut
    (a round jet). ``cut``: ``("r", R)`` (outward jet, cut at ``r = R``) or ``("z", Z)``
    (axial jet, cut at ``z = Z``). ``tags_a``/``tags_b``: tag of each wall edge (``"reed"``
    marks the edges whose pressure force is the reed force). ``scale``: the jet length scale
    the mesh is graded with.
    """

    wall_a: np.ndarray
    wall_b: np.ndarray | None
    lines: tuple[FreeLine, ...]
    cut: tuple[str, float]
    scale: float
    tags_a: tuple[str, ...] = ()
    tags_b: tuple[str, ...] = ()
    name: str = "section"
    background: float | None = None


@dataclass
class AxiSolution:
    """Converged trial domain and field (``U = 1``): ``flow`` ``= Psi`` (``Q = 2 pi Psi``)."""

    flow: float
    lines: dict
    mesh: object
    basis: object
    psi: np.ndarray
    iterations: int
    residual: float
    history: list = field(default_factory=list)
    remeshes: int = 1

    @property
    def flow_area(self) -> float:
        """``Q / U = 2 pi Psi`` (3D effective flow area)."""
        return 2.0 * math.pi * self.flow

    def face_integral(self, tag: str, integrand) -> float:
        """``2 pi int integrand(q, u_r, u_z, n_r, n_z) r ds`` over the boundary ``tag``."""
        from skfem import FacetBasis, Functional

        facets = self.mesh.boundaries.get(tag)
        if facets is None or len(facets) == 0:
            return 0.0
        fb = FacetBasis(self.mesh, self.basis.elem, facets=facets, intorder=6)
        field_ = fb.interpolate(self.psi)

        @Functional
        def form(w):
            r = w.x[0]
            gr, gz = w["psi"].grad
            ur, uz = -gz / r, gr / r
            q = np.sqrt(ur * ur + uz * uz)
            return integrand(q, ur, uz, w.n[0], w.n[1]) * r

        return 2.0 * math.pi * float(form.assemble(fb, psi=field_))


def _resample(pts: np.ndarray, spacing, length: float) -> np.ndarray:
    """``pts`` (a polyline from its corner) resampled by arclength up to ``length`` (the
    last segment extended straight if the polyline is shorter), node spacing ``spacing(s)``."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    out = [0.0]
    while out[-1] < length:
        out.append(out[-1] + spacing(out[-1]))
    sn = np.array(out) * (length / out[-1])
    x = np.interp(sn, s, pts[:, 0])
    y = np.interp(sn, s, pts[:, 1])
    beyond = sn > s[-1]
    if np.any(beyond):
        t = (pts[-1] - pts[-2]) / seg[-1]
        x[beyond] = pts[-1, 0] + (sn[beyond] - s[-1]) * t[0]
        y[beyond] = pts[-1, 1] + (sn[beyond] - s[-1]) * t[1]
    return np.column_stack([x, y])


def _cut_length(pts: np.ndarray, cut) -> float:
    """Arclength along ``pts`` to the cut line (extrapolating the last segment)."""
    axis, value = cut
    k = 0 if axis == "r" else 1
    c = pts[:, k] - value
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    sign = np.sign(c[0]) if c[0] != 0 else -1.0
    cross = np.flatnonzero(np.sign(c[1:]) != sign)
    if cross.size:
        i = int(cross[0])
        frac = c[i] / (c[i] - c[i + 1])
        return float(s[i] + frac * seg[i])
    t = (pts[-1] - pts[-2]) / seg[-1]
    if abs(t[k]) < 1e-6 or np.sign(-c[-1]) != np.sign(t[k]):
        raise FlowConvergenceError("axisymmetric free streamline: a free streamline turns "
                                   "away from the jet cut (no jet reaches the outlet)")
    return float(s[-1] + (-c[-1]) / t[k])


def _normals(pts: np.ndarray, outward_left: bool) -> np.ndarray:
    tan = np.zeros_like(pts)
    tan[1:-1] = pts[2:] - pts[:-2]
    tan[0] = pts[1] - pts[0]
    tan[-1] = pts[-1] - pts[-2]
    tan /= np.linalg.norm(tan, axis=1)[:, None]
    right = np.column_stack([tan[:, 1], -tan[:, 0]])
    return -right if outward_left else right


def _spines(pts: np.ndarray, cut) -> np.ndarray:
    """Fixed directions the free nodes move along: the unit normals of ``pts`` (the base line),
    the last one along the cut line, so the last node stays on the cut."""
    tan = np.zeros_like(pts)
    tan[1:-1] = pts[2:] - pts[:-2]
    tan[0] = pts[1] - pts[0]
    tan[-1] = pts[-1] - pts[-2]
    tan /= np.linalg.norm(tan, axis=1)[:, None]
    out = np.column_stack([-tan[:, 1], tan[:, 0]])
    out[-1] = (0.0, 1.0) if cut[0] == "r" else (1.0, 0.0)
    return out


@dataclass
class _Line:
    """A trial free streamline: node ``i`` at ``base[i] + eta[i] * spine[i]`` (``base`` its
    position when meshed, ``arc`` the arclength along it); the nodes before ``first`` are the
    departure zone (on ``eta = c s^(3/2)``, ``c`` set by node ``first``)."""

    base: np.ndarray
    spine: np.ndarray
    eta: np.ndarray
    arc: np.ndarray
    first: int
    tangent: np.ndarray

    @classmethod
    def start(cls, pts, *, spacing, cut, zone: float, tangent) -> _Line:
        pts = _resample(pts, spacing, _cut_length(pts, cut))
        pts[-1, 0 if cut[0] == "r" else 1] = cut[1]
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        return cls(base=pts, spine=_spines(pts, cut), eta=np.zeros(len(pts)), arc=arc,
                   first=max(int(np.searchsorted(arc, zone)), 2),
                   tangent=np.asarray(tangent, dtype=float))

    @property
    def points(self) -> np.ndarray:
        return self.base + self.eta[:, None] * self.spine

    def move(self, dn: np.ndarray, normals: np.ndarray) -> bool:
        """Move the nodes after the corner by ``dn`` along ``normals`` (projected on their
        spines), then put the departure zone back on ``c s^(3/2)``. Where spines converge (a
        tight bend) this could fold the line: then the nodes move along ``normals`` instead
        and the line is re-based on its new position (``False``: remesh)."""
        before = self.points
        cos = np.einsum("ij,ij->i", normals[1:], self.spine[1:])
        cos = np.where(np.abs(cos) < 0.3, np.copysign(0.3, cos), cos)
        self.eta[1:] += dn / cos
        seg = np.diff(self.points, axis=0)
        moved = True
        if np.any(np.einsum("ij,ij->i", seg[1:], seg[:-1]) <= 0.0):
            self.base = before + np.vstack([[0.0, 0.0], dn[:, None] * normals[1:]])
            self.eta[:] = 0.0
            moved = False
        k = self.first
        # on y = c s^(3/2) off the wall's tangent line (arclength for the wall-wise distance:
        # equal to leading order), projected on the spines
        t = self.tangent
        normal = np.array([-t[1], t[0]])
        pts = self.points
        c = float((pts[k] - pts[0]) @ normal) / self.arc[k] ** 1.5
        s = self.arc[1:k]
        target = pts[0] + np.outer(s, t) + np.outer(c * s**1.5, normal)
        self.eta[1:k] = np.einsum("ij,ij->i", target - self.base[1:k], self.spine[1:k])
        return moved


def _field(trial, mesh, planar: bool):
    """``psi_0`` (the trial free lines' natural terms, ``Psi = 0``) and ``psi_1`` (the unit
    flow's Dirichlet data, no natural term) on ``mesh``: one assembly and factorisation."""
    from scipy.sparse.linalg import splu
    from skfem import Basis, BilinearForm, ElementTriP2, FacetBasis, LinearForm, asm
    from skfem.helpers import dot, grad

    @BilinearForm
    def stokes(u, v, w):
        if planar:  # the planar stream function (a check of the same iteration)
            return dot(grad(u), grad(v))
        return dot(grad(u), grad(v)) / w.x[0]

    @LinearForm
    def unit(v, w):
        return v

    basis = Basis(mesh, ElementTriP2(), intorder=4)
    K = asm(stokes, basis).tocsr()
    rhs = np.zeros(basis.N)
    for side, sign in (("a", 1.0), ("b", -1.0)):
        if f"free_{side}" in mesh.boundaries:
            fbasis = FacetBasis(mesh, basis.elem, facets=mesh.boundaries[f"free_{side}"],
                                intorder=4)
            rhs += sign * asm(unit, fbasis)
    free, fixed, g1 = trial.free, trial.fixed, trial.lifting
    lu = splu(K[free][:, free].tocsc())
    psi0 = np.zeros(basis.N)
    psi0[free] = lu.solve(rhs[free])
    psi1 = g1.copy()
    psi1[free] = lu.solve(-(K[free][:, fixed] @ g1[fixed]))
    return basis, psi0, psi1


def solve_axisymmetric(problem: AxiProblem, *, resolution: float = 1.0,
                       tolerance: float = 1e-6, max_iterations: int = 60,
                       relaxation: float = 1.0, label: str = "",
                       planar: bool = False, corner_fraction: float = 0.015,
                       edge_zone: float = 0.2, initial_lines: dict | None = None,
                       callback=None) -> AxiSolution:
    """Iterate the trial free streamlines of ``problem`` to convergence.

    ``resolution`` scales every mesh size (0.5 halves them). The departure zone of side A
    is ``corner_fraction * l * resolution`` (shrinks with the mesh), that of side B
    ``edge_zone * l`` (fixed; module docstring). ``initial_lines`` (side -> polyline from the
    corner, e.g. the lines of a neighbouring lift) replaces the problem's first guess.
    ``callback(iteration, lines, flow, mismatch)`` is called after each iteration. Raises
    :class:`~cfd.errors.FlowConvergenceError` (naming ``label``) when the free-node
    streamline mismatch does not fall below ``tolerance * Psi`` in ``max_iterations``.
    """
    from cfd.free_streamline_axi_mesh import make_trial_mesh

    ell = problem.scale
    sizes = (0.01 * ell * resolution, 0.08 * ell * resolution,
             (problem.background or 0.25 * ell) * resolution)
    zones = {"a": corner_fraction * ell * resolution,
             "b": max(corner_fraction * ell * resolution, edge_zone * ell)}

    def spacing(s):
        return min(sizes[1], sizes[0] + 0.12 * s)

    tangents = {fl.side: fl.tangent for fl in problem.lines}
    start = {fl.side: np.array(fl.initial, dtype=float) for fl in problem.lines}
    start.update({k: np.asarray(v, dtype=float) for k, v in (initial_lines or {}).items()})
    history, trial, remeshes = [], None, 0
    residual = float("inf")
    lines: dict[str, _Line] = {}
    folded = False
    for it in range(1, max_iterations + 1):
        mesh = None
        if trial is not None:  # morph the mesh onto the moved lines, or remesh there
            start = {s: ln.points for s, ln in lines.items()}
            if not folded:
                mesh = trial.mesh_at(problem, start)
        if mesh is None:
            lines = {s: _Line.start(p, spacing=spacing, cut=problem.cut, zone=zones[s],
                                    tangent=tangents[s]) for s, p in start.items()}
            trial = make_trial_mesh(problem, {s: ln.base for s, ln in lines.items()},
                                    sizes=sizes, planar=planar, label=label, iteration=it)
            mesh, remeshes = trial.mesh0, remeshes + 1
        basis, psi0, psi1 = _field(trial, mesh, planar)
        flow = _flow(psi0, psi1, trial.line_nodes["a"][: lines["a"].first - 1])
        if not flow > 0.0:
            raise FlowConvergenceError(f"axisymmetric free streamline{label}: no positive flow "
                                       f"at iteration {it}")
        psi = psi0 + flow * psi1
        residual, folded = 0.0, False
        for side, line in lines.items():
            target = flow if side == "a" else 0.0
            pts = line.points
            values = psi[trial.line_nodes[side]]
            mismatch = np.abs(values[line.first - 1:] - target)
            residual = max(residual, float(np.max(mismatch)) / flow)
            normals = _normals(pts, outward_left=(side == "b") != trial.reverse)
            gn = (1.0 if side == "a" else -1.0) * (1.0 if planar else pts[1:, 0])
            # a node moves at most 0.1 l, and at most a fifth of its distance from the corner
            # (the departure angle changes by < 12 degrees per iteration)
            limit = np.minimum(0.1 * ell, 0.2 * line.arc[1:])
            folded |= not line.move(relaxation * np.clip((target - values) / gn, -limit, limit),
                                    normals)
        history.append((flow, residual))
        if callback is not None:
            callback(it, {s: ln.points for s, ln in lines.items()}, flow, residual)
        logger.debug("axisymmetric free streamline%s: iteration %d, Psi %.9g, mismatch %.2e",
                     label, it, flow, residual)
        if residual < tolerance:
            return AxiSolution(flow=flow, lines={s: ln.points for s, ln in lines.items()},
                               mesh=mesh, basis=basis, psi=psi, iterations=it,
                               residual=residual, history=history, remeshes=remeshes)
    raise FlowConvergenceError(f"axisymmetric free streamline{label}: not converged in "
                               f"{max_iterations} iterations (streamline mismatch "
                               f"{residual:.2e} of the flow, tolerance {tolerance:.1e})")


def _flow(psi0, psi1, nodes) -> float:
    """``Psi`` that puts side A's departure-zone nodes on ``psi = Psi`` (least squares)."""
    c1 = psi1[nodes] - 1.0
    return -float(psi0[nodes] @ c1) / float(c1 @ c1)


def initial_line(corner, tangent, turn_to, radius: float, length: float,
                 ccw: bool | None = None) -> np.ndarray:
    """A first trial free streamline: from ``corner`` along ``tangent``, turning through a
    circular arc of ``radius`` to the direction ``turn_to`` (the short way, or
    counter-clockwise if ``ccw``), then straight for ``length``."""
    corner = np.asarray(corner, dtype=float)
    t0 = np.asarray(tangent, dtype=float)
    t1 = np.asarray(turn_to, dtype=float)
    a0, a1 = math.atan2(t0[1], t0[0]), math.atan2(t1[1], t1[0])
    turn = (a1 - a0 + math.pi) % (2.0 * math.pi) - math.pi
    if ccw is not None:
        turn = turn % (2.0 * math.pi) if ccw else -((-turn) % (2.0 * math.pi))
    if abs(turn) < 1e-12:
        return corner + np.outer(np.linspace(0.0, length, 12), t0)
    n = 24
    sign = 1.0 if turn >= 0 else -1.0
    centre = corner + sign * radius * np.array([-t0[1], t0[0]])
    angles = a0 - sign * math.pi / 2 + np.linspace(0.0, turn, n)
    arc = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
    arc[0] = corner
    end = arc[-1]
    tail = end + np.outer(np.linspace(0.0, length, 8)[1:], t1)
    return np.vstack([arc, tail])


def plane_wall_orifice(*, reservoir_ratio: float = 8.0, depth_ratio: float = 3.0,
                       jet_length_ratio: float = 4.0) -> AxiProblem:
    """A sharp-edged circular orifice (radius 1) in a plane wall ``z = 0``, fed from a
    cylindrical reservoir of radius ``reservoir_ratio`` and depth ``depth_ratio *
    reservoir_ratio`` (uniform inflow at its bottom), the jet going up along the axis and cut
    at ``z = jet_length_ratio``. ``Cc = 2 Psi`` (jet area over orifice area, ``U = 1``); in the
    planar solve (``planar=True``) the same polygon is a slot of half-width 1 in a channel of
    half-width ``reservoir_ratio`` and ``Cc = Psi`` (von Mises 1917)."""
    b = float(reservoir_ratio)
    z = float(jet_length_ratio)
    line = FreeLine(corner=np.array([1.0, 0.0]), tangent=np.array([-1.0, 0.0]),
                    initial=initial_line((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), 0.2, z),
                    side="a")
    return AxiProblem(wall_a=np.array([(b, -depth_ratio * b), (b, 0.0), (1.0, 0.0)]),
                      wall_b=None, lines=(line,), cut=("z", z), scale=1.0,
                      name="plane_wall_orifice")


def reed_problem(section, *, cut_jets: float = 4.0) -> AxiProblem:
    """The free-streamline problem of an axisymmetric reed section (developed inlet).

    Side A runs from the inlet up the port wall to the port edge, side B up the axis and out
    along the reed face to the reed edge (``geometry.sections`` vertex order). The walls
    past the separation corners (seat land, recess, reed back) are in dead water and do not
    enter. The jets are cut at ``r = b + cut_jets * l`` with ``l = min(h, d / 4)`` (the jet
    thickness scale).
    """
    if section.kind != "axisymmetric":
        raise FlowError(f"flow section {section.name!r}: expected an axisymmetric section, "
                        f"got {section.kind!r}")
    if section.inlet != "developed":
        raise FlowError(f"flow section {section.name!r} at lift {section.lift_m:.6g} m: the "
                        "axisymmetric potential solver supports inlet = 'developed' only "
                        "(the plenum-fed section is planar-only in this backend)")
    v = section.vertices_m
    n = len(v)
    inlets = section.edges_tagged("inlet")
    if len(inlets) != 1:
        raise FlowError(f"flow section {section.name!r}: expected one inlet edge, found "
                        f"{len(inlets)}")
    i = inlets[0]
    start, end = v[i], v[(i + 1) % n]
    if abs(start[0]) > 1e-12 * section.size_m or abs(start[1] - end[1]) > 1e-12 * section.size_m:
        raise FlowError(f"flow section {section.name!r}: the inlet must be a horizontal edge "
                        "starting on the axis")
    sharp = set(section.sharp_corners)

    def walk(step):
        k = (i + 1) % n if step > 0 else i
        pts, tags = [v[k]], []
        for _ in range(n):
            edge = k if step > 0 else (k - 1) % n
            k = (k + step) % n
            tag = section.edge_tags[edge]
            if tag in ("inlet", "outlet"):
                raise FlowError(f"flow section {section.name!r}: side walk reached the "
                                f"{tag} before a sharp corner")
            pts.append(v[k])
            tags.append("axis" if tag == "symmetry" else tag)
            if k in sharp:
                return np.array(pts), tuple(tags)
        raise FlowError(f"flow section {section.name!r}: the boundary walk did not end")

    wall_a, tags_a = walk(+1)
    wall_b, tags_b = walk(-1)
    a_corner, b_corner = wall_a[-1], wall_b[-1]
    t_a = wall_a[-1] - wall_a[-2]
    t_a /= np.linalg.norm(t_a)
    t_b = wall_b[-1] - wall_b[-2]
    t_b /= np.linalg.norm(t_b)
    h = section.lift_m
    d = section.port_width_m
    # first guess: the jet leaves the reed edge about as thick as a sharp-edged curtain jet
    # (or the port jet spread over the reed circumference), the lower free streamline
    # turning under it
    a_port = math.pi * d * d / 4.0
    thick = min(0.61 * math.pi * d * h, a_port) / (2.0 * math.pi * b_corner[0])
    ell = min(h, d / 4.0)
    r_cut = max(b_corner[0], a_corner[0]) + cut_jets * ell
    radial = np.array([1.0, 0.0])
    gap = max(b_corner[1] - a_corner[1], 1e-3 * ell)
    bend = max(gap - thick, 0.3 * min(gap, ell))
    line_a = FreeLine(corner=a_corner, tangent=t_a, side="a",
                      initial=initial_line(a_corner, t_a, radial, bend, r_cut))
    line_b = FreeLine(corner=b_corner, tangent=t_b, side="b",
                      initial=initial_line(b_corner, t_b, radial, 0.3 * ell, r_cut))
    return AxiProblem(wall_a=wall_a, wall_b=wall_b, lines=(line_a, line_b), cut=("r", r_cut),
                      scale=ell, tags_a=tags_a, tags_b=tags_b, name=section.name,
                      background=max(0.25 * ell, d / 12.0))


def borda_tube(*, wall_thickness: float = 0.05, reservoir_ratio: float = 8.0,
               jet_length_ratio: float = 4.0) -> AxiProblem:
    """Borda's re-entrant tube (inner radius 1, wall ``t``) standing in a cylindrical
    reservoir of radius and depth ``reservoir_ratio`` (uniform inflow at its top), the jet
    leaving the outer lip corner ``(1 + t, 0)`` and going down the tube, cut at
    ``z = -jet_length_ratio``. ``Cc = 2 Psi / (1 + t)^2``; by the momentum theorem
    ``Cc = 1/2 + Cc^2 (1 + t)^2 / (2 B^2)`` in a reservoir of radius ``B`` (1/2 as
    ``B -> infinity``; Batchelor, sec. 6.13)."""
    c = 1.0 + float(wall_thickness)
    b = float(reservoir_ratio)
    z = float(jet_length_ratio)
    rj = 0.72 * c
    line = FreeLine(corner=np.array([c, 0.0]), tangent=np.array([0.0, 1.0]), side="a",
                    initial=initial_line((c, 0.0), (0.0, 1.0), (0.0, -1.0), 0.5 * (c - rj), z,
                                         ccw=True))
    return AxiProblem(wall_a=np.array([(b, b), (b, -b), (c, -b), (c, 0.0)]), wall_b=None,
                      lines=(line,), cut=("z", -z), scale=1.0, name="borda_tube")
