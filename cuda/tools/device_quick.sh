#!/usr/bin/env bash
# cuda/tools/device_quick.sh: one GPU-machine session with binaries built elsewhere (device time is
# scarce: nothing is compiled there). Run from a folder holding (cuda/tools/stage_device.sh makes
# it):
#   bin/     test_cuda_filter, test_cuda_sim_parity (optional), poleslam-bench, poleslam (optional),
#            thesis_slam (the 2013 kernels, nvcc -O3 -arch=sm_90), libcudart.so.13, other .so files
# Order: parity tests -> compute-sanitizer memcheck + racecheck -> bench (both modes, 1k..1M, with
# per-stage times) and the thesis kernels on the same card -> kernel times (ncu) -> accuracy runs
# (sim --backend cuda, if poleslam is there) -> a short table last. Logs go to $OUT (at most 8
# files come back). Environment: QUICK_PARTICLES (bench list), QUICK_SKIP (words: sanitize ncu
# accuracy).
set -u
OUT=${OUT:-/tmp/poleslam-out}
mkdir -p "$OUT"
B=$PWD/bin
export LD_LIBRARY_PATH="$B${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
S="$OUT/summary.txt"
L="$OUT/log.txt"
P=${QUICK_PARTICLES:-1024,65536,1048576}
SKIP=${QUICK_SKIP:-}
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.sm,clocks.max.sm --format=csv >"$S" 2>&1
step() { echo "== $*" >>"$L"; }
t0=$(date +%s)

step test_cuda_filter
timeout 240 "$B/test_cuda_filter" >>"$L" 2>&1
echo "test_cuda_filter rc=$? ($(($(date +%s) - t0)) s)" >>"$S"
if [ -x "$B/test_cuda_sim_parity" ]; then
  step test_cuda_sim_parity
  timeout 240 "$B/test_cuda_sim_parity" >>"$L" 2>&1
  echo "test_cuda_sim_parity rc=$? ($(($(date +%s) - t0)) s)" >>"$S"
fi

case " $SKIP " in *" sanitize "*) ;; *)
  for tool in memcheck racecheck; do
    step "compute-sanitizer $tool"
    cases="GPU bad*,thesis*,fastslam2: a long*"
    [ "$tool" = racecheck ] && cases="GPU bad*,thesis*"
    timeout 120 compute-sanitizer --tool "$tool" --error-exitcode 9 "$B/test_cuda_filter" \
      -tc="$cases" >"$OUT/sanitizer_$tool.txt" 2>&1
    echo "compute-sanitizer $tool rc=$? ($(($(date +%s) - t0)) s)" >>"$S"
    tail -3 "$OUT/sanitizer_$tool.txt" >>"$S"
  done ;;
esac

BL="$OUT/bench.txt"
: >"$BL"
for mode in fastslam1 thesis fastslam2; do
  echo "## cuda mode=$mode" >>"$BL"
  steps=300
  [ "$mode" = fastslam2 ] && steps=100  # its update is several times the others'
  timeout 200 "$B/poleslam-bench" --backend cuda --particles "$P" --mode "$mode" --stages \
    --steps $steps >>"$BL" 2>&1
  echo "bench cuda $mode rc=$? ($(($(date +%s) - t0)) s)" >>"$S"
done
# The update kernel's variants (POLESLAM_CUDA_UPDATE) at the large counts.
for variant in ${QUICK_VARIANTS:-local local128 local64 local32}; do
  for mode in fastslam1 thesis; do
    echo "## cuda update=$variant mode=$mode" >>"$BL"
    POLESLAM_CUDA_UPDATE=$variant timeout 200 "$B/poleslam-bench" --backend cuda --steps 150 \
      --particles "${QUICK_VARIANT_PARTICLES:-1024,65536,1048576}" --mode "$mode" >>"$BL" 2>&1
    echo "bench cuda $variant $mode rc=$? ($(($(date +%s) - t0)) s)" >>"$S"
  done
done
echo "## cpu mode=fastslam1" >>"$BL"
timeout 60 "$B/poleslam-bench" --backend cpu --particles 1024 --mode fastslam1 >>"$BL" 2>&1
step thesis_baseline
timeout 150 "$B/thesis_slam" >"$OUT/thesis_baseline.txt" 2>&1
echo "thesis baseline rc=$? ($(($(date +%s) - t0)) s)" >>"$S"

case " $SKIP " in *" ncu "*) ;; *)
  # Kernel durations at 65,536 and 1,048,576 particles after the warm-up lap (252 steps).
  # QUICK_KERNELS: kernels per step "fastslam1 thesis" (skip the warm-up lap's, time 6 steps).
  set -- ${QUICK_KERNELS:-4 5}
  # QUICK_NCU: particles:mode[:update variant] entries.
  for run in ${QUICK_NCU:-1024:fastslam1 65536:fastslam1 1048576:fastslam1 1048576:thesis}; do
    IFS=: read -r m mode variant <<<"$run"
    k=$1
    [ "$mode" = thesis ] && k=$2
    echo "## ncu $m $mode ${variant:-staged}" >>"$OUT/ncu.txt"
    POLESLAM_CUDA_UPDATE=${variant:-staged} timeout 120 ncu --metrics gpu__time_duration.sum \
      --launch-skip $((253 * k)) --launch-count $((6 * k)) "$B/poleslam-bench" --backend cuda \
      --particles "$m" --steps 20 --mode "$mode" >>"$OUT/ncu.txt" 2>&1
    echo "ncu $m $mode ${variant:-staged} rc=$? ($(($(date +%s) - t0)) s)" >>"$S"
  done ;;
esac

case " $SKIP " in *" accuracy "*) ;; *)
  if [ -x "$B/poleslam" ]; then
    AL="$OUT/accuracy.txt"
    : >"$AL"
    for m in 1024 65536 1048576; do
      for mode in fastslam1 thesis; do
        echo "## sim cuda $m $mode" >>"$AL"
        timeout 200 "$B/poleslam" sim --backend cuda --particles "$m" --mode "$mode" --json \
          >>"$AL" 2>&1
        echo "sim cuda $m $mode rc=$? ($(($(date +%s) - t0)) s)" >>"$S"
      done
    done
    for m in 1024 65536; do
      echo "## sim cuda $m fastslam2" >>"$AL"
      timeout 200 "$B/poleslam" sim --backend cuda --particles "$m" --mode fastslam2 --json \
        >>"$AL" 2>&1
      echo "sim cuda $m fastslam2 rc=$? ($(($(date +%s) - t0)) s)" >>"$S"
    done
  fi ;;
esac

echo "==== summary"
cat "$S"
echo "==== CUDA test messages"
grep -E "MESSAGE|steps,|estimate|ERROR|FAILED|test cases|assertions|SKIPPED|Status" "$L" |
  grep -v "^\[doctest\] run with" | cut -c1-400 | tail -40
echo "==== bench tables"
grep -E "^##|^[0-9]+ +(fastslam1|thesis)|^ +stage|bench:" "$BL"
echo "==== thesis baseline"
tail -8 "$OUT/thesis_baseline.txt"
if [ -f "$OUT/ncu.txt" ]; then
  echo "==== ncu: mean and max us per kernel"
  awk 'function flush() { for (k in n) printf "  %-12s n %3d mean %9.2f max %9.2f\n", k, n[k],
         s[k] / n[k], mx[k]; delete n; delete s; delete mx }
       /^## ncu/ { flush(); print; next }
       /(::| )k_[a-z_]+[<(]/ { match($0, /(::| )k_[a-z_]+[<(]/)
         k = substr($0, RSTART, RLENGTH - 1); sub(/^(::| )/, "", k) }
       /gpu__time_duration.sum/ { u = $(NF-1); v = $NF; gsub(",", "", v); v = v + 0
         if (u ~ /^ms/) v *= 1000; else if (u ~ /^ns/) v /= 1000
         n[k]++; s[k] += v; if (v > mx[k]) mx[k] = v }
       END { flush() }' "$OUT/ncu.txt"
fi
[ -f "$OUT/accuracy.txt" ] && grep -E "^##|rmse|error" "$OUT/accuracy.txt" | cut -c1-300
