"""Checkpoint and restart: bit-identical to an uninterrupted run on the same backend."""

import shutil

import h5py
import numpy as np

from casegen import run_solver
from cases import dam_break_2d


def _final(results):
    with h5py.File(results) as f:
        last = f["frames"][sorted(f["frames"])[-1]]
        order = np.argsort(last["id"][:])
        out = {k: last[k][:][order] for k in ("position", "velocity", "density")}
        out["time"] = last.attrs["time"]
        for k in (
            "probes/time",
            "diagnostics/kinetic_energy",
            "diagnostics/dt",
            "diagnostics/step",
        ):
            out[k] = f[k][:]
    return out


def test_restart_is_bit_identical(solver, tmp_path):
    case = tmp_path / "case.h5"
    dam_break_2d(case, dp=0.146 / 12, t_end=0.15, checkpoint_interval=0.05)
    full = tmp_path / "full"
    part = tmp_path / "part"
    full.mkdir()
    part.mkdir()
    r = run_solver(case, "-o", str(full / "results.h5"))
    assert r.returncode == 0, r.stderr
    # stop part-way (as an interrupted run would), then continue from its checkpoint
    r = run_solver(case, "-o", str(part / "results.h5"), "--max-steps", "700")
    assert r.returncode == 0, r.stderr
    shutil.copy(part / "checkpoint.h5", tmp_path / "restart.h5")
    r = run_solver(case, "-o", str(part / "results.h5"), "--restart", str(tmp_path / "restart.h5"))
    assert r.returncode == 0, r.stderr
    a, b = _final(full / "results.h5"), _final(part / "results.h5")
    assert a["time"] == b["time"]
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_restart_refuses_another_case(solver, tmp_path):
    case = tmp_path / "case.h5"
    dam_break_2d(case, dp=0.146 / 10, t_end=0.02)
    assert run_solver(case, "-o", str(tmp_path / "results.h5")).returncode == 0
    other = tmp_path / "other.h5"
    dam_break_2d(other, dp=0.146 / 10, t_end=0.03)
    r = run_solver(
        other, "-o", str(tmp_path / "o.h5"), "--restart", str(tmp_path / "checkpoint.h5")
    )
    assert r.returncode == 2
    assert "written for another case" in r.stderr
