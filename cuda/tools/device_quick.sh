#!/usr/bin/env bash
# cuda/tools/device_quick.sh: one GPU session from binaries staged by cuda/tools/stage_device.sh,
# in priority order with a deadline (LIMIT s after the start; device time is scarce, and a
# machine may come late): parity tests -> (LIMIT >= 560: localisation, GPU against CPU) ->
# speed (ours in every mode, resampling by copies, the 2013 thesis kernels and base/, an older
# build, on the same card) -> update-kernel variants -> compute-sanitizer memcheck + racecheck
# -> one update kernel under ncu -> accuracy on the default world against particle count ->
# kernel times (ncu) -> MRCLAM robot 1 -> the suite at 65,536 particles. With LIMIT < 300 the
# first speed table comes right after test_cuda_filter. Every timeout is cut to what is left
# (tmo). Logs in $OUT (8 files: what comes back); a short table on stdout last.
set -u
R=$(cd "$(dirname "$0")" && pwd)
OUT=${OUT:-/tmp/out}
LIMIT=${LIMIT:-560}
T0=$(date +%s)
W=$R/bin
mkdir -p "$OUT"
S=$OUT/summary.txt; L=$OUT/log.txt; BL=$OUT/bench.txt; AL=$OUT/accuracy.txt
el() { echo $(($(date +%s) - T0)); }
have() { [ $(( LIMIT - $(el) )) -gt "$1" ]; }   # at least $1 s left
note() { echo "$* ($(el) s)" >> "$S"; }
# tmo N: N seconds, or what is left before LIMIT (less 5 s for the summary) if that is less, so a
# session with little device time still gets the parity verdict and the first speed table back.
tmo() { local left=$(( LIMIT - $(el) - 5 )); [ "$left" -lt 1 ] && left=1; [ "$1" -lt "$left" ] && echo "$1" || echo "$left"; }
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv > "$S" 2>&1
export LD_LIBRARY_PATH=$W
# 1. parity
echo "== test_cuda_filter" >> "$L"; timeout $(tmo 150) $W/test_cuda_filter >> "$L" 2>&1; note "test_cuda_filter rc=$?"
if [ "$LIMIT" -lt 300 ]; then
  # Little device time: the first speed table (ours in both kept modes, the 2013 kernels on the
  # same card) before the other parity runs.
  for mode in fastslam1 thesis; do
    have 15 || break
    echo "## ours mode=$mode" >> "$BL"
    timeout $(tmo 40) $W/poleslam-bench --backend cuda --particles 1024,65536,1048576 --mode $mode --stages >> "$BL" 2>&1
    note "bench ours $mode rc=$?"
  done
  have 10 && { timeout $(tmo 40) $W/thesis_slam > "$OUT/thesis_baseline.txt" 2>&1; note "thesis kernels rc=$?"; }
fi
echo "== test_cuda_sim_parity" >> "$L"; timeout $(tmo 150) $W/test_cuda_sim_parity >> "$L" 2>&1; note "test_cuda_sim_parity rc=$?"
# The staged update with 128 particles a block was 3-4 % faster at 65,536 and 1M on an H100 and
# an H200 (docs/performance.md): its parity, so that it can become the default for large sets.
echo "== test_cuda_filter staged128" >> "$L"
POLESLAM_CUDA_UPDATE=staged128 timeout $(tmo 60) $W/test_cuda_filter -tc="fastslam*,ring*,thesis*" >> "$L" 2>&1
note "test_cuda_filter staged128 rc=$?"
# The batch pair table (PairTable, as the CPU) and the whole Particle staged: the former
# defaults, kept for measuring.
echo "== test_cuda_filter stage=means" >> "$L"
POLESLAM_CUDA_STAGE=means timeout $(tmo 60) $W/test_cuda_filter -tc="fastslam*,ring*,65*,a resampling*" >> "$L" 2>&1
note "test_cuda_filter stage=means rc=$?"
echo "== test_cuda_filter pairs=batch stage=full" >> "$L"
POLESLAM_CUDA_PAIRS=batch POLESLAM_CUDA_STAGE=full timeout $(tmo 60) $W/test_cuda_filter -tc="fastslam*,ring*" >> "$L" 2>&1
note "test_cuda_filter pairs=batch stage=full rc=$?"
echo "== test_cuda_localizer" >> "$L"; timeout $(tmo 120) $W/test_cuda_localizer >> "$L" 2>&1; note "test_cuda_localizer rc=$?"
# 1b. localisation weighed on the GPU against the CPU's 16 threads: a global start on the saved
# map of lab_hall_asym (stage_device.sh; the same results by design: the step time and the time
# to converge are the figures)
[ -d "$R/loc" ] && [ "$LIMIT" -ge 560 ] && for run in "cuda 65536" "cpu 65536" "cuda 1048576" "cpu 1048576"; do
  set -- $run
  have 70 || break
  echo "## localise global $1 $2" >> "$AL"
  timeout $(tmo 60) $W/poleslam replay "$R/loc/world.log" --localise-map "$R/loc/world.map" --global --backend $1 --particles $2 --threads 16 --json > /tmp/loc.json 2>&1
  echo "rc=$?" >> "$AL"
  grep -oE '"(pose_rmse_m|pose_rmse_aligned_m|mean_step_us|time_to_converge_s|backend)":[^,}]*' /tmp/loc.json | tr '\n' ' ' >> "$AL"; echo >> "$AL"
done
# 2. speed: ours (word), thesis kernels, main's record layout, same card
for mode in fastslam1 thesis fastslam2; do
  have 60 || break
  [ "$LIMIT" -lt 300 ] && [ $mode != fastslam2 ] && continue
  steps=300; [ $mode = fastslam2 ] && steps=100
  echo "## ours mode=$mode" >> "$BL"
  timeout $(tmo 100) $W/poleslam-bench --backend cuda --particles 1024,65536,1048576 --mode $mode --stages --steps $steps >> "$BL" 2>&1
  note "bench ours $mode rc=$?"
done
# Resampling by in-place copies (the former default) against gather (DeviceBuffers), same build.
for mode in fastslam1 thesis; do
  have 60 || break
  echo "## ours resample=copy mode=$mode" >> "$BL"
  POLESLAM_CUDA_RESAMPLE=copy timeout $(tmo 60) $W/poleslam-bench --backend cuda --particles 1024,65536,1048576 --mode $mode --stages >> "$BL" 2>&1
  note "bench copy $mode rc=$?"
done
[ "$LIMIT" -ge 300 ] && have 40 && { timeout $(tmo 100) $W/thesis_slam > "$OUT/thesis_baseline.txt" 2>&1; note "thesis kernels rc=$?"; }
for mode in fastslam1 thesis; do
  [ -x "$R/base/bin/poleslam-bench" ] || break
  have 60 || break
  echo "## base mode=$mode" >> "$BL"
  LD_LIBRARY_PATH=$R/base/bin timeout $(tmo 100) $R/base/bin/poleslam-bench --backend cuda --particles 1024,65536,1048576 --mode $mode --stages >> "$BL" 2>&1
  note "bench base $mode rc=$?"
done
echo "## cpu" >> "$BL"; timeout $(tmo 30) $W/poleslam-bench --backend cpu --particles 1024 --mode fastslam1 --threads 1 >> "$BL" 2>&1
# 2b. update-kernel variants: the shared-memory carveout (L1 for the pair table's local memory
# against staged blocks per multiprocessor), and the local variant with the most L1
# (300 steps, as the bench above: the ring's first 100 steps carry smaller maps and are faster,
# so a variant timed over 100 steps must not be set against the default's 300)
# The staged record: split (estimator::SplitParticle, the default), means (MeansParticle: the
# covariances left in the store too) and full (the whole Particle), 64 and 128 a block
# ("default": POLESLAM_CUDA_UPDATE unset); the session-12 start (batch table, full record).
for v in "default none lean split fastslam1" "default none lean means fastslam1" "staged128 none lean means fastslam1" "default none batch full fastslam1" "default none lean split fastslam2" "default none lean means fastslam2" "default 50 lean means fastslam1" "default none lean split fastslam1"; do
  set -- $v
  have 60 || break
  echo "## ours update=$1 carveout=$2 pairs=$3 stage=$4 mode=$5" >> "$BL"
  upd=$1; [ "$upd" = default ] && upd=
  POLESLAM_CUDA_UPDATE=$upd POLESLAM_CUDA_CARVEOUT=$2 POLESLAM_CUDA_PAIRS=$3 POLESLAM_CUDA_STAGE=$4 timeout $(tmo 40) $W/poleslam-bench --backend cuda --particles 1024,65536,1048576 --mode $5 --steps 300 >> "$BL" 2>&1
  note "bench update=$1 carveout=$2 pairs=$3 stage=$4 $5 rc=$?"
done
# 3. sanitizers (and racecheck of the 128-a-block staged update, the fastslam modes' default
# from 65,536 particles on, forced onto the small cases)
for tool in memcheck racecheck; do
  have 100 || break
  cases="GPU bad*,thesis*,fastslam2*,a resampling*"; [ $tool = racecheck ] && cases="GPU bad*,thesis*,fastslam2: particles*"
  timeout $(tmo 90) compute-sanitizer --tool $tool --error-exitcode 9 $W/test_cuda_filter -tc="$cases" > "$OUT/sanitizer_$tool.txt" 2>&1
  note "compute-sanitizer $tool rc=$?"; tail -2 "$OUT/sanitizer_$tool.txt" >> "$S"
done
if have 80; then
  POLESLAM_CUDA_UPDATE=staged128 timeout $(tmo 60) compute-sanitizer --tool racecheck --error-exitcode 9 $W/test_cuda_filter -tc="fastslam1: particles*,fastslam2: particles*" > /tmp/rc128.txt 2>&1
  note "compute-sanitizer racecheck staged128 rc=$?"; tail -2 /tmp/rc128.txt >> "$S"
fi
# 4. why the fastslam1 update is slow at 1M: one k_update (a timed step) with memory traffic,
# occupancy and stall reasons (ncu's sections)
for mode in fastslam1 thesis; do
  have 80 || break
  echo "## ncu k_update detail 1048576 $mode" >> /tmp/ncu_update.txt
  timeout $(tmo 70) ncu -k regex:k_update --launch-skip 260 --launch-count 1 --section SpeedOfLight \
    --section MemoryWorkloadAnalysis --section Occupancy --section WarpStateStats --section LaunchStats \
    $W/poleslam-bench --backend cuda --particles 1048576 --steps 40 --mode $mode >> /tmp/ncu_update.txt 2>&1
  note "ncu k_update detail $mode rc=$?"
done
# k_weights costs ~16 us at 1,024 and 65,536 particles alike (the stage times): where its
# latency goes (stall reasons per source line), for the small-particle-count step.
if have 60; then
  echo "## ncu k_weights detail 1024 fastslam1" >> /tmp/ncu_update.txt
  timeout $(tmo 50) ncu -k regex:k_weights --launch-skip 260 --launch-count 1 --section SpeedOfLight \
    --section WarpStateStats --section LaunchStats --section Occupancy --section SchedulerStats \
    --print-details all $W/poleslam-bench --backend cuda --particles 1024 --steps 40 --mode fastslam1 >> /tmp/ncu_update.txt 2>&1
  note "ncu k_weights detail rc=$?"
fi
cat /tmp/ncu_update.txt >> "$OUT/ncu.txt" 2>/dev/null  # (at most 8 files come back)
# 5. accuracy on the default world against particle count
for run in "1024 fastslam1" "65536 fastslam1" "1048576 fastslam1" "1024 thesis" "65536 thesis" "1048576 thesis" "1024 fastslam2" "65536 fastslam2"; do
  set -- $run
  have 50 || break
  echo "## sim $1 $2" >> "$AL"
  timeout $(tmo 90) $W/poleslam sim --backend cuda --particles $1 --mode $2 --json > /tmp/sim.json 2>&1
  echo "rc=$?" >> "$AL"
  grep -oE '"(pose_rmse_m|pose_rmse_aligned_m|heading_rmse_rad|max_error_m|map_rmse_m|map_rmse_aligned_m|landmarks_found|landmarks_spurious|mean_step_us)":[^,]*' /tmp/sim.json | tr '\n' ' ' >> "$AL"; echo >> "$AL"
done
note "sims done"
# 6. kernel times (what each kernel of a resampling step costs: k_counts, k_fill against k_update)
for run in "1048576 fastslam1" "1048576 thesis" "65536 fastslam1"; do
  set -- $run
  have 60 || break
  echo "## ncu $1 $2" >> "$OUT/ncu.txt"
  # The bench's warm-up lap is 252 steps of 4 (fastslam) or 5 (thesis) kernels: skip past it
  # into the 80 timed steps (1,400 skipped all of fastslam1's 332 x 4).
  timeout $(tmo 50) ncu --metrics gpu__time_duration.sum --launch-skip 1100 --launch-count 40 \
    $W/poleslam-bench --backend cuda --particles $1 --steps 80 --mode $2 >> "$OUT/ncu.txt" 2>&1
  note "ncu $1 $2 rc=$?"
done
# 7. MRCLAM Robot 1 (unknown association) with many particles
[ -d "$R/mrclam" ] && for run in "fastslam1 65536 1" "fastslam2 65536 1" "fastslam1 65536 2" "fastslam2 65536 2" "fastslam1 65536 3" "fastslam2 65536 3" "fastslam1 1048576 1"; do
  set -- $run
  have 60 || break
  echo "## mrclam r1 $1 $2 seed $3" >> "$AL"
  timeout $(tmo 60) $W/poleslam replay --format mrclam "$R/mrclam" --robot 1 --estimate-period 0.1 --json --backend cuda --mode $1 --particles $2 --seed $3 > /tmp/mr.json 2>&1
  echo "rc=$?" >> "$AL"
  grep -oE '"(pose_rmse_m|pose_rmse_aligned_m|map_rmse_m|landmarks_found|landmarks_spurious|mean_step_us|heading_rmse_rad)":[^,]*' /tmp/mr.json | tr '\n' ' ' >> "$AL"; echo >> "$AL"
done
# 8. the suite at 65,536 particles, x1 noise
if have 90; then
  echo "## suite cuda 65536 x1" >> "$AL"
  timeout $((LIMIT - $(el) - 15)) $W/poleslam eval --suite "$R/suite/full.yaml" --backend cuda --particles 65536 --noise-scale 1 --threads 12 --no-goals >> "$AL" 2>&1
  note "suite rc=$?"
fi
echo "==== summary"; cat "$S"
echo "==== tests"; grep -E "MESSAGE|ERROR|FAILED|test cases|assertions|SKIPPED|differ|first" "$L" | cut -c1-300 | tail -30
echo "==== bench"; grep -E "^##|^ *[0-9]+ +(fastslam1|fastslam2|thesis)|stage|median" "$BL" | cut -c1-200
echo "==== thesis kernels"; tail -8 "$OUT/thesis_baseline.txt" 2>/dev/null
echo "==== ncu"; grep -E "^##|k_[a-z_]+|gpu__time_duration" "$OUT/ncu.txt" 2>/dev/null | sed 's/poleslam::cuda_backend:://' | cut -c1-140 | tail -60
echo "==== k_update"; grep -E "^## ncu k_update|Duration|DRAM Throughput|Memory Throughput|L1/TEX Hit|L2 Hit|Achieved Occupancy|Theoretical Occupancy|Registers Per|Local Memory|Block Limit|Warp Cycles Per Issued|Compute \(SM\)" /tmp/ncu_update.txt 2>/dev/null | head -48
echo "==== accuracy"; grep -v "^eval" "$AL" | cut -c1-330 | tail -60
