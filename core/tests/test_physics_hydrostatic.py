"""Water at rest in a tank, 2D and 3D: bed pressure rho g H, no leak, no drift."""

import h5py
import numpy as np
import pytest

from casegen import G, hydrostatic_rho, run_solver
from cases import hydrostatic_tank


@pytest.mark.parametrize("dim,dp,t_end", [(2, 0.02, 1.0), (3, 0.04, 0.5)])
def test_hydrostatic_tank(solver, tmp_path, dim, dp, t_end):
    H = 0.4
    case = tmp_path / "case.h5"
    cfg = hydrostatic_tank(case, dim=dim, dp=dp, H=H, t_end=t_end)
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        t = f["probes/time"][:]
        f_bed = f["probes/forces/force"][:, 0, 2]
        level = f["probes/gauges/level"][:, 0]
        last = f["frames"][sorted(f["frames"])[-1]]
        kind = last["kind"][:]
        x = last["position"][:][kind == 0]
        rho = last["density"][:][kind == 0]
    L, W = 0.4, (0.2 if dim == 3 else 1.0)  # 2D: per metre of width
    # Mean bed pressure = downward force of the fluid on the bed / bed area. After
    # settling (time average over the second half, which averages out the acoustic
    # oscillation of the start) it is within 2 % of rho g H.
    p_bed = -f_bed[t >= t_end / 2].mean() / (L * W)
    expected = cfg["rho0"] * G * H
    assert abs(p_bed / expected - 1) < 0.02, p_bed / expected
    # no particle through the walls or the bed
    assert x[:, 0].min() > 0 and x[:, 0].max() < 0.4 and x[:, 2].min() > 0
    if dim == 3:
        assert x[:, 1].min() > 0 and x[:, 1].max() < W
    # density within 1 % of the hydrostatic density of each particle's depth
    rho_h = hydrostatic_rho(x[:, 2], H, c0=cfg["c0"])
    assert np.abs(rho / rho_h - 1).max() < 0.01
    # free surface does not drift: the gauge stays within dp of H
    assert np.all(np.abs(level[len(level) // 2 :] - H) < dp)


@pytest.mark.slow
def test_still_tank_1e5_steps(solver, tmp_path):
    """Hard case: 10^5 steps at rest. Spurious currents stay below 1 % of sqrt(g H)."""
    H, dp = 0.2, 0.02
    case = tmp_path / "case.h5"
    cfg = hydrostatic_tank(case, dim=2, dp=dp, H=H, L=0.2, t_end=1.0, dt_fixed=0.0)
    # fix dt so that exactly 1e5 steps are taken
    c0 = cfg["c0"]
    dt = 0.2 * 1.3 * dp / c0
    t_end = 1e5 * dt
    cfg = hydrostatic_tank(case, dim=2, dp=dp, H=H, L=0.2, t_end=t_end, dt_fixed=dt)
    r = run_solver(case, "-o", str(tmp_path / "results.h5"), timeout=3000)
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        assert f.attrs["steps"] >= 99_999
        last = f["frames"][sorted(f["frames"])[-1]]
        kind = last["kind"][:]
        v = last["velocity"][:][kind == 0]
        level = f["probes/gauges/level"][:, 0]
    assert np.linalg.norm(v, axis=1).max() < 0.01 * np.sqrt(G * H)
    assert np.all(np.abs(level - H) < dp)
