"""probes.nc round trip: CF attributes, values, netCDF4 format."""

import netCDF4
import numpy as np
import xarray as xr
from hydrosph.postprocess import open_results, write_probes_nc
from hydrosph.postprocess.testing import level_analytic


def test_round_trip(synthetic, tmp_path):
    out = write_probes_nc(synthetic, tmp_path / "probes.nc")
    assert out.exists() and not list(tmp_path.glob("*.part"))
    with netCDF4.Dataset(out) as nc:
        assert nc.data_model == "NETCDF4"
        assert nc.Conventions == "CF-1.10"
        for name, var in nc.variables.items():
            assert "long_name" in var.ncattrs(), name
            if var.dtype != str:
                assert "units" in var.ncattrs(), name
        assert set(nc.dimensions) == {"time", "gauge", "point", "body", "component"}
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds["time"].dtype == np.float64  # simulated seconds, not datetimes
        assert list(ds["gauge"].values) == ["G1", "G2"]
        assert ds["gauge"].attrs["cf_role"] == "timeseries_id"
        expected = level_analytic(ds["time"].values[:, None], ds["gauge_x"].values[None, :])
        np.testing.assert_allclose(ds["level"].values, expected, atol=1e-12)
        with open_results(synthetic) as res:
            xr.testing.assert_allclose(ds["velocity"], res.points()["velocity"])
            xr.testing.assert_allclose(ds["force"], res.forces()["force"])
        assert ds.attrs["hydrosph_code_version"] == "v0.1.0-synthetic"
