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
    figures.convergence_figure([0.02, 0.01], [0.4, 0.1], order=2.0, constant=1000.0,
                               path=tmp_path / "cv.png")  # fmt: skip
    cost = {"wall time [s]": [1, 2, 3]}
    front = {"wall time [s]": [True, True, False]}
    figures.speed_error_figure(cost, [0.3, 0.1, 0.2], front, path=tmp_path / "se.png")
    for name, width in (("ts", 7.0), ("vf", 11.0), ("cv", 5.5), ("se", 5.0)):
        img = imread(tmp_path / f"{name}.png")
        assert img.shape[1] == round(width * figures.DPI)
    assert not list(tmp_path.glob("*.part*"))
