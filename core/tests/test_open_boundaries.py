"""Pseudo-inlet and pseudo-outlet (BAW 2016 report, section 3.6.4) and flow-rate sections:
the discharge an inlet delivers, the mass balance with spawning and deletion, the capacity
limit, and the section flux of a uniform stream against U H."""

import h5py
import numpy as np
import pytest

from casegen import default_config, lattice, run_solver, write_case
from cases import inlet_channel_2d

U_IN, H = 0.2, 0.1


@pytest.fixture(scope="module")
def channel(solver, tmp_path_factory):
    """The 2D channel of cases.inlet_channel_2d run for 2 s (about 16 000 steps)."""
    d = tmp_path_factory.mktemp("channel")
    cfg, zone = inlet_channel_2d(d / "case.h5", u=U_IN, H=H, t_end=2.0)
    r = run_solver(d / "case.h5", "-o", str(d / "results.h5"))
    assert r.returncode == 0, r.stderr
    return d / "results.h5", cfg, zone


def test_inlet_delivers_the_imposed_discharge(channel):
    """After the start-up (the fade half accelerating the water at rest, t < 0.5 s) the
    volume through the zone's downstream face grows at u H (per metre of width), within
    the issue's 2 %. The slope is a least-squares fit of the volume series: a particle
    column crosses at once, so the discharge of one probe interval is quantised by dp^2."""
    path, cfg, _ = channel
    with h5py.File(path) as f:
        assert list(f["probes/inlets/name"].asstr()[:]) == ["upstream"]
        t = f["probes/time"][:]
        vol = f["probes/inlets/volume"][:, 0]
        u = f["probes/inlets/velocity"][:, 0, :]
        assert np.isnan(f["probes/inlets/discharge"][0, 0])
    np.testing.assert_array_equal(u[:, 0], U_IN)
    late = t >= 0.5
    slope = np.polyfit(t[late], vol[late], 1)[0]
    assert abs(slope / (U_IN * H) - 1) < 0.02, slope


def test_no_density_spike_where_the_fade_half_ends(channel):
    """Around the end of the fade half (x in [6 dp, 12 dp]) the density stays within 1 %
    of rho0 in every frame; hydrostatics alone gives up to rho0 g H / (gamma B) = 0.25 %
    at the bed with c0 = 20 sqrt(g H), so a release spike would show above it."""
    path, cfg, zone = channel
    dp = cfg["dp"]
    with h5py.File(path) as f:
        for name in sorted(f["frames"]):
            fr = f["frames"][name]
            x = fr["position"][:]
            sel = (fr["kind"][:] == 0) & (x[:, 0] > 6 * dp) & (x[:, 0] < 12 * dp)
            assert sel.any(), name
            err = np.abs(fr["density"][:][sel] / cfg["rho0"] - 1).max()
            assert err < 0.01, (name, err)


def test_mass_balance_closes_exactly(channel):
    """initial + spawned - deleted = present at every sample, in particle count and fluid
    mass (all particles have the same mass here); the outlet leaves no fluid in its box;
    ids are unique in every frame and spawned ids continue after the case's rows."""
    path, cfg, _ = channel
    with h5py.File(path) as f:
        d = f["diagnostics"]
        n, sp, de, mass = (d[k][:] for k in ("n_particles", "spawned", "deleted", "total_mass"))
        first = f["frames/000000"]
        n0 = len(first["id"])
        nf0 = int((first["kind"][:] == 0).sum())
        m = cfg["rho0"] * cfg["dp"] ** 2
        assert sp[-1] > 0 and de[-1] > 0  # both ends worked
        np.testing.assert_array_equal(n, n0 + sp - de)
        np.testing.assert_allclose(mass, m * (nf0 + sp - de), rtol=1e-6)  # float32 masses
        ob = (0.8 + 0.01, 0.8 + 0.49, -0.5, -0.08)
        for name in sorted(f["frames"]):
            fr = f["frames"][name]
            ids = fr["id"][:]
            assert len(np.unique(ids)) == len(ids), name
            x = fr["position"][:][fr["kind"][:] == 0]
            inside = (
                (x[:, 0] >= ob[0]) & (x[:, 0] <= ob[1]) & (x[:, 2] >= ob[2]) & (x[:, 2] <= ob[3])
            )
            assert not inside.any(), name
        last = f["frames"][sorted(f["frames"])[-1]]
        spawned_ids = np.sort(last["id"][:][last["id"][:] >= n0])
        assert spawned_ids.max() < n0 + sp[-1]


def test_capacity_exceeded_stops_with_the_inlet_named(solver, tmp_path):
    case = tmp_path / "case.h5"
    _, _ = inlet_channel_2d(case, t_end=0.5, capacity=None)
    with h5py.File(case) as f:
        n0 = len(f["particles/kind"])
    _, _ = inlet_channel_2d(case, t_end=0.5, capacity=n0 + 5)
    r = run_solver(case, "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 3, r.stderr
    assert "'upstream'" in r.stderr and f"capacity {n0 + 5}" in r.stderr, r.stderr
    assert not (tmp_path / "results.h5").exists()
    assert (tmp_path / "results.h5.failed").exists()


def _stream(path, dim, U=1.0, h=0.1, dp=0.01, t_end=0.5):
    """A slab of water h deep moving at U along periodic x with no gravity and no walls:
    nothing acts on it, so every section sees the flux of a rigid translation."""
    L, W = 0.3, 0.1
    hi = [L, W if dim == 3 else 0.0, h]
    fluid = lattice([0, 0, 0], hi, dp, dim)
    cfg = default_config(
        dim,
        dp,
        c0=10.0,
        gravity=[0.0, 0.0, 0.0],
        alpha=0.0,
        density_diffusion="none",
        integrator="symplectic",
        t_end=t_end,
        dt_fixed=2e-4,
        probe_interval=0.05,
        domain_min=[0.0, -0.05 if dim == 3 else 0.0, -0.1],
        domain_max=[L, W + 0.05 if dim == 3 else 0.0, h + 0.1],
        periodic=[1, 0, 0],
    )
    ev = [0.0, W, 0.0] if dim == 3 else [0.0, 1.0, 0.0]
    probes = {
        "sections": {
            "name": ["full", "lower_half", "reversed", "beside"],
            "origin": [[0.1, 0, -0.01], [0.2, 0, -0.01], [0.1, 0, -0.01], [0.1, 0, h + 0.02]],
            "edge_u": [[0, 0, h + 0.02], [0, 0, h / 2 + 0.01], [0, 0, h + 0.02], [0, 0, 0.05]],
            "edge_v": [ev, ev, ev, ev],
            "normal": [[1, 0, 0], [1, 0, 0], [-1, 0, 0], [1, 0, 0]],
        }
    }
    vel = np.zeros_like(fluid)
    vel[:, 0] = U
    write_case(path, fluid, np.zeros((0, 3)), cfg, vel=vel, probes=probes)
    return cfg, (W if dim == 3 else 1.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_section_flux_of_a_uniform_stream(solver, tmp_path, dim):
    """Volume through a section = U A t, A the wetted part of the section, to within one
    particle per row that is on either side of the section at the end (the particle
    count is discrete: dp / (U t) = 2 % of the total at t = 0.5 s); the reversed normal
    gives the opposite sign, a section above the water nothing; the periodic wrap at
    x = L (crossed by every row) is not counted as a crossing of any section."""
    U, h, dp, T = 1.0, 0.1, 0.01, 0.5
    cfg, width = _stream(tmp_path / "case.h5", dim, U=U, h=h, dp=dp, t_end=T)
    r = run_solver(tmp_path / "case.h5", "-o", str(tmp_path / "results.h5"))
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "results.h5") as f:
        vol = f["probes/sections/volume"][-1]
        t = f["probes/time"][-1]
        q = f["probes/sections/discharge"][1:]
    assert t == pytest.approx(T)
    tol = dp * h * width  # one particle per row (h/dp rows of width/dp particles)
    assert vol[0] == pytest.approx(U * h * width * T, abs=tol)
    assert vol[1] == pytest.approx(U * h / 2 * width * T, abs=tol / 2)
    assert vol[2] == pytest.approx(-vol[0])
    assert vol[3] == 0
    assert np.all(np.isfinite(q))


def test_restart_with_spawning_and_deletion_is_bit_identical(solver, tmp_path):
    """A checkpoint taken while particles are being spawned and deleted continues bit for
    bit: ids, counts, the section volumes and the final state (restart_is_bit_identical
    of test_restart.py, with a varying particle count)."""
    import shutil

    case = tmp_path / "case.h5"
    inlet_channel_2d(case, t_end=0.45, checkpoint_interval=0.1, output_interval=0.15)
    full, part = tmp_path / "full", tmp_path / "part"
    full.mkdir()
    part.mkdir()
    assert run_solver(case, "-o", str(full / "results.h5")).returncode == 0
    r = run_solver(case, "-o", str(part / "results.h5"), "--max-steps", "2500")
    assert r.returncode == 0, r.stderr
    shutil.copy(part / "checkpoint.h5", tmp_path / "restart.h5")
    r = run_solver(case, "-o", str(part / "results.h5"), "--restart", str(tmp_path / "restart.h5"))
    assert r.returncode == 0, r.stderr
    out = []
    for p in (full, part):
        with h5py.File(p / "results.h5") as f:
            last = f["frames"][sorted(f["frames"])[-1]]
            order = np.argsort(last["id"][:])
            d = {k: last[k][:][order] for k in ("id", "position", "velocity", "density")}
            for k in ("diagnostics/spawned", "diagnostics/deleted", "diagnostics/n_particles"):
                d[k] = f[k][:]
            d["volume"] = f["probes/sections/volume"][:]
            d["inlet"] = f["probes/inlets/volume"][:]
            out.append(d)
    assert out[0]["diagnostics/spawned"][-1] > 0 and out[0]["diagnostics/deleted"][-1] > 0
    for k in out[0]:
        np.testing.assert_array_equal(out[0][k], out[1][k], err_msg=k)


def test_cpu_and_cuda_agree_with_inlets_and_outlets(solver, tmp_path):
    """On a machine with a GPU (the CUDA build runs both backends): the channel gives the
    same spawn count on both (spawning follows the rigid generation half exactly) and
    fields within float tolerance. Run to 0.3 s, before the free fall's chaotic splash
    makes round-off differences visible: counts of deleted particles may differ by a few."""
    import subprocess

    feats = subprocess.run(
        [str(solver), "--features"], capture_output=True, text=True
    ).stdout.split()
    if "cuda" not in feats:
        pytest.skip("no CUDA device (runs on the GPU machine)")
    case = tmp_path / "case.h5"
    inlet_channel_2d(case, t_end=0.3, output_interval=0.1)
    res = {}
    for b in ("cpu", "cuda"):
        r = run_solver(case, "-o", str(tmp_path / b / "results.h5"), "--backend", b)
        assert r.returncode == 0, r.stderr
        with h5py.File(tmp_path / b / "results.h5") as f:
            res[b] = {k: f["diagnostics/" + k][:] for k in ("spawned", "deleted", "kinetic_energy")}
            res[b]["inlet"] = f["probes/inlets/volume"][:]
    np.testing.assert_array_equal(res["cpu"]["spawned"], res["cuda"]["spawned"])
    # the same particles cross; their volume m/rho differs in float round-off only
    np.testing.assert_allclose(res["cuda"]["inlet"], res["cpu"]["inlet"], rtol=1e-4)
    assert np.abs(res["cpu"]["deleted"] - res["cuda"]["deleted"]).max() <= 3
    # fast-math CUDA against IEEE CPU: 1e-3 of the kinetic energy
    np.testing.assert_allclose(
        res["cuda"]["kinetic_energy"], res["cpu"]["kinetic_energy"], rtol=1e-3, atol=1e-6
    )
