"""results.xdmf read back through VTK's XDMF reader; VTU export through meshio."""

import meshio
import numpy as np
import pytest
import pyvista as pv
from hydrosph.postprocess import XdmfCheckError, check_xdmf, export_vtu, open_results, write_xdmf
from hydrosph.postprocess.testing import split_into_rank_files, write_synthetic_results


def test_xdmf_opens_every_frame(synthetic):
    steps = check_xdmf(synthetic.with_suffix(".xdmf"), synthetic)
    assert [t for t, _ in steps] == pytest.approx(np.arange(11) * 0.1)
    with open_results(synthetic) as res:
        assert steps[0][1] == res.frame(0)["position"].shape[0]


def test_xdmf_check_catches_a_missing_frame(synthetic, tmp_path):
    text = synthetic.with_suffix(".xdmf").read_text()
    start = text.index('<Grid Name="frame_000010"')
    end = text.index("</Grid>", start) + len("</Grid>")
    bad = tmp_path / "results.xdmf"
    bad.write_text(text[:start] + text[end:].replace(synthetic.name, str(synthetic)))
    with pytest.raises(XdmfCheckError, match="time steps"):
        check_xdmf(bad, synthetic)


def test_export_vtu(synthetic, tmp_path):
    out = export_vtu(synthetic, 3, tmp_path / "frame3.vtu")
    m = meshio.read(out)
    with open_results(synthetic) as res:
        fr = res.frame(3)
    np.testing.assert_array_equal(m.points, fr["position"])
    np.testing.assert_array_equal(m.point_data["id"], fr["id"])
    np.testing.assert_allclose(m.point_data["velocity"], fr["velocity"])
    grid = pv.read(out)  # VTK, as ParaView reads it
    assert grid.n_points == grid.n_cells == fr["id"].size
    assert "pressure" in grid.point_data


def test_xdmf_of_rank_files_opens_every_frame(tmp_path):
    """Schema 2: write_xdmf makes each frame a spatial collection of the rank files (the
    empty piece left out); VTK's reader gives the joined frame, positions as the reader's."""
    p = write_synthetic_results(tmp_path / "results.h5", xdmf=False)
    split_into_rank_files(p, 3)
    x = write_xdmf(p)
    text = x.read_text()
    assert 'CollectionType="Spatial"' in text and "results.rank0001.h5:/frames/000000" in text
    assert "results.rank0002.h5" not in text  # its pieces are all empty
    steps = check_xdmf(x, p)
    with open_results(p) as res:
        assert [n for _, n in steps] == [res.frame(i)["id"].size for i in range(res.n_frames)]


def test_xdmf_gets_a_plain_files_mode(tmp_path):
    # mkstemp's 0600 survived the rename: others' ParaView could not open the index
    p = write_synthetic_results(tmp_path / "results.h5", xdmf=False)
    x = write_xdmf(p)
    assert x.stat().st_mode == p.stat().st_mode  # h5py created results.h5 plainly
