import numpy as np
import pytest

PHYSICS = dict(
    kernel="wendland_c2",
    rho0=1000.0,
    c0=30.0,
    gravity=(0.0, 0.0, -9.81),
    viscosity="artificial",
    alpha=0.05,
    density_diffusion="molteni_colagrossi2009",
    delta=0.1,
    boundary="dbc",
    integrator="predictor_corrector",
    t_end=0.5,
    output_interval=0.1,
    probe_interval=0.01,
    hfac=1.3,
)


@pytest.fixture
def physics():
    return dict(PHYSICS)


def icosphere_mesh(radius=1.0, center=(0.0, 0.0, 0.0), subdivisions=4):
    """A watertight triangulated sphere (vertices exactly on the sphere)."""
    import pyvista as pv

    m = pv.Icosphere(radius=radius, center=center, nsub=subdivisions)
    return np.asarray(m.points, dtype=float), np.asarray(m.faces).reshape(-1, 4)[:, 1:]


def box_mesh(lo, hi):
    """Twelve triangles, consistently oriented outwards."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float)
    v = lo + c * (hi - lo)
    f = np.array(
        [
            [0, 2, 1],
            [1, 2, 3],  # z = lo
            [4, 5, 6],
            [5, 7, 6],  # z = hi
            [0, 1, 4],
            [1, 5, 4],  # y = lo
            [2, 6, 3],
            [3, 6, 7],  # y = hi
            [0, 4, 2],
            [2, 4, 6],  # x = lo
            [1, 3, 5],
            [3, 7, 5],  # x = hi
        ]
    )
    return v, f
