#!/usr/bin/env bash
# cuda/tools/device_quick.sh: the short GPU session when device time is scarce. Runs binaries
# built here with the gpu-core preset (Release, sm_90) and copied to build-carry/ with
# libcudart.so.13 and the thesis baseline (nvcc -O3 -std=c++17 -arch=sm_90 thesis_slam.cu):
#   mkdir -p build-carry && cp build-gpu/bin/poleslam-bench build-gpu/tests/test_cuda_filter \
#     /usr/local/cuda/lib/libcudart.so.13 build-carry/
# device_run.sh is the full version (builds on the device, ctest, sanitizers, ncu).
set -u
OUT=${OUT:-/tmp/poleslam-out}
mkdir -p "$OUT"
C=build-carry
export LD_LIBRARY_PATH="$PWD/$C${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
S="$OUT/summary.txt"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv >"$S" 2>&1
timeout 200 "$C/test_cuda_filter" >"$OUT/test_cuda.log" 2>&1
echo "test_cuda_filter rc=$?" >>"$S"
P=1024,4096,16384,65536,262144,1048576
BL="$OUT/bench.log"
: >"$BL"
for run in "staged fastslam1" "staged thesis" "direct fastslam1" "direct thesis"; do
  set -- $run
  echo "## cuda update=$1 mode=$2" >>"$BL"
  POLESLAM_CUDA_UPDATE=$1 timeout 100 "$C/poleslam-bench" --backend cuda --particles "$P" \
    --mode "$2" >>"$BL" 2>&1
  echo "bench cuda $1 $2 rc=$?" >>"$S"
done
for mode in fastslam1 thesis; do
  echo "## cpu mode=$mode" >>"$BL"
  timeout 60 "$C/poleslam-bench" --backend cpu --particles 1024 --mode "$mode" >>"$BL" 2>&1
  echo "bench cpu $mode rc=$?" >>"$S"
done
timeout 100 "$C/thesis_slam" >"$OUT/thesis_baseline.log" 2>&1
echo "thesis baseline rc=$?" >>"$S"
echo "==== summary"
cat "$S"
echo "==== CUDA test messages"
grep -E "difference|per-step|divergent|ERROR|values|Status|test cases|assertions|SKIPPED|rc=" \
  "$OUT/test_cuda.log" | cut -c1-300
echo "==== bench tables"
grep -E "^##|^[0-9]+ +(fastslam1|thesis)|bench:" "$BL"
echo "==== thesis baseline"
tail -8 "$OUT/thesis_baseline.log"
