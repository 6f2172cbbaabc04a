"""End to end: a small 2D dam break (Koshizuka & Oka 1996: column L x 2L, tank 4L) built
with hydrosph.preprocess, run by the real solver, its surge front against the experiment.

Runs only where both exist: the solver binary (``$HYDROSPH_SOLVER`` or
build/cpu/hydrosph-solve) and the scene API of hydrosph.preprocess (``Scene.write_case``).

Tolerance: over the experiment's points up to T = 3, RMSE of Z = z/L below 0.35 and no
point more than 0.7 off, with the simulated front ahead on average (bias > 0). Numerical
fronts lead this experiment: the gate is lifted in a finite time and the bed has friction,
neither of which the model has (Colagrossi & Landrini 2003, J. Comput. Phys. 191, 448, on
the same data; Koshizuka & Oka's own MPS front leads too). 0.35 is about 12 % of the front
travel compared (Z from 1 to about 3); a wrong time scale, origin or splash filter moves the
front by more than that.
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hydrosph.validation import compute_run_metrics

REPO = Path(__file__).resolve().parents[2]
SOLVER = Path(os.environ.get("HYDROSPH_SOLVER", REPO / "build" / "cpu" / "hydrosph-solve"))
L = 0.146  # m, column width (height 2L), as in the experiment
DP = L / 20
T_END = 3.0 / np.sqrt(2 * 9.81 / L)  # T = 3: before the front reaches the far wall (Z = 4)


def _scene_api():
    try:
        from hydrosph.preprocess import Box, Scene
    except ImportError:
        return None
    return (Box, Scene) if hasattr(Scene, "write_case") else None


def write_case(path: Path) -> Path:
    Box, Scene = _scene_api()
    pad = 4 * DP
    scene = Scene(2, DP, ((-pad, -pad, -pad), (4 * L + pad, pad, 3 * L + pad)),
                  title="Koshizuka & Oka 1996 dam break, 2D")  # fmt: skip
    scene.boundary(Box((0.0, -pad, 0.0), (4 * L, pad, 3 * L), name="tank"), layers=3)
    scene.fill(Box((0.0, -pad, 0.0), (L, pad, 2 * L), name="column"))
    physics = {
        "kernel": "wendland_c2", "rho0": 1000.0, "hfac": 1.3, "c0_factor": 20.0,
        "c0_depth": 2 * L, "gravity": [0.0, 0.0, -9.81], "viscosity": "artificial",
        "alpha": 0.02, "density_diffusion": "molteni_colagrossi2009", "delta": 0.1,
        "boundary": "dbc", "integrator": "symplectic", "t_end": float(T_END),
        "output_interval": 0.01, "probe_interval": 0.01,
    }  # fmt: skip
    scene.write_case(path, physics)
    return path


@pytest.mark.skipif(
    not (SOLVER.is_file() and os.access(SOLVER, os.X_OK)),
    reason=f"solver binary not built ({SOLVER}; set HYDROSPH_SOLVER or `make core`)",
)
@pytest.mark.skipif(
    _scene_api() is None, reason="hydrosph.preprocess has no Scene.write_case (case writer)"
)
def test_dambreak_front_against_koshizuka_oka(tmp_path):
    case = write_case(tmp_path / "case.h5")
    res = subprocess.run([str(SOLVER), str(case), "--quiet"], capture_output=True, text=True,
                         timeout=900)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    spec = {"comparisons": [{
        "name": "front",
        # particle centres sit dp/2 inside the water: measure to the edge (wall at 0)
        "sim": {"quantity": "front", "column_width": L, "origin": -DP / 2},
        "lab": {"dataset": "koshizuka_oka1996", "args": {"source": "pysph"}},
    }]}  # fmt: skip
    m = compute_run_metrics(tmp_path / "results.h5", spec)["comparisons"]["front"]
    assert m["n_samples"] >= 8
    assert m["rmse"] < 0.35, m
    assert m["max_abs_error"] < 0.7, m
    assert m["bias"] > 0.0, m
