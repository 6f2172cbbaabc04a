"""The report's frictionless dynamic boundaries (section 3.5): with the viscous term of
fluid-boundary pairs dropped, a channel driven by a body force along its walls feels no
wall drag and accelerates as a rigid plug, u = g t everywhere."""

import h5py
import numpy as np

from casegen import run_solver
from cases import poiseuille_2d


def test_no_tangential_walls_give_plug_flow(solver, tmp_path):
    """boundary_friction = no_tangential keeps only the wall-normal part of each
    fluid-boundary force (the boundary particles' normals from /particles/normal): the
    laminar wall shear, parallel to the plates, is gone and the channel accelerates as a
    plug, u = g t within the same 1 % as the no_viscous variant (the pressure force of the
    wall lattice is kept; along x it cancels)."""
    d, nu = 0.1, 0.01
    case = tmp_path / "case.h5"
    t_end = 0.25
    cfg, gx = poiseuille_2d(
        case, d=d, nu=nu, u_max=0.01, t_end=t_end, boundary_friction="no_tangential", wall_velocity="zero"
    )
    with h5py.File(case, "a") as f:
        pos = f["particles/position"][:]
        kind = f["particles/kind"][:]
        n = np.zeros_like(pos)
        n[(kind == 1) & (pos[:, 2] < 0), 2] = 1.0  # bed: normal up into the water
        n[(kind == 1) & (pos[:, 2] > d), 2] = -1.0  # top plate: down
        f["particles/normal"] = n
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        last = f["frames"][sorted(f["frames"])[-1]]
        t = last.attrs["time"]
        kind = last["kind"][:]
        u = last["velocity"][:][kind == 0, 0]
    expected = gx * t
    assert abs(u.mean() / expected - 1) < 0.01, u.mean() / expected
    assert (u.max() - u.min()) / expected < 0.01, (u.max() - u.min()) / expected


def test_no_tangential_needs_normals(solver, tmp_path):
    case = tmp_path / "case.h5"
    poiseuille_2d(case, t_end=0.01, boundary_friction="no_tangential", wall_velocity="zero")
    r = run_solver(case, "-o", str(tmp_path / "out" / "results.h5"))
    assert r.returncode == 2 and "/particles/normal" in r.stderr and "no_tangential" in r.stderr, r.stderr


def test_no_viscous_walls_give_plug_flow(solver, tmp_path):
    d, nu = 0.1, 0.01
    case = tmp_path / "case.h5"
    t_end = 0.25
    cfg, gx = poiseuille_2d(
        case,
        d=d,
        nu=nu,
        u_max=0.01,
        t_end=t_end,
        boundary_friction="no_viscous",
        wall_velocity="zero",
    )
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        last = f["frames"][sorted(f["frames"])[-1]]
        t = last.attrs["time"]
        kind = last["kind"][:]
        u = last["velocity"][:][kind == 0, 0]
    expected = gx * t
    # Uniform acceleration within 1 %: the wall particles' pressure force on the fluid
    # is along the pair directions and cancels along x over the regular wall lattice;
    # with wall friction (the full model) the first rows would lag by more than 10 %
    # at this time (the viscous layer grows as sqrt(nu t) = 0.05 m).
    assert abs(u.mean() / expected - 1) < 0.01, u.mean() / expected
    assert (u.max() - u.min()) / expected < 0.01
