"""Runs the solver benchmarks and prints one markdown row per case (docs/benchmarks.md).

    python bench/run.py [--solver PATH] [--backend cuda] [--cases spheric2_1M,spheric2_5M]
                        [--steps 300] [--json out.json]

Figures (issue "Core solver", Benchmark): particle force-evaluations per second (N x force
evaluations / s, two per step here), particle-steps per second, device bytes per particle
(peak allocation / N) and the wall time to simulate 1 s (step time / simulated time),
all over the time spent inside the step loop (the solver's `step_wall_time`).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import h5py

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import spheric2_case  # noqa: E402

CASES = {
    # name: dp (m) -> about 1.05 M and 4.9 M particles
    "spheric2_1M": 0.01,
    "spheric2_5M": 0.0056,
    "spheric2_100k": 0.022,
}


def run_case(solver: Path, name: str, work: Path, backend: str, steps: int) -> dict:
    work.mkdir(parents=True, exist_ok=True)
    case = work / f"{name}.h5"
    if not case.exists():
        spheric2_case.write(str(case), CASES[name])
    out = work / name / "results.h5"
    out.parent.mkdir(exist_ok=True)
    t0 = time.time()
    r = subprocess.run(
        [str(solver), str(case), "-o", str(out), "--backend", backend, "--max-steps", str(steps), "--quiet"],
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        raise SystemExit(f"{name}: solver failed ({r.returncode}): {r.stderr}")
    with h5py.File(out) as f:
        a = dict(f.attrs)
        n = int(f["diagnostics/n_particles"][0])
    tw, sim = float(a["step_wall_time"]), float(a["simulated_time"])
    return {
        "case": name,
        "particles": n,
        "backend": a["backend"],
        "device": a["device"],
        "code_version": a["code_version"],
        "steps": int(a["steps"]),
        "step_wall_time_s": tw,
        "simulated_time_s": sim,
        "force_evaluations_per_s": float(a["force_evaluations_per_second"]),
        "particle_steps_per_s": float(a["particle_steps_per_second"]),
        "bytes_per_particle": float(a["peak_device_bytes"]) / n,
        "wall_per_simulated_second_s": tw / sim if sim > 0 else float("nan"),
        "total_wall_s": time.time() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--solver", default=os.environ.get("HYDROSPH_SOLVER", "build/cpu/hydrosph-solve"))
    ap.add_argument("--backend", default="auto")
    ap.add_argument("--cases", default="spheric2_100k")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--work", default="build/bench")
    ap.add_argument("--json", default="")
    a = ap.parse_args()
    rows = [run_case(Path(a.solver), c, Path(a.work), a.backend, a.steps) for c in a.cases.split(",")]
    print("| case | particles | device | steps | force-evals/s | particle-steps/s | B/particle | wall per simulated s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(
            f"| {r['case']} | {r['particles']:,} | {r['device']} ({r['backend']}) | {r['steps']} | "
            f"{r['force_evaluations_per_s']:.3e} | {r['particle_steps_per_s']:.3e} | "
            f"{r['bytes_per_particle']:.0f} | {r['wall_per_simulated_second_s']:.1f} s |"
        )
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
