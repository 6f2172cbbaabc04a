#!/usr/bin/env bash
# Decomposition overhead on one GPU (issue "Many GPUs", Benchmark): the same case on
# 1 rank and on N ranks sharing the GPU, the N-rank run with the predicted-state halo
# exchange overlapping the interior force evaluation (the default) and without it
# (HYDROSPH_MPI_OVERLAP=0; the results are bit-identical), force-evaluations/s from
# results.h5.
#   bash bench/mpi_overhead.sh SOLVER CASE.h5 STEPS [N]
set -uo pipefail
solver=$1 case=$2 steps=$3 n=${4:-2}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work=$(mktemp -d)
"$solver" "$case" -o "$work/r1/results.h5" --backend cuda --max-steps "$steps" --quiet || exit 1
for ov in 1 0; do
  HYDROSPH_MPI_OVERLAP=$ov mpirun --oversubscribe -x HYDROSPH_MPI_OVERLAP -np "$n" "$solver" "$case" \
    -o "$work/r$n-overlap$ov/results.h5" --backend cuda --max-steps "$steps" --quiet || exit 1
done
python3 - "$work" "$n" <<'PY'
import sys, h5py
w, n = sys.argv[1], sys.argv[2]
for r, label in (("1", ""), (f"{n}-overlap1", ", overlap on"), (f"{n}-overlap0", ", overlap off")):
    with h5py.File(f"{w}/r{r}/results.h5") as f:
        a = f.attrs
        print(f"ranks {a['ranks']}{label}: {int(f['diagnostics/n_particles'][0])} particles, {a['steps']} steps, "
              f"{a['force_evaluations_per_second']:.3e} force-evals/s, step wall {a['step_wall_time']:.2f} s, "
              f"{a['device']}")
PY
