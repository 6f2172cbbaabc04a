"""The report's flood-fill unfill of a closed point-cloud hull."""

import numpy as np
import pytest
from hydrosph.preprocess import Box, PointCloud, PreprocessError, Scene
from scipy.spatial import cKDTree

DP = 0.02


def fibonacci_hull(center, radius, spacing):
    n = int(round(4 * np.pi * radius**2 / spacing**2))
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    u = np.column_stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z])
    return center + radius * u, u


@pytest.mark.parametrize("dim", [2, 3])
def test_flood_unfill_leaves_no_fluid_inside_and_none_missing_outside(dim):
    c, R = np.array([0.013, 0.0, -0.007]), 0.31
    if dim == 3:
        pts, nrm = fibonacci_hull(c, R, DP)
    else:
        a = np.linspace(0, 2 * np.pi, int(2 * np.pi * R / DP), endpoint=False)
        nrm = np.column_stack([np.cos(a), np.zeros_like(a), np.sin(a)])
        pts = c + R * nrm
    hull = PointCloud(points=pts, normals=nrm, name="ship")
    tank = Box((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)) if dim == 3 else Box((-0.5, -0.5), (0.5, 0.5))
    s = Scene(dim, DP, ((-0.6, -0.6, -0.6), (0.6, 0.6, 0.6)))
    s.fill(tank)
    s.unfill(hull)
    p = s.build()
    fluid = p.position[p.kind == 0]
    # No fluid inside the hull.
    assert np.linalg.norm(fluid - c, axis=1).min() >= R
    # None missing outside: every tank site outside the hull and farther than dp from
    # every hull point is still fluid (the spheres of dp around the points are removed).
    s2 = Scene(dim, DP, ((-0.6, -0.6, -0.6), (0.6, 0.6, 0.6)))
    s2.fill(tank)
    sites = s2.build().position
    d, _ = cKDTree(pts).query(sites)
    expected = sites[(np.linalg.norm(sites - c, axis=1) > R) & (d > DP)]
    assert len(fluid) == len(expected)
    assert np.array_equal(
        np.unique(np.round(fluid / DP, 6), axis=0), np.unique(np.round(expected / DP, 6), axis=0)
    )


def test_hull_with_a_gap_is_reported_as_a_leak():
    pts, nrm = fibonacci_hull(np.zeros(3), 0.3, DP)
    keep = pts[:, 2] < 0.25  # cut a cap off: a hole of ~0.3 m
    hull = PointCloud(points=pts[keep], normals=nrm[keep], seed=(0, 0, 0), name="hull")
    s = Scene(3, DP, ((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)))
    s.fill(Box((-0.4, -0.4, -0.4), (0.4, 0.4, 0.4)))
    s.unfill(hull)
    with pytest.raises(PreprocessError, match="hull: the flood .* leaked"):
        s.build()


def test_seed_on_the_hull_is_refused():
    pts, nrm = fibonacci_hull(np.zeros(3), 0.3, DP)
    hull = PointCloud(points=pts, normals=nrm, seed=(0.3, 0, 0), name="hull")
    s = Scene(3, DP, ((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)))
    s.fill(Box((-0.4, -0.4, -0.4), (0.4, 0.4, 0.4)))
    s.unfill(hull)
    with pytest.raises(PreprocessError, match="within dp of the hull"):
        s.build()


def test_hull_from_xyz_file_with_layers(tmp_path):
    pts, nrm = fibonacci_hull(np.array([0.0, 0.0, 0.0]), 0.3, DP)
    f = tmp_path / "ship.xyz"
    np.savetxt(f, np.column_stack([pts, nrm]), header="x y z nx ny nz")
    hull = PointCloud(f)
    assert hull.name == "ship.xyz"
    s = Scene(3, DP, ((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)))
    s.fill(Box((-0.4, -0.4, -0.4), (0.4, 0.4, 0.4)))
    s.unfill(hull, distance=DP)
    # Three layers shrunk along the normals (the report's ship): the innermost is 2 dp in.
    s.boundary(hull, layers=3, direction="inward", group=2)
    p = s.build()
    b = p.position[p.kind == 1]
    assert len(b) == 3 * len(pts)
    assert np.isclose(np.linalg.norm(b, axis=1).min(), 0.3 - 2 * DP)
    assert np.all(p.group[p.kind == 1] == 2)


def test_repeated_hull_points_do_not_make_coincident_particles():
    pts, nrm = fibonacci_hull(np.zeros(3), 0.3, DP)
    hull = PointCloud(points=np.vstack([pts, pts[:10]]), normals=np.vstack([nrm, nrm[:10]]))
    s = Scene(3, DP, ((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)))
    s.boundary(hull, layers=2, direction="inward")
    assert len(s.build()) == 2 * len(pts)
