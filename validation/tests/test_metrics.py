"""Metrics against hand-computed cases."""

import numpy as np
import pytest
import xarray as xr
from hydrosph.validation.metrics import (
    TimeOverlapError,
    band_fraction,
    bias,
    common_time_base,
    compare_series,
    front_error,
    nrmse,
    observed_order,
    pareto_front,
    peak_errors,
    richardson_order,
    rmse,
)


def series(t, v):
    return xr.DataArray(np.asarray(v, float), dims="time", coords={"time": np.asarray(t, float)})


def test_scalar_metrics_by_hand():
    s, lab = [1.0, 2.0, 3.0], [1.0, 2.0, 5.0]
    assert rmse(s, lab) == pytest.approx(np.sqrt(4 / 3))  # errors 0, 0, -2
    assert nrmse(s, lab) == pytest.approx(np.sqrt(4 / 3) / 4)  # lab range 1..5
    assert bias(s, lab) == pytest.approx(-2 / 3)
    assert band_fraction([0.5, 1.5, 2.5, 3.5], [0, 1, 3, 3], [1, 2, 4, 4]) == 0.75
    with pytest.raises(ValueError, match="1 of 3 values are NaN"):
        rmse([1.0, np.nan, 3.0], lab)
    with pytest.raises(ValueError, match="constant"):
        nrmse([1, 2], [3, 3])


def test_peak_errors_by_hand():
    e = peak_errors([0, 1, 2, 3], [0, 5, 1, 0], [0, 0.5, 1.5, 2.5], [0, 1, 4, 0])
    assert e["peak_value_error"] == 1.0
    assert e["peak_relative_error"] == 0.25
    assert e["peak_time_error"] == pytest.approx(1.0 - 1.5)
    assert peak_errors([0, 1], [-3, 1], [0, 1], [-2, 0], mode="abs")["peak_value_error"] == -1


def test_observed_order_exact_power_law():
    dp = np.array([0.04, 0.02, 0.01])
    fit = observed_order(dp, 3.0 * dp**2)
    assert fit["order"] == pytest.approx(2.0) and fit["constant"] == pytest.approx(3.0)
    assert fit["r2"] == pytest.approx(1.0)
    # two runs: p = ln(e1/e2)/ln(dp1/dp2) = ln(4)/ln(2)
    assert observed_order([0.2, 0.1], [0.8, 0.2])["order"] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="2 or more distinct dp"):
        observed_order([0.1, 0.1], [1, 2])


def test_richardson_order():
    f = lambda h: 1.0 + 0.5 * h**1.5  # noqa: E731
    assert richardson_order(f(1.0), f(2.0), f(4.0), 2.0) == pytest.approx(1.5)


def test_pareto_front_by_hand():
    # (cost, error): a (1, 5) front, b (2, 3) front, c (3, 4) beaten by b, d (4, 1) front
    mask = pareto_front([1, 2, 3, 4], [5, 3, 4, 1])
    assert mask.tolist() == [True, True, False, True]


def test_common_time_base_and_overlap_errors():
    sim = series([0, 1, 2, 3], [0, 10, 20, 30])
    lab = series([1.5, 2.5, 3.5], [0, 0, 0])
    s, lab_in = common_time_base(sim, lab)
    assert lab_in["time"].values.tolist() == [1.5, 2.5]
    assert s.values.tolist() == [15.0, 25.0]  # linear interpolation
    with pytest.raises(TimeOverlapError, match=r"sim covers \[0, 3\] s, lab \[5, 6\] s"):
        common_time_base(sim, series([5, 6], [0, 0]), names=("sim", "lab"))


def test_compare_series_analytic():
    t = np.linspace(0, 2, 401)
    lab = series(t, np.sin(np.pi * t) + 0.1)
    sim = series(t[::2], np.sin(np.pi * t[::2]))
    band = (lab - 0.05, lab + 0.2)
    m = compare_series(sim, lab, band=band, window=(0.0, 1.0))
    assert m["bias"] == pytest.approx(-0.1, abs=1e-4)
    assert m["rmse"] == pytest.approx(0.1, abs=1e-4)
    assert m["band_fraction"] == 0.0  # always 0.1 low, band reaches 0.05 below
    assert m["peak_time_error"] == pytest.approx(0.0, abs=1e-12)
    assert m["t_end"] == pytest.approx(1.0)


def test_front_error_by_hand():
    lab = series([0.0, 1.0, 2.0], [1.0, 1.5, 2.5])
    sim = series([0.0, 0.5, 1.0, 1.5, 2.0], [1.0, 1.2, 1.6, 2.0, 2.4])
    e = front_error(sim, lab)
    assert e["rmse"] == pytest.approx(np.sqrt((0 + 0.01 + 0.01) / 3))
    assert e["max_abs_error"] == pytest.approx(0.1)
    assert e["bias"] == pytest.approx(0.0)
