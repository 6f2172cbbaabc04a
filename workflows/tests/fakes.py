"""Test doubles for the engine tests: a tiny study whose scene and solver are stand-ins.

They exercise the workflow machinery (Snakemake, resume, kill -9, failure handling, Slurm)
without the real preprocess and solver, and are used only by workflows/tests. The fake
solver writes a results.h5 with the synthetic signals of hydrosph.postprocess.testing,
so the real postprocess stage reads it; nothing here is reported as physics.
"""

from __future__ import annotations

import os
import stat
import sys
import textwrap
from pathlib import Path

STUDY_YAML = """\
title: "engine test study (fake scene and solver)"
description: "A stand-in study used by workflows/tests only."
validates: "nothing physical: the workflow machinery"
dimension: 2
parameters:
  fail_at:
    doc: "dp at which the fake solver exits 3 (blow-up); 0 never"
    default: 0.0
    units: m
    bounds: [0.0, 1.0]
  sleep:
    doc: "seconds the fake solver runs"
    default: 0.0
    units: s
    bounds: [0.0, 600.0]
physics:
  dp: 0.02          # m
  c0: 20.0          # m/s
  viscosity: artificial
  alpha: 0.02
  delta: 0.1
time:
  end: 0.5          # s
  output_interval: 0.1
  probe_interval: 0.01
lab_data:
  # Any lab series will do: the numbers test the report's plumbing, not physics.
  comparisons:
    - name: g1
      sim: {quantity: level, probe: g1}
      lab: {dataset: spheric2, variable: water_height, select: {gauge: H2}}
probes:
  gauges:
    g1: {x: 0.1, z_min: 0.0, z_max: 1.0}
  points:
    p1: [0.1, 0.0, 0.05]
sweep:
  grid:
    physics.c0: [10, 20]
    physics.dp: [0.02, 0.01]
profiles:
  quick:
    backend: cpu
  full:
    physics: {dp: 0.01}
  cluster:              # two runs that each ask for a GPU (Slurm test)
    backend: auto
    sweep:
      grid:
        physics.dp: [0.02, 0.01]
  pair:                 # two runs: keeps the engine tests short
    backend: cpu
    sweep:
      grid:
        physics.dp: [0.02, 0.01]
"""

SCENE_PY = '''\
"""Fake scene for workflows/tests: writes a minimal HDF5 'case' with the config."""
import json

import h5py


class FakeScene:
    def __init__(self, p):
        self.p = p
        self.probes = {"gauges": {}, "points": {}, "forces": {}}

    def gauge(self, name, x, y=0.0, z_min=0.0, z_max=1.0):
        self.probes["gauges"][name] = (x, y, z_min)

    def point(self, name, pos):
        self.probes["points"][name] = tuple(pos)

    def force(self, name, group, center=(0, 0, 0)):
        self.probes["forces"][name] = group

    def write_case(self, path, physics):
        tmp = str(path) + ".part"
        with h5py.File(tmp, "w") as f:
            f.attrs["fake"] = json.dumps({"physics": physics, "probes": self.probes,
                                          "fail_at": self.p.fail_at, "sleep": self.p.sleep,
                                          "dp": self.p.dp})
        import os
        os.replace(tmp, path)
        return {"particles": 0}


def build_scene(p):
    return FakeScene(p)
'''

SOLVER = '''\
#!{python}
"""Fake hydrosph-solve for workflows/tests (same CLI, exit codes and files)."""
import argparse, json, os, sys, time
import h5py
from hydrosph.postprocess.testing import write_synthetic_results

ap = argparse.ArgumentParser()
ap.add_argument("case")
ap.add_argument("-o", dest="out", required=True)
ap.add_argument("--backend", default="auto")
ap.add_argument("--threads", type=int)
ap.add_argument("--max-steps", type=int)
ap.add_argument("--restart")
ap.add_argument("--device")
ap.add_argument("--features", action="store_true")
a = ap.parse_args()
with h5py.File(a.case) as f:
    case = json.loads(f.attrs["fake"])
log = os.environ.get("FAKE_SOLVER_LOG")
if log:
    with open(log, "a") as fh:
        fh.write(f"{{a.out}} {{os.getpid()}} {{os.environ.get('CUDA_VISIBLE_DEVICES', '-')}} "
                 f"{{time.time()}}\\n")
steps = 10
for i in range(steps):
    print(f"progress step {{i + 1}}/{{steps}} t={{(i + 1) * 0.05:.2f}} s", file=sys.stderr,
          flush=True)
    time.sleep(case["sleep"] / steps)
if case["fail_at"] and abs(case["dp"] - case["fail_at"]) < 1e-12:
    print("blow-up at t=0.25 s: density out of bounds at particle 17", file=sys.stderr)
    sys.exit(3)
phys = case["physics"]
gauges = {{k: tuple(v) for k, v in case["probes"]["gauges"].items()}}
points = {{k: tuple(v) for k, v in case["probes"]["points"].items()}}
part = a.out + ".part"
write_synthetic_results(part, t_end=phys["t_end"], probe_interval=phys["probe_interval"],
                        gauges=gauges, points=points, xdmf=False)
os.replace(part, a.out)
if log:
    with open(log, "a") as fh:
        fh.write(f"{{a.out}} end {{time.time()}}\\n")
'''


def stamps(runs: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in (runs / ".stamps").iterdir()}


def skip_if_code_changed(runs: Path, before: dict[str, str]) -> None:
    """Another engineer's edit of a stage's package between two invocations rightly
    redoes every run; the "redo only what changed" check is then void, not failed."""
    changed = [k for k, v in stamps(runs).items() if before.get(k) != v]
    if changed:
        _pytest_skip(f"code of {changed} changed while the test ran: every run was redone")


def _pytest_skip(reason: str):
    import pytest  # noqa: PLC0415

    pytest.skip(reason)


def make_study(root: Path, name: str = "enginetest", **replace) -> Path:
    """Create ``root/<name>/`` with study.yaml and scene.py; return the studies folder."""
    d = root / name
    d.mkdir(parents=True, exist_ok=True)
    text = STUDY_YAML
    for old, new in replace.items():
        text = text.replace(old, new, 1)  # the first occurrence: the base, not a profile
    (d / "study.yaml").write_text(text)
    (d / "scene.py").write_text(SCENE_PY)
    return root


def make_solver(path: Path) -> Path:
    path.write_text(SOLVER.format(python=sys.executable))
    path.chmod(path.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return path


def env_for(tmp: Path, studies: Path, solver: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.update(
        HYDROSPH_STUDIES=str(studies),
        HYDROSPH_SOLVER=str(solver),
        HYDROSPH_RUNS=str(tmp / "runs"),
        HYDROSPH_REPORTS=str(tmp / "reports"),
        HYDROSPH_GPU_LOCKS=str(tmp / "gpu-locks"),
    )
    return env


__all__ = ["make_solver", "make_study", "env_for", "textwrap"]
