"""Boundary particles with no fluid in their stencil skip the force loop (the default;
HYDROSPH_DRY_WALL_SKIP=0 runs the whole loop for them). Their loop would sum boundary-boundary pairs only, which do not interact, so
the results must be bit-identical to the full loop (no tolerance: the skipped particles
get the loop's exact zeros). The dam break wets walls as it runs (the set of skipped
particles changes every step); the tank's bed force probe sums the fluid force on
boundary particles."""

import os
import subprocess

import h5py
import numpy as np
import pytest
from casegen import solver_path
from cases import dam_break_2d, hydrostatic_tank


def _run(case, out, skip):
    env = dict(os.environ, HYDROSPH_DRY_WALL_SKIP="1" if skip else "0")
    r = subprocess.run(
        [str(solver_path()), str(case), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    assert ("run the whole force loop" in r.stderr) == (not skip), r.stderr
    return out


def _everything(path):
    out = {}
    with h5py.File(path) as f:

        def take(name, obj):
            if isinstance(obj, h5py.Dataset) and "wall_time" not in name:  # not the clock
                out[name] = obj[()]

        for group in ("frames", "probes", "diagnostics"):
            f[group].visititems(lambda n, o, g=group: take(f"{g}/{n}", o))
    return out


@pytest.mark.parametrize(
    "make",
    [
        lambda p: dam_break_2d(p, dp=0.146 / 12, t_end=0.3),
        lambda p: hydrostatic_tank(p, dim=2, dp=0.02, t_end=0.2),
    ],
    ids=["dam_break_2d", "tank_bed_force"],
)
def test_dry_wall_skip_is_bit_identical(solver, tmp_path, make):
    case = tmp_path / "case.h5"
    make(case)
    a = _everything(_run(case, tmp_path / "full.h5", False))
    b = _everything(_run(case, tmp_path / "skip.h5", True))
    assert a.keys() == b.keys()
    assert any(k.startswith("frames/") for k in a)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
