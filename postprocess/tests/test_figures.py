"""Figures are written as PNG files of the expected size."""

import numpy as np
import xarray as xr
from hydrosph.postprocess import figures
from matplotlib.image import imread


def test_all_figures(tmp_path):
    t = np.linspace(0, 1, 50)
    da = xr.DataArray(np.sin(t), dims="time", coords={"time": t}, attrs={"units": "m"})
    figures.timeseries_figure({"run": da}, da + 0.1, (da, da + 0.2), path=tmp_path / "ts.png")
    grid = {
        "x": np.r_[0, 1, 2.0],
        "y": np.r_[0, 0, 1.0],
        "u": np.r_[1, 0, 1.0],
        "v": np.r_[0, 1, 1.0],
    }
    figures.velocity_field_figure(grid, grid, path=tmp_path / "vf.png")
    fits = {"c0=10": {"dp": [0.02, 0.01], "error": [0.4, 0.1], "order": 2.0, "constant": 1e3},
            "c0=20": {"dp": [0.02, 0.01], "error": [0.3, 0.2]}}  # fmt: skip
    figures.convergence_figure(fits, path=tmp_path / "cv.png")
    cost = {"wall time [s]": [1, 2, 3]}
    front = {"wall time [s]": [True, True, False]}
    figures.speed_error_figure(cost, [0.3, 0.1, 0.2], front, path=tmp_path / "se.png")
    for name, width in (("ts", 7.0), ("vf", 11.0), ("cv", 6.0), ("se", 5.0)):
        img = imread(tmp_path / f"{name}.png")
        assert img.shape[1] == round(width * figures.DPI)
    assert not list(tmp_path.glob("*.part*"))


def test_velocity_panels_share_one_colour_and_arrow_scale():
    sim = {"x": np.r_[0.0, 1.0], "y": np.r_[0.0, 0.0], "u": np.r_[0.1, 0.2], "v": np.r_[0.0, 0.0]}
    lab = {"x": np.r_[0.0, 1.0], "y": np.r_[0.0, 0.0], "u": np.r_[0.5, 1.0], "v": np.r_[0.0, 0.0]}
    fig = figures.velocity_field_figure(sim, lab)
    q = [c for ax in fig.axes[:2] for c in ax.collections]
    assert len(q) == 2
    assert q[0].norm.vmin == q[1].norm.vmin == 0.0
    assert q[0].norm.vmax == q[1].norm.vmax == 1.0  # the faster (lab) field sets both
    assert q[0].scale == q[1].scale
