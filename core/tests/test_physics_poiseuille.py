"""Plane Poiseuille flow (periodic, laminar viscosity) against the analytic profile."""

import h5py
import numpy as np

from casegen import run_solver
from cases import poiseuille_2d


def test_poiseuille_profile(solver, tmp_path):
    d, nu, u_max = 0.1, 0.01, 0.01
    case = tmp_path / "case.h5"
    # t_end = 2 d^2 / nu: the slowest mode decays as exp(-pi^2 nu t / d^2), to 2e-9
    cfg, gx = poiseuille_2d(case, d=d, nu=nu, u_max=u_max, t_end=2 * d**2 / nu)
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        last = f["frames"][sorted(f["frames"])[-1]]
        kind = last["kind"][:]
        x = last["position"][:][kind == 0]
        u = last["velocity"][:][kind == 0, 0]
    z = x[:, 2]
    analytic = gx / (2 * nu) * z * (d - z)
    # Steady profile against the analytic one, as a fraction of u_max, within the 2 % the
    # core-solver issue asks. Measured 0.87 % at h = 1.5 dp: the lattice sum of the operator
    # and the no-slip wall of wall_velocity = "adami2012" (docs/solver.md, "Known limits").
    # (2.1 % while the laminar term kept the eta^2 = 0.01 h^2 of Lo & Shao 2002; viscosity.h.)
    err = np.abs(u - analytic).max() / u_max
    assert err < 0.02, err
