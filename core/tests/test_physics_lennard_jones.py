"""Lennard-Jones repulsive walls (Monaghan 1994, J. Comput. Phys. 110:399, eq. 4.7):
/planes and kind-2 (lj boundary) particles."""

import h5py
import numpy as np
import pytest
from casegen import G, default_config, hydrostatic_rho, lattice, run_solver, write_case
from scipy.optimize import brentq


def _turning_distance(p1=12, p2=4):
    """Distance / r0 where a particle arriving with 1/2 v^2 = D stops: the potential of
    eq. 4.7, U(r) = D [((r0/r)^p1 - 1)/p1 - ((r0/r)^p2 - 1)/p2], equals D."""
    q = brentq(lambda q: (q**p1 - 1) / p1 - (q**p2 - 1) / p2 - 1, 1.0, 3.0)
    return 1 / q


@pytest.mark.parametrize(
    "dim,normal,v_t", [(2, (0, 0, 1), 0.0), (3, (0.6, 0, 0.8), 0.5)], ids=["2d-bed", "3d-slanted"]
)
def test_particle_shot_at_a_plane_bounces_back(solver, tmp_path, dim, normal, v_t):
    """One fluid particle, no gravity, fired at the design speed sqrt(2 g H) at a plane of
    strength D = g H (k = 1, the weakest wall that stops it): it turns where U(r) = 1/2 v^2
    and leaves with its speed (the plane is frictionless and the force conservative)."""
    H, dp = 0.5, 0.02
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    t = np.array([1.0, 0, 0]) - n[0] * n
    t = t / np.linalg.norm(t) if np.linalg.norm(t) > 0 else np.array([0, 0, 1.0])
    y = 0.0 if dim == 2 else 0.5
    p0 = np.array([0.5, y, 0.5])
    v = np.sqrt(2 * G * H)
    t_end = 6 * dp / v
    cfg = default_config(
        dim,
        dp,
        c0=10 * v,
        gravity=[0.0, 0.0, 0.0],
        t_end=t_end,
        output_interval=t_end / 400,  # a frame every step: the closest approach is seen
        probe_interval=t_end / 10,
        domain_min=[0.0, 0.0, 0.0],
        domain_max=[1.0, 0.0 if dim == 2 else 1.0, 1.0],
        lj_strength=G * H,
    )
    case = tmp_path / "case.h5"
    planes = {"name": ["wall"], "point": [p0], "normal": [n]}
    write_case(
        case,
        (p0 + 2 * dp * n)[None],
        np.zeros((0, 3)),
        cfg,
        vel=(-v * n + v_t * t)[None],
        planes=planes,
    )
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        frames = [f["frames"][k] for k in sorted(f["frames"])]
        x = np.array([g["position"][0] for g in frames])
        u = np.array([g["velocity"][0] for g in frames])
    d = (x - p0) @ n
    assert d.min() > 0  # never through the plane
    # Closest approach against the analytic turning point of eq. 4.7 (0.787 r0 with r0 = dp):
    # within 1 % of r0, the error of ~150 adaptive steps through the bounce (measured 0.1 %).
    assert abs(d.min() / dp - _turning_distance()) < 0.01, d.min() / dp
    # Rebound: normal speed back within 2 % (measured 0.7 % lost to the time integration),
    # tangential velocity untouched (the force is along the normal only).
    assert abs(u[-1] @ n / v - 1) < 0.02, u[-1] @ n / v
    assert abs(u[-1] @ t - v_t) < 1e-6


def _lj_tank(path, dim, dp, H, L, steps):
    """Water at rest, H deep and L long (and wide in 3D): side walls are LJ planes at
    dp/2 outside the fluid (its first particles sit at r0 = dp: no initial push), the bed
    one layer of kind-2 particles at z = -dp/2 at twice the fluid's linear density."""
    W = L if dim == 3 else 0.0
    fluid = lattice([0, 0, 0], [L, W, H], dp, dim)
    s = dp / 2
    xs = np.arange(-dp / 2, L + dp / 2 + 1e-9, s)
    ys = np.arange(-dp / 2, W + dp / 2 + 1e-9, s) if dim == 3 else np.array([0.0])
    bx, by = np.meshgrid(xs, ys, indexing="ij")
    bed = np.stack([bx.ravel(), by.ravel(), np.full(bx.size, -dp / 2)], axis=1)
    names, points, normals = (
        ["x0", "x1"],
        [[-dp / 2, 0, 0], [L + dp / 2, 0, 0]],
        [[1, 0, 0], [-1, 0, 0]],
    )
    if dim == 3:
        names += ["y0", "y1"]
        points += [[0, -dp / 2, 0], [0, W + dp / 2, 0]]
        normals += [[0, 1, 0], [0, -1, 0]]
    c0 = 10 * np.sqrt(G * H)
    dt = 0.2 * 1.3 * dp / c0
    m = 4 * dp
    cfg = default_config(
        dim,
        dp,
        c0=c0,
        t_end=steps * dt,
        dt_fixed=dt,
        lj_strength=5 * G * H,  # k = 5, Monaghan's D of the size of the largest v^2
        domain_min=[-m, -m if dim == 3 else 0.0, -m],
        domain_max=[L + m, (W + m) if dim == 3 else 0.0, H + 10 * dp],
        probe_interval=steps * dt / 20,
        output_interval=steps * dt / 2,
    )
    write_case(
        path,
        fluid,
        np.zeros((0, 3)),
        cfg,
        rho_fluid=hydrostatic_rho(fluid[:, 2], H, c0=c0),
        lj=bed,
        planes={"name": names, "point": points, "normal": normals},
    )
    return cfg, len(fluid)


@pytest.mark.parametrize("dim,dp,steps", [(2, 0.02, 10_000), (3, 0.04, 10_000)], ids=["2d", "3d"])
def test_still_tank_with_lj_walls_keeps_its_water(solver, tmp_path, dim, dp, steps):
    H = L = 0.2
    case = tmp_path / "case.h5"
    cfg, nf = _lj_tank(case, dim, dp, H, L, steps)
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        assert f.attrs["steps"] == steps
        mass = f["diagnostics/total_mass"][:]
        last = f["frames"][sorted(f["frames"])[-1]]
        kind = last["kind"][:]
        x = last["position"][:][kind == 0]
        u = last["velocity"][:][kind == 0]
        xb = last["position"][:][kind == 2]
    assert len(x) == nf and np.all(mass == mass[0])  # nothing lost
    # No particle through a wall: all fluid strictly inside the planes and above the bed row.
    assert x[:, 0].min() > -dp / 2 and x[:, 0].max() < L + dp / 2 and x[:, 2].min() > -dp / 2
    if dim == 3:
        assert x[:, 1].min() > -dp / 2 and x[:, 1].max() < L + dp / 2
    assert np.all(xb[:, 2] == -dp / 2)  # LJ particles do not move
    # At rest: residual speeds of the settling onto the LJ bed below 5 % of sqrt(g H)
    # (measured 2.4 % in 2D, 1.5 % in 3D: the truncated kernel at an LJ wall pushes the
    # first layer into it until eq. 4.7 balances, an oscillation the artificial viscosity
    # damps only slowly); the water compresses against the bed by a fraction of dp
    # (measured 0.16 dp, 0.24 dp), so the top stays within dp of H.
    assert np.linalg.norm(u, axis=1).max() < 0.05 * np.sqrt(G * H)
    assert abs(x[:, 2].max() + dp / 2 - H) < dp
