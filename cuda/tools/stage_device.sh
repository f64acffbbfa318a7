#!/usr/bin/env bash
# cuda/tools/stage_device.sh DEST [BUILD]: copies what cuda/tools/device_quick.sh runs into DEST
# (stripped binaries from BUILD (default: build), the CUDA runtime and the other shared libraries
# they need, the thesis kernels built with nvcc for sm_90, the script itself), so that a GPU
# session spends no device time compiling. The GPU machine has no package registry.
set -eu
DEST=$1
BUILD=${2:-build}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
THESIS=${THESIS_SRC:-/work/shared/anchors/thesis_baseline/thesis_slam.cu}
mkdir -p "$DEST/bin"
for f in tests/test_cuda_filter tests/test_cuda_sim_parity bin/poleslam-bench bin/poleslam; do
  if [ -x "$BUILD/$f" ]; then strip -o "$DEST/bin/$(basename "$f")" "$BUILD/$f"; fi
done
for lib in libcudart.so.13 libyaml-cpp.so.0.7 libmodbus.so.5; do
  p=$(ldd "$DEST"/bin/* 2>/dev/null | awk -v l="$lib" '$1 == l {print $3; exit}')
  if [ -n "$p" ]; then cp -L "$p" "$DEST/bin/$lib"; fi
done
if [ ! -x "$DEST/bin/thesis_slam" ] || [ "$THESIS" -nt "$DEST/bin/thesis_slam" ]; then
  nvcc -O3 -std=c++17 -arch=sm_90 "$THESIS" -o "$DEST/bin/thesis_slam"
fi
cp "$ROOT/cuda/tools/device_quick.sh" "$DEST/"
du -sh "$DEST"
