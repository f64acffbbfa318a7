#!/usr/bin/env bash
# cuda/tools/device_run.sh: everything one GPU-machine session measures, in one command.
# Run from the repository root with .deps/ (header-only packages, `dpkg -x`) and
# build-thesis/thesis_slam.cu (copy of shared/anchors/thesis_baseline) present:
#   build (preset gpu-core) -> CUDA tests -> ctest -> poleslam-bench (cuda, both modes, 1k..1M;
#   cpu 1k) -> thesis baseline on the same card -> kernel times (ncu) -> summary table.
# Logs go to $OUT (at most 8 files come back from the device machine).
set -u
OUT=${OUT:-/tmp/poleslam-out}
mkdir -p "$OUT"
S="$OUT/summary.txt"
J=$(nproc)
{
  nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.sm,clocks.max.sm --format=csv
  cmake --version | head -1
  echo "ninja $(ninja --version)"
  nvcc --version | tail -1
} >"$S" 2>&1
t0=$(date +%s)
# -k 0: one failing target (another room's test) must not stop the others from building.
# -Wno-error=maybe-uninitialized: tests/estimator/test_landmark_ekf.cpp trips it at -O3 (Release).
(cmake --preset gpu-core -DCMAKE_CXX_FLAGS=-Wno-error=maybe-uninitialized &&
  cmake --build build-gpu -j"$J" -- -k 0) >"$OUT/build.log" 2>&1
echo "build rc=$? in $(($(date +%s) - t0)) s" >>"$S"
cuobjdump --dump-resource-usage build-gpu/cuda/CMakeFiles/poleslam_cuda.dir/src/filter_kernels.cu.o \
  >"$OUT/resources.txt" 2>&1
timeout 300 build-gpu/tests/test_cuda_filter >"$OUT/test_cuda.log" 2>&1
echo "test_cuda_filter rc=$?" >>"$S"
(cd build-gpu && timeout 400 ctest -j4 --output-on-failure) >"$OUT/ctest.log" 2>&1
echo "ctest rc=$?" >>"$S"
# Sanitizers on the small end-to-end case (both modes' kernels, resampling included).
for tool in memcheck racecheck; do
  timeout 150 compute-sanitizer --tool "$tool" --error-exitcode 9 build-gpu/tests/test_cuda_filter \
    -tc="GPU bad*" >>"$OUT/ctest.log" 2>&1
  echo "compute-sanitizer $tool rc=$?" >>"$S"
done
B=build-gpu/bin/poleslam-bench
P=1024,4096,16384,65536,262144,1048576
BL="$OUT/bench.log"
: >"$BL"
for mode in fastslam1 thesis; do
  for variant in staged direct; do
    echo "## cuda update=$variant mode=$mode" >>"$BL"
    POLESLAM_CUDA_UPDATE=$variant timeout 200 "$B" --backend cuda --particles "$P" --mode "$mode" \
      >>"$BL" 2>&1
    echo "bench cuda $variant $mode rc=$?" >>"$S"
  done
  echo "## cpu mode=$mode" >>"$BL"
  timeout 100 "$B" --backend cpu --particles 1024 --mode "$mode" >>"$BL" 2>&1
  echo "bench cpu $mode rc=$?" >>"$S"
done
nvcc -O3 -std=c++17 -arch=sm_90 build-thesis/thesis_slam.cu -o /tmp/thesis_slam \
  >"$OUT/thesis_baseline.log" 2>&1 && timeout 150 /tmp/thesis_slam >>"$OUT/thesis_baseline.log" 2>&1
echo "thesis baseline rc=$?" >>"$S"
# Kernel durations at 65536 particles, fastslam1, after the warm-up lap.
timeout 150 ncu --metrics gpu__time_duration.sum --launch-skip 1500 --launch-count 14 \
  "$B" --backend cuda --particles 65536 --steps 20 --mode fastslam1 >"$OUT/ncu.txt" 2>&1
echo "ncu rc=$?" >>"$S"
echo "==== summary"
cat "$S"
echo "==== CUDA test messages"
grep -E "difference|per-step|divergent|FAILED|ERROR|Status|test cases|assertions|SKIPPED|rc=" "$OUT/test_cuda.log" | cut -c1-400
grep -E "tests passed|Failed|Skipped|\*\*\*" "$OUT/ctest.log"
echo "==== bench tables"
grep -E "^##|^[0-9]+ +(fastslam1|thesis)|bench:" "$BL"
echo "==== thesis baseline"
cat "$OUT/thesis_baseline.log" | tail -9
echo "==== ncu"
grep -E "k_|gpu__time" "$OUT/ncu.txt" | sed 's/poleslam::cuda_backend:://' | cut -c1-150 | tail -30
