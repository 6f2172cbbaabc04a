"""The results.h5 reader against the synthetic file's analytic signals."""

import tracemalloc

import h5py
import numpy as np
import pytest
from hydrosph.postprocess import ResultsFormatError, front_position, open_results
from hydrosph.postprocess.testing import (
    G,
    front_analytic,
    level_analytic,
    split_into_rank_files,
    write_synthetic_results,
)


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
    p = write_synthetic_results(tmp_path / "old.h5", schema_version=3)
    with pytest.raises(ResultsFormatError, match=r"old\.h5: schema_version is 3"):
        open_results(p)


def _rank_split(tmp_path, ranks=3):
    (tmp_path / "one").mkdir()
    one = write_synthetic_results(tmp_path / "one" / "results.h5", xdmf=False)
    (tmp_path / "many").mkdir()
    many = tmp_path / "many" / "results.h5"
    many.write_bytes(one.read_bytes())
    return one, many, split_into_rank_files(many, ranks)


def test_rank_files_read_as_one_frame(tmp_path):
    """Schema 2 (a run of several ranks): every frame joins the rank files' rows in rank
    order, so it equals the one-file frame row for row; probes are unchanged."""
    one, many, files = _rank_split(tmp_path)
    with open_results(one) as a, open_results(many) as b:
        assert b.rank_files == files and a.rank_files == []
        np.testing.assert_array_equal(a.frame_times, b.frame_times)
        for i in range(a.n_frames):
            x, y = a.frame(i), b.frame(i)
            assert set(x) == set(y)
            for k in x:
                np.testing.assert_array_equal(x[k], y[k], err_msg=f"frame {i} {k}")
            assert b.frame_rank_rows(i).sum() == x["id"].size
            assert b.frame_rank_rows(i)[-1] == 0
        assert b.frame(2, ("position",))["position"].shape == a.frame(2)["position"].shape
        assert b.gauges().equals(a.gauges().assign_attrs(b.gauges().attrs))
        assert front_position(b).equals(front_position(a))


def test_missing_rank_file_is_named(tmp_path):
    _, many, files = _rank_split(tmp_path)
    files[1].unlink()
    with pytest.raises(
        ResultsFormatError, match=r"results\.rank0001\.h5 \(rank 1 of the 3 .*rank file missing"
    ):
        open_results(many)


@pytest.mark.parametrize(
    "damage,message",
    [
        (lambda f: f.attrs.__setitem__("case_sha256", "1" * 64), "case_sha256="),
        (lambda f: f.attrs.__setitem__("rank", 0), "rank=0 \\(expected 2\\)"),
        (lambda f: _drop_rows(f), "rows 1 "),
        (lambda f: f["frames"].attrs.__setitem__("count", 4), "has 4 frames"),
    ],
    ids=["other-case", "wrong-rank", "rows", "count"],
)
def test_mismatching_rank_file_is_named(tmp_path, damage, message):
    _, many, files = _rank_split(tmp_path)
    with h5py.File(files[2], "a") as f:
        damage(f)
    with pytest.raises(ResultsFormatError, match=r"results\.rank0002\.h5 .*" + message):
        open_results(many)


def _drop_rows(f):
    """Rank 2's piece of frame 4 is empty (see split_into_rank_files): give it one row."""
    g = f["frames/000004"]
    for k in list(g):
        shape = (1, *g[k].shape[1:])
        del g[k]
        g[k] = np.zeros(shape)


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
