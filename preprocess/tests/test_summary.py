import numpy as np
from hydrosph.preprocess import Box, Scene
from hydrosph.preprocess.summary import BYTES_PER_PARTICLE


def test_summary_counts_and_quicklook(tmp_path):
    s = Scene(3, 0.05, ((-0.2, -0.2, -0.2), (1.2, 0.7, 0.9)))
    s.boundary(Box((0, 0, 0), (1.0, 0.5, 0.7), name="tank"), layers=3)
    s.fill(Box((0, 0, 0), (0.4, 0.5, 0.3), name="water"))
    s.boundary(
        Box((0.6, 0.1, 0), (0.8, 0.3, 0.2), name="block"), layers=2, direction="inward", group=1
    )
    sm = s.summary()
    p = s.build()
    assert sm.fluid == 8 * 10 * 6 == np.count_nonzero(p.kind == 0)
    assert sm.boundary == np.count_nonzero(p.kind == 1)
    assert sum(sm.groups.values()) == sm.boundary and set(sm.groups) == {0, 1}
    assert sm.min_feature_object == "block" and np.isclose(sm.min_feature_particles, 4.0)
    assert sm.estimated_gpu_bytes >= sm.total * BYTES_PER_PARTICLE
    text = str(sm)
    assert "fluid 480" in text and "boundary block [Box] (group 1)" in text
    png = tmp_path / "scene.png"
    s.quicklook(png)
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"
