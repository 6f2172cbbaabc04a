"""Domain decomposition over MPI ranks (slabs of cell layers, halo exchange, migration):
the same case on 1, 2 and 4 ranks (`mpirun --oversubscribe`, CPU backend, one thread per
rank), inlets and outlets across ranks, restart on the same rank count, and a killed rank
ending the job."""

import os
import shutil
import signal
import subprocess
import time

import h5py
import numpy as np
import pytest

from casegen import solver_path
from cases import dam_break_2d, inlet_channel_2d

MPIRUN = shutil.which("mpirun")
# cpu in make test; on the GPU machine HYDROSPH_MPI_BACKEND=cuda runs the ranks on the one
# GPU they share (the "2 ranks sharing the GPU give the same results as 1 rank")
BACKEND = os.environ.get("HYDROSPH_MPI_BACKEND", "cpu")
ENV = dict(
    os.environ,
    OMPI_ALLOW_RUN_AS_ROOT="1",
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
    OMPI_MCA_rmaps_base_oversubscribe="1",
)


@pytest.fixture(scope="module")
def mpi_solver(solver):
    features = subprocess.run(
        [str(solver), "--features"], capture_output=True, text=True
    ).stdout.split()
    if "mpi" not in features or MPIRUN is None:
        pytest.skip("solver built without MPI or no mpirun")
    return solver


def run(case, out, ranks, *args, timeout=600):
    cmd = [
        str(solver_path()),
        str(case),
        "-o",
        str(out),
        "--quiet",
        "--threads",
        "1",
        "--backend",
        BACKEND,
        *args,
    ]
    if ranks > 1:
        cmd = [MPIRUN, "--oversubscribe", "-np", str(ranks), *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=ENV)


def final(path):
    with h5py.File(path) as f:
        last = f["frames"][sorted(f["frames"])[-1]]
        order = np.argsort(last["id"][:])
        d = {k: last[k][:][order] for k in ("id", "position", "velocity", "density", "kind")}
        for k in ("n_particles", "kinetic_energy", "total_mass", "spawned", "deleted", "dt"):
            d[k] = f["diagnostics/" + k][:]
        d["ranks"] = int(f.attrs["ranks"])
        d["probes"] = {
            k: f["probes/" + k][:]
            for k in ("gauges/level", "points/velocity")
            if "probes/" + k in f
        }
    return d


@pytest.fixture(scope="module")
def dam_break_runs(mpi_solver, tmp_path_factory):
    """A 2D dam break to t = 0.4 s (the surge crosses the slab borders) on 1, 2, 4 ranks."""
    d = tmp_path_factory.mktemp("mpi-dambreak")
    case = d / "case.h5"
    dam_break_2d(case, dp=0.146 / 12, t_end=0.4)
    with h5py.File(case, "a") as f:  # a gauge and a point probe across the slabs
        g = f.create_group("probes/gauges")
        g["name"] = np.array(["G1"], dtype=h5py.string_dtype())
        g["position"] = np.array([[0.3, 0.0, 0.0]])
        g["z_max"] = np.array([0.3])
        p = f.create_group("probes/points")
        p["name"] = np.array(["P1"], dtype=h5py.string_dtype())
        p["position"] = np.array([[0.2, 0.0, 0.02]])
    out = {}
    for n in (1, 2, 4):
        r = run(case, d / f"r{n}" / "results.h5", n)
        assert r.returncode == 0, (n, r.stderr)
        out[n] = final(d / f"r{n}" / "results.h5")
    return out


@pytest.mark.parametrize("ranks", [2, 4])
def test_same_case_on_several_ranks(dam_break_runs, ranks):
    """Particle counts and the step sequence equal; fields within round-off of the 1-rank
    run. The decomposition changes only the order of the neighbour sums (migrants join a
    cell behind its residents): measured 2e-7 m (2 ranks) and 1.3e-6 m (4 ranks) after 2335
    steps. Tolerances: 1e-3 of dp (1.2e-5 m) in position and 1e-5 relative in kinetic
    energy, about ten times the round-off growth seen; a missing halo pair changes the
    front by O(dp)."""
    a, b = dam_break_runs[1], dam_break_runs[ranks]
    assert b["ranks"] == ranks
    np.testing.assert_array_equal(a["n_particles"], b["n_particles"])
    np.testing.assert_array_equal(a["id"], b["id"])
    assert len(a["dt"]) == len(b["dt"])
    dp = 0.146 / 12
    assert np.abs(a["position"] - b["position"]).max() < 1e-3 * dp
    np.testing.assert_allclose(b["kinetic_energy"], a["kinetic_energy"], rtol=1e-5, atol=1e-9)
    np.testing.assert_array_equal(a["total_mass"], b["total_mass"])
    # probes: 1e-4 of their scale, sqrt(g H) = 1.7 m/s for velocities, dp for levels
    scale = {"points/velocity": np.sqrt(9.81 * 2 * 0.146), "gauges/level": dp}
    for k, v in a["probes"].items():
        np.testing.assert_allclose(b["probes"][k], v, rtol=0, atol=1e-4 * scale[k], err_msg=k)


def test_inlet_and_outlet_across_ranks(mpi_solver, tmp_path):
    """Spawning is deterministic (the generation half moves rigidly): the same count on 2
    ranks as on 1; the mass balance closes exactly on 2 ranks with migrating particles;
    ids stay unique across ranks."""
    case = tmp_path / "case.h5"
    inlet_channel_2d(case, t_end=0.6)
    r1 = run(case, tmp_path / "r1" / "results.h5", 1)
    r2 = run(case, tmp_path / "r2" / "results.h5", 2)
    assert r1.returncode == 0 and r2.returncode == 0, (r1.stderr, r2.stderr)
    a, b = final(tmp_path / "r1" / "results.h5"), final(tmp_path / "r2" / "results.h5")
    assert b["spawned"][-1] > 0 and b["deleted"][-1] > 0
    np.testing.assert_array_equal(a["spawned"], b["spawned"])
    n0 = b["n_particles"][0]
    np.testing.assert_array_equal(b["n_particles"], n0 + b["spawned"] - b["deleted"])
    assert len(np.unique(b["id"])) == len(b["id"]) == b["n_particles"][-1]
    assert abs(int(a["deleted"][-1]) - int(b["deleted"][-1])) <= 0.02 * a["deleted"][-1]


def test_restart_on_two_ranks_is_bit_identical(mpi_solver, tmp_path):
    case = tmp_path / "case.h5"
    dam_break_2d(case, dp=0.146 / 12, t_end=0.15, checkpoint_interval=0.05)
    r = run(case, tmp_path / "full" / "results.h5", 2)
    assert r.returncode == 0, r.stderr
    r = run(case, tmp_path / "part" / "results.h5", 2, "--max-steps", "500")
    assert r.returncode == 0, r.stderr
    shutil.copy(tmp_path / "part" / "checkpoint.h5", tmp_path / "restart.h5")
    r = run(case, tmp_path / "part" / "results.h5", 2, "--restart", str(tmp_path / "restart.h5"))
    assert r.returncode == 0, r.stderr
    a, b = final(tmp_path / "full" / "results.h5"), final(tmp_path / "part" / "results.h5")
    for k in ("position", "velocity", "density", "kinetic_energy", "dt"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    # another rank count is refused, naming the one that wrote it
    r = run(case, tmp_path / "other" / "results.h5", 1, "--restart", str(tmp_path / "restart.h5"))
    assert r.returncode == 2 and "mpirun -np 2" in r.stderr, r.stderr


def test_a_killed_rank_ends_the_job(mpi_solver, tmp_path):
    """kill -9 of one rank mid-run: mpirun ends every rank and exits non-zero in seconds."""
    case = tmp_path / "case.h5"
    dam_break_2d(case, dp=0.146 / 20, t_end=20.0)
    cmd = [
        MPIRUN,
        "--oversubscribe",
        "-np",
        "2",
        str(solver_path()),
        str(case),
        "-o",
        str(tmp_path / "results.h5"),
        "--quiet",
        "--threads",
        "1",
        "--backend",
        BACKEND,
    ]
    p = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        victim = None
        deadline = time.time() + 30
        while victim is None and time.time() < deadline:
            time.sleep(0.5)
            ps = subprocess.run(
                ["pgrep", "-f", f"hydrosph-solve {case}"], capture_output=True, text=True
            )
            pids = [int(x) for x in ps.stdout.split() if int(x) != p.pid]
            victim = pids[-1] if len(pids) >= 2 else None
        assert victim is not None, "the ranks did not start"
        time.sleep(1.0)
        os.kill(victim, signal.SIGKILL)
        t0 = time.time()
        p.wait(timeout=30)
        assert time.time() - t0 < 20
        assert p.returncode != 0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
