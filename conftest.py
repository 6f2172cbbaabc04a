"""Repository-wide pytest options: slow validations and GPU tests are opt-in."""

import os

import pytest


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", help="run tests marked slow")


def pytest_collection_modifyitems(config, items):
    run_slow = config.getoption("--runslow") or os.environ.get("HYDROSPH_SLOW") == "1"
    if not run_slow:
        skip = pytest.mark.skip(reason="slow: run with --runslow or HYDROSPH_SLOW=1")
        for item in items:
            if "slow" in item.keywords:
                item.add_marker(skip)
