"""Boundary layers: spacing, counts and normals on a box and a sphere (analytic values)."""

import numpy as np
import pytest
from hydrosph.preprocess import Box, PointCloud, Scene, Sphere

DP = 0.02
DOMAIN = ((-1, -1, -1), (1, 1, 1))


def boundary(geom, dim=3, **kw):
    s = Scene(dim, DP, DOMAIN)
    s.boundary(geom, **kw)
    return s.build()


@pytest.mark.parametrize("dim", [2, 3])
def test_box_outward_layers_are_exact_shells(dim):
    lo, hi = np.array([-0.4, -0.3, -0.2]), np.array([0.4, 0.3, 0.5])
    box = Box(lo, hi) if dim == 3 else Box(lo[[0, 2]], hi[[0, 2]])
    p = boundary(box, dim, layers=3, direction="outward")
    axes = [0, 2] if dim == 2 else [0, 1, 2]
    ext = (hi - lo)[axes]
    # Sharp-cornered shell: (box grown by 3 dp) minus box, in sites.
    expected = np.prod(ext / DP + 6) - np.prod(ext / DP)
    assert len(p) == round(expected)
    # Chebyshev distance to the box: layers at exactly dp/2, 3dp/2, 5dp/2.
    c, hs = 0.5 * (lo + hi), 0.5 * (hi - lo)
    d = (np.abs(p.position - c) - hs)[:, axes].max(axis=1)
    assert np.allclose(np.unique(np.round(d / DP, 9)), [0.5, 1.5, 2.5])
    # Face particles (outside along one axis only) carry the inward face normal.
    excess = (np.abs(p.position - c) - hs)[:, axes]
    face = np.count_nonzero(excess > 0, axis=1) == 1
    ax = np.argmax(excess[face], axis=1)
    expect = np.zeros((face.sum(), len(axes)))
    expect[np.arange(face.sum()), ax] = -np.sign(
        (p.position - c)[face][:, axes][np.arange(face.sum()), ax]
    )
    assert np.allclose(p.normal[face][:, axes], expect, atol=1e-6)
    assert np.allclose(np.linalg.norm(p.normal, axis=1), 1.0, atol=1e-6)


def test_box_inward_layers():
    box = Box((-0.4, -0.3, -0.2), (0.4, 0.3, 0.5))
    p = boundary(box, layers=2, direction="inward")
    inner = np.prod(np.array([0.8, 0.6, 0.7]) / DP - 4)
    assert len(p) == round(np.prod(np.array([0.8, 0.6, 0.7]) / DP) - inner)
    c = np.array([0.0, 0.0, 0.15])
    # Normals point out of the solid: away from the box centre on faces.
    assert np.all(np.einsum("ij,ij->i", p.normal, p.position - c) > 0)


def _layers_by_radius(p, c, R, direction):
    r = np.linalg.norm(p.position - c, axis=1)
    k = np.floor(np.abs(r - R) / DP).astype(int)
    return r, k


def test_sphere_lattice_layers():
    """Lattice-cut layers: layer k holds the sites at distance (k dp, (k+1) dp] from the
    sphere, about 4 pi r_k^2 dp / dp^3 of them (shell volume in sites, 5 % tolerance: the
    surface discrepancy of a shell of radius ~17 dp), so consecutive layers are dp apart
    on average; normals are radial to 1e-6 (gradient of the exact distance)."""
    c, R = np.array([0.011, -0.007, 0.003]), 0.35
    p = boundary(Sphere(c, R), layers=3, direction="outward")
    r, k = _layers_by_radius(p, c, R, "outward")
    assert r.min() > R and r.max() <= R + 3 * DP + 1e-12
    for j in range(3):
        r0, r1 = R + j * DP, R + (j + 1) * DP
        shell = 4 / 3 * np.pi * (r1**3 - r0**3) / DP**3
        assert abs(np.count_nonzero(k == j) - shell) <= 0.05 * shell
    mean_r = [r[k == j].mean() for j in range(3)]
    assert np.allclose(np.diff(mean_r), DP, rtol=0.05)
    radial = (p.position - c) / r[:, None]
    # Outward layers: the solid is outside, normals point to the centre.
    assert np.allclose(p.normal, -radial, atol=1e-6)


@pytest.mark.parametrize("dim", [2, 3])
def test_sphere_surface_layers(dim):
    """Surface layers: exactly at R - (k + 1/2) dp, particle spacing dp along the surface
    (median nearest-neighbour distance within 10 % of dp: Fibonacci points are not a
    lattice), normals radial."""
    from scipy.spatial import cKDTree

    c, R = np.array([0.0, 0.0, 0.1]), 0.3
    p = boundary(Sphere(c, R), dim, layers=3, direction="inward", method="surface")
    r = np.linalg.norm(p.position - c, axis=1)
    radii = np.unique(np.round(r, 12))
    assert np.allclose(radii, R - (np.arange(3)[::-1] + 0.5) * DP)
    for rk in radii:
        layer = p.position[np.isclose(r, rk)]
        d, _ = cKDTree(layer).query(layer, k=2)
        assert abs(np.median(d[:, 1]) / DP - 1.0) < 0.1
    assert np.allclose(p.normal, (p.position - c) / r[:, None], atol=1e-12)


def test_pointcloud_layers_shift_along_normals():
    u = np.random.default_rng(1).normal(size=(500, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    cloud = PointCloud(points=0.5 * u, normals=u)
    p = boundary(cloud, layers=3, direction="inward")
    r = np.linalg.norm(p.position, axis=1)
    assert np.allclose(np.sort(np.unique(np.round(r, 12))), [0.5 - 2 * DP, 0.5 - DP, 0.5])
    assert np.allclose(p.normal, p.position / r[:, None])


def test_layers_of_two_walls_meeting_do_not_duplicate():
    s = Scene(3, DP, DOMAIN)
    s.boundary(Box((-0.4, -0.4, -0.4), (0.4, 0.4, 0.4)), layers=3)
    s.boundary(Box((-0.4, -0.4, -0.4), (0.0, 0.4, 0.4)), layers=3)  # shares 5 walls
    p = s.build()
    keys = np.round(p.position / DP, 6)
    assert len(np.unique(keys, axis=0)) == len(p)


def test_plane_floor_layers_cover_the_domain_width():
    """A floor (solid below z = 0, cut to the domain): 3 inward layers of domain-width /
    dp particles each, at -dp/2, -3dp/2, -5dp/2, normals straight up."""
    from hydrosph.preprocess import Plane

    s = Scene(2, DP, ((0.0, 0.0, -0.1), (1.0, 0.0, 0.5)))
    s.boundary(Plane((0, 0, 0), (0, 0, 1), name="floor"), layers=3, direction="inward")
    p = s.build()
    assert len(p) == 3 * round(1.0 / DP)
    assert np.allclose(np.unique(np.round(p.position[:, 2], 12)), [-2.5 * DP, -1.5 * DP, -0.5 * DP])
    assert np.allclose(p.normal, (0, 0, 1))
