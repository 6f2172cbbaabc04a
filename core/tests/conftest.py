"""Fixtures of the solver's physics tests: the solver binary and a work folder."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from casegen import solver_path  # noqa: E402


@pytest.fixture(scope="session")
def solver():
    p = solver_path()
    if not p.exists():
        pytest.skip(f"solver not built at {p} (run `make core` or set HYDROSPH_SOLVER)")
    return p
