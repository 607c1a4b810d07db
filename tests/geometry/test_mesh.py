"""Mesh quality, tags, the port-centre node, the size field, and the conversions."""

from __future__ import annotations

import numpy as np
import pytest

from geometry import GeometryError, mesh_reed
from tests.geometry.conftest import PORT, W


@pytest.fixture(scope="module")
def mesh(sample_reed):
    return mesh_reed(sample_reed, element_size_m=5e-4, refined_size_m=2.5e-4)


@pytest.fixture(scope="module")
def mesh_p2(sample_reed):
    return mesh_reed(sample_reed, element_size_m=1e-3, refined_size_m=5e-4, order=2)


def test_quality_and_orientation(mesh):
    assert mesh.min_angle_deg > 20  # the quality bound
    assert mesh.triangle_areas_m2.min() > 0  # no inverted (all counter-clockwise)
    assert len(np.unique(mesh.triangles)) == mesh.n_vertices == len(mesh.points_m)


def test_tags_present_and_consistent(mesh, sample_reed):
    assert len(mesh.clamp_edges) and len(mesh.port_triangles) and len(mesh.land_triangles)
    clamp_pts = mesh.points_m[mesh.clamp_edges]
    assert np.abs(clamp_pts[..., 0]).max() < 1e-12  # the clamp edge is x = 0
    assert mesh.clamp_length_m == pytest.approx(W, rel=1e-12)  # straight edge: exact
    assert not np.intersect1d(mesh.port_triangles, mesh.land_triangles).size
    # every port triangle inside the port disk, every land triangle in the ring (tolerance:
    # round-off of gmsh's node coordinates, 1e-12 m)
    cx, cy = PORT.center_m
    for tris, r_in, r_out in ((mesh.port_triangles, 0, PORT.radius_m),
                              (mesh.land_triangles, PORT.radius_m,
                               PORT.radius_m + PORT.seat_land_width_m)):
        p = mesh.points_m[mesh.triangles[tris]]
        r = np.hypot(p[..., 0] - cx, p[..., 1] - cy)
        assert r.max() <= r_out + 1e-12 and r.mean(axis=1).min() >= r_in - 1e-12
    # meshed disk and ring areas: polygonal circles, O(h^2) below exact (rel 2e-3 at 0.25 mm)
    assert mesh.port_area_m2 == pytest.approx(PORT.area_m2, rel=2e-3)
    ring = np.pi * ((PORT.radius_m + PORT.seat_land_width_m) ** 2 - PORT.radius_m ** 2)
    assert mesh.land_area_m2 == pytest.approx(ring, rel=5e-3)
    assert mesh.area_m2 == pytest.approx(sample_reed.area_m2, rel=1e-3)


def test_port_centre_is_a_node(mesh):
    assert np.array_equal(mesh.points_m[mesh.port_center_node], PORT.center_m)
    assert mesh.port_center_node in mesh.triangles[mesh.port_triangles]


def test_size_field_is_finer_near_clamp_and_port(mesh):
    e = mesh.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    mid = mesh.points_m[e].mean(axis=1)
    length = np.linalg.norm(np.diff(mesh.points_m[e], axis=1)[:, 0], axis=1)
    near_clamp = length[mid[:, 0] < 2e-4].mean()
    middle = length[(mid[:, 0] > 6e-3) & (mid[:, 0] < 9e-3) & (np.abs(mid[:, 1]) < 3e-3)].mean()
    assert near_clamp < 0.7 * middle  # refined 0.25 mm vs 0.5 mm away from features
    assert middle == pytest.approx(5e-4, rel=0.3)


def test_skfem_conversion(mesh):
    from skfem import Basis, ElementTriP1, Functional

    sk = mesh.to_skfem()
    assert sk.nvertices == mesh.n_vertices and sk.nelements == len(mesh.triangles)
    facets = sk.facets[:, sk.boundaries["clamp"]]
    assert np.abs(sk.p[0, facets]).max() < 1e-12 and len(sk.boundaries["clamp"]) == len(
        mesh.clamp_edges)
    assert np.array_equal(sk.p[:, mesh.port_center_node], PORT.center_m)
    one = Functional(lambda w: 1.0 + 0 * w.x[0])
    area = one.assemble(Basis(sk, ElementTriP1()))
    port = one.assemble(Basis(sk, ElementTriP1(), elements=sk.subdomains["port"]))
    assert area == pytest.approx(mesh.area_m2, rel=1e-12)
    assert port == pytest.approx(mesh.port_area_m2, rel=1e-12)


def test_meshio_round_trip(mesh, tmp_path):
    import meshio

    path = tmp_path / "reed.msh"
    mesh.to_meshio().write(path, file_format="gmsh22", binary=False)
    back = meshio.read(path)
    phys = back.cell_data_dict["gmsh:physical"]
    assert (phys["triangle"] == 11).sum() == len(mesh.port_triangles)
    assert (phys["triangle"] == 12).sum() == len(mesh.land_triangles)
    assert len(back.cells_dict["line"]) == len(mesh.clamp_edges)


def test_quadratic_mesh(mesh_p2, sample_reed):
    m = mesh_p2
    assert m.order == 2 and m.triangles_p2.shape == (len(m.triangles), 6)
    assert np.array_equal(m.triangles_p2[:, :3], m.triangles)
    assert m.triangles.max() < m.n_vertices <= m.triangles_p2[:, 3:].min()
    # mid-nodes: at the edge midpoint inside; on the arc at the curved tip (|r - R| ~ 1e-12)
    p = m.points_m
    for a, b, c in ((0, 1, 3), (1, 2, 4), (2, 0, 5)):
        ia, ib, ic = m.triangles_p2[:, a], m.triangles_p2[:, b], m.triangles_p2[:, c]
        off = np.linalg.norm(p[ic] - (p[ia] + p[ib]) / 2, axis=1)
        assert np.median(off) < 1e-12
    tip = p[p[:, 0] > 0.0155 + 1e-9]
    r = np.hypot(tip[:, 0] - 0.0155, tip[:, 1])
    assert np.abs(r[r > W / 2 - 1e-6] - W / 2).max() < 1e-12
    sk = m.to_skfem()  # linear view, same vertex numbering
    assert sk.nvertices == m.n_vertices
    assert m.to_meshio().cells[1].type == "triangle6"


@pytest.mark.parametrize("kwargs, word", [
    ({"element_size_m": 0.0, "refined_size_m": 1e-4}, "element_size_m"),
    ({"element_size_m": 1e-4, "refined_size_m": 2e-4}, "refined_size_m"),
    ({"element_size_m": 5e-4, "refined_size_m": 2.5e-4, "order": 3}, "order"),
    ({"element_size_m": 1.0, "refined_size_m": 2.5e-4}, "larger than the reed"),
])
def test_bad_mesh_sizes(tongue, kwargs, word):
    with pytest.raises(GeometryError, match=word):
        mesh_reed(tongue, **kwargs)
