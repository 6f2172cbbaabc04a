"""Derived quantities against hand-computed values."""

import numpy as np
import pytest
import xarray as xr
from hydrosph.postprocess import (
    body_frame,
    characteristic_depth,
    front_position,
    gauge_depth,
    heading_axes,
    open_results,
    peak,
    time_average,
    window_averages,
)
from hydrosph.postprocess.testing import front_analytic


def ramp(n=100, dt=0.1):
    t = np.arange(n) * dt
    return xr.DataArray(t.copy(), dims="time", coords={"time": t}, name="ramp")


def test_time_average_of_a_ramp():
    # samples 0.0 .. 0.9 s of u = t: mean 0.45 exactly
    assert float(time_average(ramp(), 0.0, 1.0)) == pytest.approx(0.45, abs=1e-12)
    with pytest.raises(ValueError, match=r"window \[5.0, 20.0\) s is not inside ramp"):
        time_average(ramp(), 5.0, 20.0)


def test_window_averages_drop_incomplete_windows():
    # 10 s of samples (0 .. 9.9 s): three complete 3 s windows, means 1.45, 4.45, 7.45
    w = window_averages(ramp(), 3.0)
    np.testing.assert_allclose(w.values, [1.45, 4.45, 7.45], atol=1e-12)
    np.testing.assert_allclose(w["window_start"], [0, 3, 6])


def test_gauge_depth_and_characteristic_depth(synthetic):
    with open_results(synthetic) as res:
        g = res.gauges()
    d = gauge_depth(g, {"G1": 0.1, "G2": 0.05})
    np.testing.assert_allclose(d.sel(gauge="G1"), g["level"].sel(gauge="G1") - 0.1)
    assert d.attrs["units"] == "m"
    c = characteristic_depth(d, {"pool1": ("G1", "G2")})
    expected = 0.5 * (g["level"].sel(gauge="G1") - 0.1 + g["level"].sel(gauge="G2") - 0.05)
    np.testing.assert_allclose(c.sel(pool="pool1"), expected, atol=1e-12)
    with pytest.raises(KeyError, match=r"gauges \['X'\] not recorded"):
        characteristic_depth(d, {"pool2": ("G1", "X")})


def test_body_frame_of_a_turned_ship():
    f = xr.DataArray(
        [[[3.0, 4.0, -1.0]]], dims=("time", "body", "component"),
        coords={"component": list("xyz"), "body": ["ship"]},
    )  # fmt: skip
    # ship axis at 90 deg: longitudinal = +y, transverse = -x
    b = body_frame(f, heading_axes(np.pi / 2))
    np.testing.assert_allclose(b.values[0, 0], [4.0, -3.0, -1.0], atol=1e-12)
    assert list(b["component"].values) == ["longitudinal", "transverse", "vertical"]
    with pytest.raises(ValueError, match="not orthonormal"):
        body_frame(f, 2 * np.eye(3))


def test_peak_value_and_time():
    t = np.linspace(0, 1, 101)
    da = xr.DataArray(-((t - 0.3) ** 2) + 2.0, dims="time", coords={"time": t})
    p = peak(da)
    assert float(p["peak_value"]) == pytest.approx(2.0)
    assert float(p["peak_time"]) == pytest.approx(0.3)
    assert float(peak(da, mode="min")["peak_time"]) == pytest.approx(1.0)


def test_front_ignores_isolated_splash(synthetic):
    with open_results(synthetic) as res:
        f = front_position(res)
        raw = front_position(res, min_neighbours=0)
    expected = front_analytic(f["time"].values)
    np.testing.assert_allclose(f.values, expected, atol=1e-12)
    np.testing.assert_allclose(raw.values, expected + 0.05, atol=1e-12)
    assert f.attrs["units"] == "m"
    # origin shifts the front: measured from a wall at x = 0.1
    shifted = front_position(synthetic, origin=0.1)
    np.testing.assert_allclose(shifted.values, expected - 0.1, atol=1e-12)
