"""Strong and weak scaling of the MPI decomposition over GPUs (issue "Multi-GPU scaling
run"), on the SPHERIC 2 dam break of bench/spheric2_case.py.

    python3 bench/scaling.py --solver build/cuda/hydrosph-solve --ranks 1,2,4,8 \\
        --json scaling.json          # on a machine with 8 GPUs (one rank per GPU)

- strong: one case (dp = --strong-dp, 0.0025 m: 49.5 M particles) on every rank count;
  efficiency T1 / (N T_N), T the wall time per simulated 0.1 s;
- weak: dp = --weak-dp (0.0034 m: 20.5 M particles at one rank) with the tank, column and
  box stretched along x N times for N ranks (spheric2_case.build's ``length``); the same
  time step, so the efficiency is T1 / T_N with T the wall time per step.

Every run with more than one rank is made with the overlap on and off
(HYDROSPH_MPI_OVERLAP) and with each transport of --transports: ``auto`` (device buffers
handed to MPI where the library is CUDA-aware, else staged) and ``staged``
(HYDROSPH_MPI_STAGING=1); the transport the solver used is read from its log. Each rank
takes GPU (node-local rank mod GPU count), so more ranks than GPUs share them; the table
says so. Timings come from results.h5 (step_wall_time, simulated_time, steps); the rows
go to --json after every run, so a call cut short keeps what it measured.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import h5py

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import spheric2_case  # noqa: E402

MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


def gpu_count() -> int:
    """GPUs the solver's ranks can take (nvidia-smi -L), 0 where there is none."""
    smi = shutil.which("nvidia-smi")
    if not smi:
        return 0
    r = subprocess.run([smi, "-L"], capture_output=True, text=True)
    return (
        sum(1 for line in r.stdout.splitlines() if line.startswith("GPU "))
        if r.returncode == 0
        else 0
    )


def case_file(work: Path, dp: float, length: float) -> Path:
    """The case, written once per (dp, length) (again when the generator changed)."""
    path = work / f"spheric2_dp{dp:g}_x{length:g}.h5"
    made = max(Path(spheric2_case.__file__).stat().st_mtime, Path(__file__).stat().st_mtime)
    if not path.exists() or path.stat().st_mtime < made:
        work.mkdir(parents=True, exist_ok=True)
        spheric2_case.write(str(path), dp, length=length)
    return path


def run(
    solver: Path,
    case: Path,
    out: Path,
    ranks: int,
    backend: str,
    steps: int,
    launcher: list[str],
    env: dict[str, str],
) -> dict:
    """One run; its timings from results.h5, the transport line from its log."""
    cmd = [str(solver), str(case), "-o", str(out / "results.h5"), "--backend", backend]
    cmd += ["--max-steps", str(steps)]  # not --quiet: the log names the halo transport
    if ranks > 1:
        exports = [a for k in env for a in ("-x", k)]
        cmd = [*launcher, "-np", str(ranks), *exports, *cmd]
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **MPI_ENV, **env})
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()[-2000:]}")
    transport = next(
        (
            line.split("halo transport", 1)[1].strip()
            for line in r.stderr.splitlines()
            if "halo transport" in line
        ),
        "",
    )
    with h5py.File(out / "results.h5") as f:
        a = f.attrs
        n = int(f["diagnostics/n_particles"][0])
        tw, sim, nsteps = float(a["step_wall_time"]), float(a["simulated_time"]), int(a["steps"])
        return {
            "ranks": int(a["ranks"]),
            "particles": n,
            "steps": nsteps,
            "step_time_ms": 1e3 * tw / nsteps,
            "wall_per_simulated_0.1s_s": 0.1 * tw / sim,
            "force_evaluations_per_s": float(a["force_evaluations_per_second"]),
            "transport": transport,
            "device": str(a["device"]),
            "backend": str(a["backend"]),
            "code_version": str(a["code_version"]),
            "total_wall_s": time.time() - t0,
        }


def variants(ranks: int, transports: list[str]) -> list[tuple[str, str, dict[str, str]]]:
    """(overlap, transport, environment) of the runs on `ranks` ranks."""
    if ranks == 1:
        return [("-", "-", {})]
    out = []
    for t in transports:
        for ov in ("on", "off"):
            env = {"HYDROSPH_MPI_OVERLAP": "1" if ov == "on" else "0"}
            if t == "staged":
                env["HYDROSPH_MPI_STAGING"] = "1"
            out.append((ov, t, env))
    return out


def efficiency(mode: str, row: dict, base: dict) -> float:
    """strong: T1 / (N T_N) of the wall time per simulated time; weak: T1 / T_N per step."""
    if mode == "strong":
        return base["wall_per_simulated_0.1s_s"] / (row["ranks"] * row["wall_per_simulated_0.1s_s"])
    return base["step_time_ms"] / row["step_time_ms"]


def print_table(rows: list[dict]) -> None:
    print(
        "| mode | ranks | GPUs | particles | overlap | transport | ms/step "
        "| wall per simulated 0.1 s | force-evals/s | efficiency | device | code |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        gpus = "-" if not r["gpus"] else f"{r['gpus']}" + (" (shared)" if r["gpus_shared"] else "")
        print(
            f"| {r['mode']} | {r['ranks']} | {gpus} | {r['particles']:,} | {r['overlap']} | "
            f"{r['transport_asked']}{': ' + r['transport'] if r['transport'] else ''} | "
            f"{r['step_time_ms']:.2f} | {r['wall_per_simulated_0.1s_s']:.1f} s | "
            f"{r['force_evaluations_per_s']:.3e} | {r['efficiency']:.3f} | "
            f"{r['device']} ({r['backend']}) | {r['code_version']} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--solver", default=os.environ.get("HYDROSPH_SOLVER", "build/cuda/hydrosph-solve")
    )
    ap.add_argument("--backend", default="cuda")
    ap.add_argument(
        "--ranks", default="1,2,4,8", help="comma-separated rank counts (1 is the baseline)"
    )
    ap.add_argument("--modes", default="strong,weak")
    ap.add_argument("--strong-dp", type=float, default=0.0025, help="m; 0.0025: 49.5 M particles")
    ap.add_argument(
        "--weak-dp", type=float, default=0.0034, help="m; 0.0034: 20.5 M particles per rank"
    )
    ap.add_argument(
        "--transports", default="auto,staged", help="auto (CUDA-aware where it can) and/or staged"
    )
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument(
        "--launcher",
        default="mpirun",
        help="the MPI launcher and its options, e.g. 'mpirun --oversubscribe'",
    )
    ap.add_argument("--work", default="build/scaling")
    ap.add_argument("--json", default="")
    a = ap.parse_args()
    counts = sorted({int(k) for k in a.ranks.split(",")})
    if counts[0] != 1:
        counts = [1, *counts]  # every efficiency is against one rank
    modes = [m for m in a.modes.split(",") if m]
    bad = [m for m in modes if m not in ("strong", "weak")]
    transports = [t for t in a.transports.split(",") if t]
    bad += [t for t in transports if t not in ("auto", "staged")]
    if bad:
        raise SystemExit(
            f"scaling.py: unknown mode or transport {bad} "
            "(modes: strong, weak; transports: auto, staged)"
        )
    launcher = shlex.split(a.launcher)
    features = subprocess.run(
        [a.solver, "--features"], capture_output=True, text=True
    ).stdout.split()
    if counts[-1] > 1 and "mpi" not in features:
        raise SystemExit(
            f"scaling.py: {a.solver} was built without MPI (--features: {' '.join(features)})"
        )
    ngpu = gpu_count() if a.backend != "cpu" else 0
    work = Path(a.work)
    rows: list[dict] = []
    failed: list[str] = []
    for mode in modes:
        base = None
        for n in counts:
            if base is None and n > 1:
                break  # no 1-rank run to measure against
            dp, length = (a.strong_dp, 1.0) if mode == "strong" else (a.weak_dp, float(n))
            case = case_file(work, dp, length)
            for ov, tr, env in variants(n, transports):
                out = work / f"{mode}-{n}-{ov}-{tr}"
                try:
                    r = run(Path(a.solver), case, out, n, a.backend, a.steps, launcher, env)
                except RuntimeError as e:  # reported; the other runs still go on
                    print(f"scaling.py: {mode}, {n} ranks: {e}", file=sys.stderr, flush=True)
                    failed.append(f"{mode}, {n} ranks, overlap {ov}, {tr}: {e}")
                    continue
                base = base or r
                r.update(
                    mode=mode,
                    overlap=ov,
                    transport_asked=tr,
                    gpus=min(n, ngpu) if ngpu else 0,
                    gpus_shared=bool(ngpu) and n > ngpu,
                    efficiency=efficiency(mode, r, base),
                    dp=dp,
                    length=length,
                )
                rows.append(r)
                if a.json:
                    Path(a.json).write_text(json.dumps(rows, indent=2))
                print(
                    f"{mode} {n} ranks, overlap {ov}, {tr}: {r['step_time_ms']:.2f} ms/step",
                    file=sys.stderr,
                    flush=True,
                )
    print_table(rows)
    if failed:
        print("\nfailed:\n" + "\n".join(failed))
        raise SystemExit(1)


if __name__ == "__main__":
    main()
