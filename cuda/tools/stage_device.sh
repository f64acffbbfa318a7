#!/usr/bin/env bash
# cuda/tools/stage_device.sh DEST [BUILD [BASE_BUILD]]: everything cuda/tools/device_quick.sh runs,
# copied into DEST so that a GPU session spends no device time compiling (the GPU machine has no
# package registry):
#   DEST/bin        stripped test_cuda_filter, test_cuda_sim_parity, test_cuda_localizer,
#                   poleslam-bench, poleslam from
#                   BUILD (default build), the shared libraries they need, and the 2013 thesis
#                   kernels built with nvcc for sm_90 (THESIS_SRC)
#   DEST/base/bin   poleslam-bench of BASE_BUILD (optional: an older build, timed on the same card)
#   DEST/suite      the unseen-world suite files (platform/sim/suite)
#   DEST/mrclam     MRCLAM Dataset 1 robot 1 (MRCLAM_DIR, if present: ~8 MB)
#   DEST/loc        the log and saved map of platform/sim/worlds/lab_hall_asym.yaml, for
#                   localisation from an unknown start
#   DEST/device_quick.sh
# Then, on the device: `run` with carry [DEST relative to the repository root] and the command
# `LIMIT=540 bash DEST/device_quick.sh`.
set -eu
DEST=$1
BUILD=${2:-build}
BASE=${3:-}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
THESIS=${THESIS_SRC:-$ROOT/../shared/anchors/thesis_baseline/thesis_slam.cu}
MRCLAM=${MRCLAM_DIR:-$ROOT/../shared/data/utias_mrclam/MRCLAM_Dataset1}
mkdir -p "$DEST/bin"
stage_bins() {  # from-build to-dir names...
  local from=$1 to=$2
  shift 2
  for f in "$@"; do
    if [ -x "$from/$f" ]; then strip -o "$to/$(basename "$f")" "$from/$f"; fi
  done
  for lib in libcudart.so.13 libyaml-cpp.so.0.7 libmodbus.so.5; do
    p=$(ldd "$to"/* 2>/dev/null | awk -v l="$lib" '$1 == l {print $3; exit}')
    if [ -n "$p" ]; then cp -L "$p" "$to/$lib"; fi
  done
}
stage_bins "$BUILD" "$DEST/bin" tests/test_cuda_filter tests/test_cuda_sim_parity \
  tests/test_cuda_localizer bin/poleslam-bench bin/poleslam
mkdir -p "$DEST/loc"
# The default world with two poles moved (the default one is symmetric: a global start cannot
# converge on it, docs/localisation.md).
"$BUILD/bin/poleslam" sim --world "$ROOT/platform/sim/worlds/lab_hall_asym.yaml" \
  --write-log "$DEST/loc/world.log" --save-map "$DEST/loc/world.map" > /dev/null
if [ -n "$BASE" ]; then
  mkdir -p "$DEST/base/bin"
  stage_bins "$BASE" "$DEST/base/bin" bin/poleslam-bench
fi
if [ ! -x "$DEST/bin/thesis_slam" ] || [ "$THESIS" -nt "$DEST/bin/thesis_slam" ]; then
  nvcc -O3 -std=c++17 -arch=sm_90 "$THESIS" -o "$DEST/bin/thesis_slam"
fi
rm -rf "$DEST/suite" && cp -r "$ROOT/platform/sim/suite" "$DEST/suite"
if [ -d "$MRCLAM" ]; then
  mkdir -p "$DEST/mrclam/derived_echen4628_fastslam1"
  cp "$MRCLAM"/Barcodes.dat "$MRCLAM"/Landmark_Groundtruth.dat "$MRCLAM"/Robot1_* "$DEST/mrclam/"
  cp "$MRCLAM"/derived_echen4628_fastslam1/Robot1_Groundtruth_reconstructed.dat \
    "$DEST/mrclam/derived_echen4628_fastslam1/"
fi
cp "$ROOT/cuda/tools/device_quick.sh" "$DEST/"
du -sh "$DEST"
