"""Bodies (mass properties): recorded, and refused by write_case because case schema 1
reserves /bodies. (LJ planes, inlets, outlets and sections are written: see
test_open_boundaries.py.)"""

import numpy as np
import pytest
from hydrosph.preprocess import Box, PreprocessError, Scene, Sphere

DP = 0.01


def test_sphere_mass_properties_against_analytic():
    """Lattice integration: relative errors of a sphere of 20 dp radius are the surface
    discrepancy, a few 1e-3; we allow 1 % on mass and inertia and dp/10 on the centre."""
    s = Scene(3, DP, ((-1, -1, -1), (1, 1, 1)))
    c, R, rho = np.array([0.013, -0.02, 0.1]), 0.2, 700.0
    b = s.body(Sphere(c, R, name="buoy"), density=rho)
    mp = b.mass_properties
    m = rho * 4 / 3 * np.pi * R**3
    assert abs(mp.mass / m - 1) < 0.01
    assert np.allclose(mp.center_of_mass, c, atol=DP / 10)
    assert np.allclose(mp.inertia, np.eye(3) * 0.4 * m * R**2, rtol=0.01, atol=1e-3 * m * R**2)


def test_box_given_mass():
    s = Scene(3, DP, ((-1, -1, -1), (1, 1, 1)))
    mp = s.body(Box((0, 0, 0), (0.4, 0.2, 0.1), name="pontoon"), mass=80.0).mass_properties
    assert np.isclose(mp.mass, 80.0) and np.isclose(mp.volume, 0.008)
    a, b_, c = 0.4, 0.2, 0.1  # aligned with the lattice: exact
    assert np.allclose(
        np.diag(mp.inertia), 80 / 12 * np.array([b_**2 + c**2, a**2 + c**2, a**2 + b_**2])
    )


def test_write_case_refuses_bodies(tmp_path, physics):
    s = Scene(3, 0.05, ((-0.2, -0.2, -0.2), (1.2, 1.2, 1.2)))
    s.boundary(Box((0, 0, 0), (1, 1, 1)), layers=3)
    s.fill(Box((0, 0, 0), (0.5, 1, 0.5)))
    s.body(Box((0, 0, 0), (0.2, 0.2, 0.2), name="ship"), density=500.0)
    assert "not writable to a schema-1 case" in str(s.summary())
    with pytest.raises(PreprocessError, match="floating body 'ship' is not supported"):
        s.write_case(tmp_path / "case.h5", physics)
    assert not (tmp_path / "case.h5").exists()
