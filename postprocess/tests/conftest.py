"""Fixtures: one synthetic results.h5 (analytic signals, see hydrosph.postprocess.testing)."""

import matplotlib
import pytest
from hydrosph.postprocess.testing import write_synthetic_results

matplotlib.use("Agg")


@pytest.fixture(scope="session")
def synthetic(tmp_path_factory):
    """results.h5 + results.xdmf with the helper's default signals (read-only)."""
    return write_synthetic_results(tmp_path_factory.mktemp("run") / "results.h5")
