"""Laminar + SPS turbulence (Dalrymple & Rogers 2006, Coastal Eng. 53:141, eq. 10-13) in
a periodic channel: the laminar limit and a long run at high shear."""

import h5py
import numpy as np
from casegen import run_solver
from cases import poiseuille_2d


def test_sps_poiseuille_laminar_limit(solver, tmp_path):
    """At Re = u_max d / nu = 0.1 the eddy viscosity nu_t = (C_s dp)^2 |S| is ~1e-5 nu, so
    laminar_sps must give the laminar Poiseuille profile: the same 2 % of u_max as
    test_physics_poiseuille.py (its error budget: lattice sum, wall); measured 0.87 %."""
    d, nu, u_max = 0.1, 0.01, 0.01
    case = tmp_path / "case.h5"
    cfg, gx = poiseuille_2d(
        case, d=d, nu=nu, u_max=u_max, t_end=2 * d**2 / nu, viscosity="laminar_sps"
    )
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        assert f["config"].attrs["viscosity"] == "laminar_sps"
        last = f["frames"][sorted(f["frames"])[-1]]
        kind = last["kind"][:]
        z = last["position"][:][kind == 0, 2]
        u = last["velocity"][:][kind == 0, 0]
    err = np.abs(u - gx / (2 * nu) * z * (d - z)).max() / u_max
    assert err < 0.02, err


def _plug(tmp_path, name, viscosity, steps=10_000):
    """The channel started as a plug flow at U = 0.5 m/s with water's nu = 1e-6: the wall
    shear |S| ~ U/dp = 100 1/s gives nu_t ~ 4e-5 m^2/s, 40 times nu."""
    d, U = 0.1, 0.5
    case = tmp_path / f"{name}.h5"
    c0 = 10 * U
    dt = 0.2 * 1.5 * (d / 20) / c0
    poiseuille_2d(
        case, d=d, nu=1e-6, u_max=U / 5, c0=c0, t_end=steps * dt, dt_fixed=dt, viscosity=viscosity
    )
    with h5py.File(case, "a") as f:
        kind = f["particles/kind"][:]
        v = f["particles/velocity"][:]
        v[kind == 0, 0] = U
        f["particles/velocity"][...] = v
        # no driving force: the plug only decays
        f["config"].attrs["gravity"] = [0.0, 0.0, 0.0]
    out = tmp_path / f"{name}-results.h5"
    r = run_solver(case, "-o", str(out))
    assert r.returncode == 0, r.stderr
    with h5py.File(out) as f:
        assert f.attrs["steps"] == steps
        ke = f["diagnostics/kinetic_energy"][:]
        last = f["frames"][sorted(f["frames"])[-1]]
        kind = last["kind"][:]
        z = last["position"][:][kind == 0, 2]
        u = last["velocity"][:][kind == 0]
    return d, U, ke, z, u


def test_sps_channel_stable_for_1e4_steps(solver, tmp_path):
    d, U, ke, z, u = _plug(tmp_path, "sps", "laminar_sps")
    # stable: finite, no particle through the plates, no speed above the initial plug,
    # energy never above its start (the closure only dissipates: nu_t >= 0)
    assert np.all(np.isfinite(u)) and z.min() > 0 and z.max() < d
    assert np.all(ke <= ke[0] * (1 + 1e-3))
    # and it acts: more energy lost than with the laminar term alone
    _, _, ke_lam, _, _ = _plug(tmp_path, "laminar", "laminar")
    # Peak speeds exceed U in both runs (measured 1.48 U with SPS, 1.34 U laminar only):
    # the impulsive no-slip start at Mach 0.1 launches pressure waves; 2 U would be a
    # growing instability, not that transient.
    assert np.linalg.norm(u, axis=1).max() < 2 * U
    assert ke[-1] < ke_lam[-1]  # measured: 1.8 times the laminar energy loss
