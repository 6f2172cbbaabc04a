"""The results.h5 reader against the synthetic file's analytic signals."""

import tracemalloc

import h5py
import numpy as np
import pytest
from hydrosph.postprocess import ResultsFormatError, front_position, open_results
from hydrosph.postprocess.testing import G, front_analytic, level_analytic, write_synthetic_results


def test_provenance_and_frame_times(synthetic):
    with open_results(synthetic) as res:
        assert res.attrs["code_version"] == "v0.1.0-synthetic"
        assert res.attrs["backend"] == "cpu"
        assert res.config["dp"] == 0.01
        np.testing.assert_allclose(res.frame_times, np.arange(11) * 0.1, atol=1e-12)
        assert res.n_frames == 11


def test_gauges_are_the_analytic_level(synthetic):
    with open_results(synthetic) as res:
        ds = res.gauges()
    assert ds["level"].dims == ("time", "gauge")
    assert list(ds["gauge"].values) == ["G1", "G2"]
    assert ds["level"].attrs["units"] == "m" and ds["level"].attrs["long_name"]
    assert ds["time"].attrs["units"] == "s"
    t = ds["time"].values
    expected = level_analytic(t[:, None], ds["gauge_x"].values[None, :])
    np.testing.assert_allclose(ds["level"].values, expected, rtol=0, atol=1e-12)
    assert ds.attrs["device"] == "synthetic CPU"


def test_points_forces_diagnostics(synthetic):
    with open_results(synthetic) as res:
        pts, frc, diag = res.points(), res.forces(), res.diagnostics()
    assert pts["velocity"].dims == ("time", "point", "component")
    assert list(pts["component"].values) == ["x", "y", "z"]
    w = 2 * np.pi * pts["time"].values / 0.5
    # u_x = 0.4 sin(w) (1 + x) at point A (x = 0.3); p = rho g (0.3 - z) + 100 sin(w)
    np.testing.assert_allclose(
        pts["velocity"].sel(point="A", component="x"), 0.4 * np.sin(w) * 1.3, atol=1e-12
    )
    np.testing.assert_allclose(
        pts["pressure"].sel(point="B"), 1000 * G * 0.25 + 100 * np.sin(w), atol=1e-9
    )
    t = frc["time"].values
    np.testing.assert_allclose(
        frc["force"].sel(body="ship", component="x"), 1000 * np.sin(np.pi * t)
    )
    assert frc["torque"].attrs["units"] == "N m"
    assert diag["wall_time"].values[-1] == 12.5
    assert diag["kinetic_energy"].attrs["units"] == "J"


def test_frame_reads_one_frame(synthetic):
    with open_results(synthetic) as res:
        fr = res.frame(-1)
        assert fr["time"] == pytest.approx(1.0)
        assert set(fr) >= {"id", "position", "velocity", "density", "pressure", "kind"}
        fluid = fr["position"][fr["kind"] == 0]
        # the last frame's fluid: the analytic front plus the splash particle 0.05 m beyond
        assert fluid[:, 0].max() == pytest.approx(front_analytic(1.0) + 0.05)
        with pytest.raises(IndexError, match="frame 11 requested, the file has 11 frames"):
            res.frame(11)


def test_other_schema_version_is_named(tmp_path):
    p = write_synthetic_results(tmp_path / "old.h5", schema_version=2)
    with pytest.raises(ResultsFormatError, match=r"old\.h5: schema_version is 2"):
        open_results(p)


def test_wrong_schema_and_missing_probe(tmp_path):
    p = write_synthetic_results(tmp_path / "r.h5", gauges={}, xdmf=False)
    with open_results(p) as res, pytest.raises(ResultsFormatError, match="no gauges recorded"):
        res.gauges()
    with h5py.File(p, "a") as f:
        f.attrs["schema"] = "hydrosph-case"
    with pytest.raises(ResultsFormatError, match="schema is 'hydrosph-case'"):
        open_results(p)


def test_bad_shape_names_the_dataset(tmp_path):
    p = write_synthetic_results(tmp_path / "r.h5", xdmf=False)
    with h5py.File(p, "a") as f:
        del f["probes/gauges/level"]
        f["probes/gauges/level"] = np.zeros((5, 2))
    with open_results(p) as res, pytest.raises(ResultsFormatError, match="gauges/level has shape"):
        res.gauges()


def test_memory_stays_at_about_one_frame(tmp_path):
    # 21 frames of ~43k particles (~50 MB): probes and the front over all frames must
    # not hold more than a few frames at once.
    p = write_synthetic_results(
        tmp_path / "big.h5", particles_scale=10, output_interval=0.05, xdmf=False
    )
    size = p.stat().st_size
    tracemalloc.start()
    with open_results(p) as res:
        res.probes()
        front = front_position(res)
        frame_bytes = sum(a.nbytes for a in res.frame(0).values() if hasattr(a, "nbytes"))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert front.size == 21
    assert size > 15 * frame_bytes
    assert peak < 4 * frame_bytes, (peak, frame_bytes, size)


@pytest.mark.slow
def test_one_gigabyte_file_is_read_frame_by_frame(tmp_path):
    # 51 frames of ~390k particles: about 1 GB on disk
    p = write_synthetic_results(
        tmp_path / "huge.h5", particles_scale=30, output_interval=0.02, xdmf=False
    )
    assert p.stat().st_size > 0.9e9
    tracemalloc.start()
    with open_results(p) as res:
        res.probes()
        front = front_position(res)
        frame_bytes = sum(a.nbytes for a in res.frame(0).values() if hasattr(a, "nbytes"))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    np.testing.assert_allclose(front.values, front_analytic(front["time"].values), atol=1e-9)
    assert peak < 4 * frame_bytes < 0.1 * p.stat().st_size, (peak, frame_bytes)
