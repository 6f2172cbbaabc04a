"""Fixtures: synthetic runs (analytic signals) for the comparison and report tests."""

import matplotlib
import pytest
from hydrosph.postprocess.testing import write_synthetic_results

matplotlib.use("Agg")

L = 0.146  # Koshizuka & Oka column width (m)
SPEEDS = {"r-dp020": (0.02, 1.6), "r-dp010": (0.01, 1.45), "r-dp005": (0.005, 1.4)}

FRONT = {
    "name": "front",
    "sim": {"quantity": "front", "column_width": L},
    "lab": {"dataset": "koshizuka_oka1996", "args": {"source": "pysph"}},
}
SENSOR2 = {
    "name": "sensor2",
    "sim": {"quantity": "pressure", "probe": "S2"},
    "lab": {
        "dataset": "lobovsky2014_sensor2",
        "variable": "pressure",
        "band": ["pressure_lower", "pressure_upper"],
    },
}


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    """Three ok runs of a 'dam break' whose front moves at a known speed, one failed."""
    out = []
    for rid, (dp, speed) in SPEEDS.items():
        d = tmp_path_factory.mktemp(rid)
        p = write_synthetic_results(
            d / "results.h5", dp=dp, front_speed=speed, t_end=0.3, output_interval=0.01,
            wall_time=0.2 / dp, backend="cuda", device="NVIDIA H100",
            points={"S2": (1.61, 0.0, 0.015)},
        )  # fmt: skip
        out.append(
            {
                "run_id": rid,
                "params": {"dp": dp, "c0_factor": 10},
                "results": str(p),
                "metrics": None,
                "wall_time": 0.2 / dp,
                "device": "NVIDIA H100",
                "backend": "cuda",
                "code_version": "v0.1.0-synthetic",
                "status": "ok",
            }
        )
    out.append(
        {
            "run_id": "r-dp0025",
            "params": {"dp": 0.0025, "c0_factor": 10},
            "status": "failed",
            "message": "blow-up: density out of bounds at t = 0.12 s",
        }
    )
    return out
