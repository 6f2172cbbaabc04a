"""results.xdmf read back through VTK's XDMF reader; VTU export through meshio."""

import meshio
import numpy as np
import pytest
import pyvista as pv
from hydrosph.postprocess import XdmfCheckError, check_xdmf, export_vtu, open_results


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
