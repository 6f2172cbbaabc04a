"""Fluid counts against volume / dp^d for every primitive, 2D and 3D.

A lattice of spacing dp inside a shape holds V/dp^d sites up to a surface discrepancy.
For shapes whose faces lie on the lattice's cell faces the count is exact. For curved
shapes the lattice-point discrepancy of a smooth convex body is a small fraction of its
surface layer (it grows slower than the surface, r^(d-1), and fluctuates in sign; a
centre of high lattice symmetry makes it largest). We require
|N dp^d - V| <= 0.2 * (surface measure) * dp, a fifth of the one-dp surface layer: a
surface placed half a cell off (the typical bug: sites at i dp instead of (i + 1/2) dp,
or <= instead of <) shows as 0.5 and fails.
"""

import numpy as np
import pytest
from hydrosph.preprocess import Box, Cylinder, Plane, Polygon, Prism, Scene, Sphere

DP = 0.02


def fluid_count(dim, geom, lattice="cubic", domain=((-1, -1, -1), (1, 1, 1))):
    s = Scene(dim, DP, domain)
    s.fill(geom, lattice=lattice)
    p = s.build()
    return int(np.count_nonzero(p.kind == 0)), p


@pytest.mark.parametrize("dim", [2, 3])
def test_aligned_box_is_exact(dim):
    b = Box((-0.4, -0.3, -0.2), (0.4, 0.3, 0.5)) if dim == 3 else Box((-0.4, -0.2), (0.4, 0.5))
    n, _ = fluid_count(dim, b)
    assert n == round(b.volume(dim) / DP**dim)


@pytest.mark.parametrize("dim", [2, 3])
def test_staggered_lattice_has_the_same_density(dim):
    b = Box((-0.4, -0.3, -0.2), (0.4, 0.3, 0.5)) if dim == 3 else Box((-0.4, -0.2), (0.4, 0.5))
    n, p = fluid_count(dim, b, lattice="staggered")
    # The shifted layers lose at most one row/column per face pair at the box edge.
    surface_sites = (2 * 0.8 * 0.7 + 2 * 0.6 * 0.7) / DP**2 if dim == 3 else 0.7 / DP
    assert abs(n - b.volume(dim) / DP**dim) <= surface_sites
    d = np.diff(np.unique(p.position[:, 2]))
    assert np.allclose(d, DP)  # layers dp apart


@pytest.mark.parametrize("dim", [2, 3])
def test_sphere(dim):
    s = Sphere((0.013, 0, -0.021), 0.37)
    n, _ = fluid_count(dim, s)
    r = 0.37
    surface = 2 * np.pi * r if dim == 2 else 4 * np.pi * r**2
    assert abs(n * DP**dim - s.volume(dim)) <= 0.2 * surface * DP


def test_cylinder_3d_tilted():
    c = Cylinder((0.0, 0.01, 0.0), 0.25, 0.9, axis=(1, 1, 0.5))
    n, _ = fluid_count(3, c)
    r, length = 0.25, 0.9
    surface = 2 * np.pi * r * length + 2 * np.pi * r**2
    assert abs(n * DP**3 - c.volume(3)) <= 0.2 * surface * DP


def test_cylinder_2d_is_a_circle():
    c = Cylinder((0.0, 0.0, 0.1), 0.3, 1.0, axis=(0, 1, 0))
    n, _ = fluid_count(2, c)
    assert abs(n * DP**2 - np.pi * 0.3**2) <= 0.2 * 2 * np.pi * 0.3 * DP


@pytest.mark.parametrize("dim", [2, 3])
def test_plane_fills_the_domain_below_it(dim):
    # Domain faces and the plane lie on lattice cell faces: exact.
    n, p = fluid_count(dim, Plane((0, 0, 0.2), (0, 0, 1)))
    vol = 2 * 1.2 * (2 if dim == 3 else 1)
    assert n == round(vol / DP**dim)
    assert p.position[:, 2].max() < 0.2


def test_polygon_triangle_2d():
    tri = Polygon([(-0.5, -0.5), (0.6, -0.5), (-0.5, 0.4)])
    n, _ = fluid_count(2, tri)
    perimeter = 1.1 + 0.9 + np.hypot(1.1, 0.9)
    assert abs(n * DP**2 - tri.volume(2)) <= 0.2 * perimeter * DP


def test_prism_3d():
    # An L-shaped plan view extruded along z: non-convex.
    plan = [(-0.5, -0.5), (0.5, -0.5), (0.5, -0.1), (-0.1, -0.1), (-0.1, 0.5), (-0.5, 0.5)]
    pr = Prism(plan, axis="z", extent=(-0.3, 0.34))
    n, _ = fluid_count(3, pr)
    # Every face lies on lattice cell faces (multiples of dp): exact.
    assert n == round(pr.volume(3) / DP**3)
    # Turned by 30 degrees about z it is no longer aligned: the surface tolerance applies.
    n, _ = fluid_count(3, pr.rotate(30, axis=(0, 0, 1)))
    surface = 2 * 0.64 + 4 * 0.64
    assert abs(n * DP**3 - pr.volume(3)) <= 0.2 * surface * DP
