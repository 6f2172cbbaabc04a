"""The report's frictionless dynamic boundaries (section 3.6.4): with the viscous term of
fluid-boundary pairs dropped, or with only the wall-normal part of the fluid-boundary
force kept, a channel driven by a body force along its walls feels no wall drag and
accelerates as a rigid plug, u = g t everywhere."""

import h5py
import numpy as np

from casegen import run_solver
from cases import poiseuille_2d

D = 0.1  # plate spacing, m


def _plug(tmp_path, friction, normals=False):
    """Runs the Poiseuille channel for 0.25 s with the given friction variant (from rest,
    no Adami wall velocity); returns the fluid's x velocities at the end over g t."""
    case = tmp_path / "case.h5"
    cfg, gx = poiseuille_2d(
        case, d=D, nu=0.01, u_max=0.01, t_end=0.25, boundary_friction=friction, wall_velocity="zero"
    )
    if normals:
        with h5py.File(case, "a") as f:
            pos = f["particles/position"][:]
            kind = f["particles/kind"][:]
            n = np.zeros_like(pos)
            n[(kind == 1) & (pos[:, 2] < 0), 2] = 1.0  # bed: normal up into the water
            n[(kind == 1) & (pos[:, 2] > D), 2] = -1.0  # top plate: down
            f["particles/normal"] = n
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        last = f["frames"][sorted(f["frames"])[-1]]
        u = last["velocity"][:][last["kind"][:] == 0, 0]
        return u / (gx * last.attrs["time"])


def test_no_viscous_walls_give_plug_flow(solver, tmp_path):
    # Uniform acceleration within 1 %: the wall particles' pressure force on the fluid
    # is along the pair directions and cancels along x over the regular wall lattice;
    # with wall friction (the full model) the first rows would lag by more than 10 %
    # at this time (the viscous layer grows as sqrt(nu t) = 0.05 m).
    u = _plug(tmp_path, "no_viscous")
    assert abs(u.mean() - 1) < 0.01, u.mean()
    assert u.max() - u.min() < 0.01


def test_no_tangential_walls_give_plug_flow(solver, tmp_path):
    """no_tangential keeps only the wall-normal part of each fluid-boundary force (the
    boundary particles' normals from /particles/normal): the laminar wall shear, parallel
    to the plates, is gone and the channel accelerates as a plug within the same 1 % (the
    pressure force of the wall lattice is kept; along x it cancels)."""
    u = _plug(tmp_path, "no_tangential", normals=True)
    assert abs(u.mean() - 1) < 0.01, u.mean()
    assert u.max() - u.min() < 0.01, u.max() - u.min()


def test_no_tangential_needs_normals(solver, tmp_path):
    case = tmp_path / "case.h5"
    poiseuille_2d(case, t_end=0.01, boundary_friction="no_tangential", wall_velocity="zero")
    r = run_solver(case, "-o", str(tmp_path / "out" / "results.h5"))
    assert r.returncode == 2 and "/particles/normal" in r.stderr and "no_tangential" in r.stderr, r.stderr
