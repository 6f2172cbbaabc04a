"""translate / rotate / scale place an object without remeshing it."""

import numpy as np
import pytest
from hydrosph.preprocess import Box, Cylinder, Mesh, PointCloud, Scene, Sphere

from .conftest import icosphere_mesh

DP = 0.02


def fluid(geom, dim=3):
    s = Scene(dim, DP, ((-1, -1, -1), (1, 1, 1)))
    s.fill(geom)
    return s.build().position


def test_translate_by_whole_cells_shifts_the_particles():
    b = Box((-0.2, -0.2, -0.2), (0.2, 0.1, 0.3))
    p0, p1 = fluid(b), fluid(b.translate(0.1, -0.04, 0.2))
    assert np.allclose(np.sort(p1 + [-0.1, 0.04, -0.2], axis=0), np.sort(p0, axis=0))


def test_rotation_keeps_the_volume_and_the_original_object():
    b = Box((-0.3, -0.1, -0.06), (0.3, 0.1, 0.06))
    r = b.rotate(37, axis=(1, 2, 3))
    assert np.allclose(b.bounds(3)[0], (-0.3, -0.1, -0.06))  # unchanged
    n0, n1 = len(fluid(b)), len(fluid(r))
    # Surface tolerance as in test_counts: a fifth of the one-dp surface layer.
    surface = 2 * (0.6 * 0.2 + 0.6 * 0.12 + 0.2 * 0.12)
    assert abs(n1 - n0) * DP**3 <= 0.2 * surface * DP
    # A quarter turn about z maps the lattice onto itself: exactly the same count.
    assert len(fluid(b.rotate(90, axis=(0, 0, 1)))) == n0


def test_rotated_cylinder_equals_cylinder_with_turned_axis():
    c = Cylinder((0.1, 0, 0), 0.2, 0.6, axis=(0, 0, 1))
    turned = c.rotate(90, axis=(0, 1, 0), center=(0.1, 0, 0))
    direct = Cylinder((0.1, 0, 0), 0.2, 0.6, axis=(1, 0, 0))
    p = np.random.default_rng(0).uniform(-0.5, 0.5, size=(50_000, 3))
    assert np.allclose(turned.signed_distance(p, 3, DP), direct.signed_distance(p, 3, DP))


def test_uniform_scale_of_a_sphere_and_a_mesh():
    s = Sphere((0.1, 0, 0), 0.2).scale(2.0, center=(0, 0, 0))
    assert np.allclose(s.world_center, (0.2, 0, 0)) and np.isclose(s.world_radius, 0.4)
    v, f = icosphere_mesh(0.2)
    m = Mesh(vertices=v, faces=f).scale(2.0)
    assert np.isclose(m.volume(3), 8 * Mesh(vertices=v, faces=f).volume(3))


def test_anisotropic_scale_of_mesh_and_points():
    v, f = icosphere_mesh(1.0, subdivisions=3)
    m = Mesh(vertices=v, faces=f).scale((0.5, 0.3, 0.2), center=(0, 0, 0))
    lo, hi = m.bounds(3)
    assert np.allclose(hi, (0.5, 0.3, 0.2), rtol=1e-6)
    u = v / np.linalg.norm(v, axis=1, keepdims=True)
    pc = PointCloud(points=u, normals=u).scale((2, 1, 1), center=(0, 0, 0))
    # Normals transform with the inverse transpose: still perpendicular to the ellipsoid.
    n = pc.world_normals
    grad = pc.world_points / np.array([4.0, 1.0, 1.0])
    grad /= np.linalg.norm(grad, axis=1, keepdims=True)
    assert np.allclose(n, grad, atol=1e-12)


def test_rotate_about_default_center_is_in_place():
    b = Box((1, 1, 1), (2, 3, 4))
    r = b.rotate(180, axis=(0, 0, 1))
    assert np.allclose(r.bounds(3)[0], (1, 1, 1)) and np.allclose(r.bounds(3)[1], (2, 3, 4))


@pytest.mark.parametrize("factor", [0.0, -1.0, (1, 0, 1)])
def test_bad_scale(factor):
    from hydrosph.preprocess import PreprocessError

    with pytest.raises(PreprocessError, match="s: scale factor must be a positive number"):
        Sphere((0, 0, 0), 1.0, name="s").scale(factor)
