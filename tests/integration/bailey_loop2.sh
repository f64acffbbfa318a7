#!/bin/sh
# ctest bailey_loop2: one of Tim Bailey's FastSLAM worlds (tests/data/bailey), simulated by
# platform/sim/tools/bailey_sim.py (an independent simulator: a steered vehicle, noisy controls,
# a 10 m range-bearing sensor), replayed with the .ini's noise and our defaults. The filter must
# beat dead reckoning by 4x and stay within 1 m; the map must be scored over the landmarks in
# view. Then the world as the .ini configures it (SWITCH_HEADING_KNOWN = 1: bailey_sim.py
# --heading-known gives the true turn rate): only position drifts, and the filter must reach
# 0.2 m with every landmark found (measured 0.07-0.12 m over 9 sim x filter seeds, docs/eval.md).
# Then with a gyro (bailey_sim.py --gyro 0.01: gyro lines, gyro_turn): within 0.3 m (0.153 m),
# every motion step on the gyro's turn. Exit 77 (skipped) without python3. Usage: bailey_loop2.sh POLESLAM SOURCE_DIR WORK_DIR
set -eu
POLESLAM=$1 SRC=$2 WORK=$3
command -v python3 > /dev/null 2>&1 || { echo "python3 not found: skipped"; exit 77; }
mkdir -p "$WORK"
python3 "$SRC/platform/sim/tools/bailey_sim.py" --world "$SRC/tests/data/bailey/example_loop2.mat.txt" \
  --ini "$SRC/tests/data/bailey/example_loop2.ini" --seed 1 --out "$WORK/loop2.log"
"$POLESLAM" replay "$WORK/loop2.log" --json --mode fastslam1 --particles 1000 --seed 1 \
  | tail -1 > "$WORK/slam.json"
"$POLESLAM" replay "$WORK/loop2.log" --json --dead-reckoning | tail -1 > "$WORK/dr.json"
python3 "$SRC/platform/sim/tools/bailey_sim.py" --world "$SRC/tests/data/bailey/example_loop2.mat.txt" \
  --ini "$SRC/tests/data/bailey/example_loop2.ini" --seed 1 --heading-known --out "$WORK/loop2_hk.log"
"$POLESLAM" replay "$WORK/loop2_hk.log" --json --mode fastslam1 --particles 1000 --seed 1 \
  | tail -1 > "$WORK/slam_hk.json"
python3 "$SRC/platform/sim/tools/bailey_sim.py" --world "$SRC/tests/data/bailey/example_loop2.mat.txt" \
  --ini "$SRC/tests/data/bailey/example_loop2.ini" --seed 1 --gyro 0.01 --out "$WORK/loop2_gyro.log"
"$POLESLAM" replay "$WORK/loop2_gyro.log" --json --mode fastslam1 --particles 1000 --seed 1 \
  | tail -1 > "$WORK/slam_gyro.json"
python3 - "$WORK/slam.json" "$WORK/dr.json" "$WORK/slam_hk.json" "$WORK/slam_gyro.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); d = json.load(open(sys.argv[2]))
print("slam pose %.3f m (aligned %.3f), map %.3f m, found %s of %s in view; dead reckoning %.3f m"
      % (s["pose_rmse_m"], s["pose_rmse_aligned_m"], s["map_rmse_m"], s["landmarks_found"],
         s["landmarks_true"] - s["landmarks_never_in_view"], d["pose_rmse_m"]))
bad = []
if not s["pose_scored"] or not s["map_scored"]: bad.append("not scored")
if s["pose_rmse_m"] > 1.0: bad.append("pose RMSE above 1 m")
if s["pose_rmse_m"] * 4 > d["pose_rmse_m"]: bad.append("not 4x better than dead reckoning")
if s["landmarks_true"] != 25: bad.append("landmarks_true != 25")
if s["rejected_inputs"] != 0 or s["dropped_observations"] != 0: bad.append("inputs rejected")
h = json.load(open(sys.argv[3]))
print("heading known: slam pose %.3f m, map %.3f m, found %s, spurious %s"
      % (h["pose_rmse_m"], h["map_rmse_m"], h["landmarks_found"], h["landmarks_spurious"]))
if not h["pose_scored"] or h["pose_rmse_m"] > 0.2: bad.append("heading known: pose RMSE above 0.2 m")
if h["landmarks_found"] != 25: bad.append("heading known: not every landmark found")
g = json.load(open(sys.argv[4])); gr = g["counters"]["runner"]
print("gyro 0.01 rad/s: slam pose %.3f m, %s gyro inputs, %s steps on the odometry's turn"
      % (g["pose_rmse_m"], gr["gyro_inputs"], gr["gyro_fallback_steps"]))
if not g["pose_scored"] or g["pose_rmse_m"] > 0.3: bad.append("gyro: pose RMSE above 0.3 m")
if gr["gyro_inputs"] == 0 or gr["gyro_fallback_steps"] != 0: bad.append("gyro: not used throughout")
if bad: sys.exit("FAIL: " + "; ".join(bad))
PY
