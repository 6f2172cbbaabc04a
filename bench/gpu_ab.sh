#!/usr/bin/env bash
# A/B benchmark on one GPU: builds several source trees (or one tree with several compile
# flags) at the same time and runs the same benchmark cases with each on the same card,
# so that two commits are compared on one machine (H100 cards differ by a few percent).
#   bash bench/gpu_ab.sh NAME=TREE[:CUDA_FLAGS] ...
# e.g. bash bench/gpu_ab.sh before=/tmp/old after=. batch4=.:-DHYDROSPH_PAIR_BATCH=4
# Environment: CASES (default spheric2_1M), STEPS (300), REPEAT (2: the runs alternate
# between the builds), PROFILE=1 also profiles the force kernel of each build with Nsight
# Compute (instructions, active threads per instruction, issue slots); BUILD_ONLY=1 stops
# after the builds, SKIP_BUILD=1 reuses them. Logs and JSON go to $OUT (or
# build/gpu-logs). The benchmark cases come from this script's own tree.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cases=${CASES:-spheric2_1M}
steps=${STEPS:-300}
repeat=${REPEAT:-2}
out=${OUT:-build/gpu-logs}
mkdir -p "$out"
names=()
for spec in "$@"; do
  name=${spec%%=*}
  rest=${spec#*=}
  tree=${rest%%:*}
  flags=""
  [ "$rest" != "$tree" ] && flags=${rest#*:}
  names+=("$name")
  [ "${SKIP_BUILD:-0}" = 1 ] && continue
  (cmake -S "$tree/core" -B "/tmp/ab/$name" -DCMAKE_BUILD_TYPE=Release -DHYDROSPH_CUDA=ON -DHYDROSPH_TESTS=OFF \
    -DCMAKE_CUDA_ARCHITECTURES=90 "-DCMAKE_CUDA_FLAGS=$flags -Xptxas -v" &&
    cmake --build "/tmp/ab/$name" -j4) >"$out/build-$name.txt" 2>&1 &
done
wait
[ "${BUILD_ONLY:-0}" = 1 ] && exit 0
for name in "${names[@]}"; do
  [ -x "/tmp/ab/$name/hydrosph-solve" ] || { echo "BUILD FAILED: $name"; grep -E "error" "$out/build-$name.txt" | head; }
  # registers and shared memory of the 3D Wendland artificial-viscosity Fourtakas kernel
  grep -A2 "ForcesEvaluatorILi3ENS_10WendlandC2ILi3EEELNS_13ViscosityTypeE0ELNS_13DiffusionTypeE2" \
    "$out/build-$name.txt" | grep -E "registers|stack" | head -2 | sed "s/^/$name: /"
done
for ((k = 0; k < repeat; ++k)); do
  for name in "${names[@]}"; do
    [ -x "/tmp/ab/$name/hydrosph-solve" ] || continue
    python3 "$here/bench/run.py" --solver "/tmp/ab/$name/hydrosph-solve" --backend cuda --cases "$cases" \
      --steps "$steps" --work /tmp/hydrosph-bench --json "$out/bench-$name-$k.json" >"$out/bench-$name-$k.txt" 2>&1
    grep -E "^\| [a-z]" "$out/bench-$name-$k.txt" | grep -v "^| case" | sed "s/^/$name run $k: /"
  done
done
if [ "${PROFILE:-0}" = 1 ]; then
  case1=$(echo "$cases" | cut -d, -f1)
  for name in "${names[@]}"; do
    [ -x "/tmp/ab/$name/hydrosph-solve" ] || continue
    ncu --kernel-name-base mangled --kernel-name regex:ForcesEvaluator --launch-skip 20 --launch-count 1 \
      --section SpeedOfLight --section Occupancy --section LaunchStats --section WarpStateStats \
      --section InstructionStats --section ComputeWorkloadAnalysis --section MemoryWorkloadAnalysis \
      --metrics smsp__thread_inst_executed_per_inst_executed.ratio,smsp__inst_executed.sum \
      "/tmp/ab/$name/hydrosph-solve" "/tmp/hydrosph-bench/$case1.h5" -o "/tmp/ab/prof-$name.h5" \
      --backend cuda --max-steps 15 --quiet >"$out/ncu-$name.txt" 2>&1
    echo "== $name"
    grep -E "^ +(Duration|Registers Per|Achieved Occupancy|Compute \(SM\) Throughput|Memory Throughput|Issue Slots Busy|Executed Ipc A|L1/TEX Hit|Shared Memory Config|Dynamic Shared|Static Shared|smsp__thread_inst|smsp__inst_executed)" \
      "$out/ncu-$name.txt" | head -16
  done
fi
