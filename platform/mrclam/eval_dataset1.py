#!/usr/bin/env python3
"""UTIAS MRCLAM Dataset 1 evaluation (issue 10): the tables of docs/mrclam.md.

Runs `poleslam replay --format mrclam` with unknown association (the default) for every mode x
particle count x seed on Robot 1, and dead reckoning of the same commanded twist; then the maps of
Robots 2-5 (which have no pose truth here; their start pose is fitted to their first sightings).
Every number comes from one command, printed with the tables, so anyone can rerun it.

Usage (from the repository root, after building):
    platform/mrclam/eval_dataset1.py [--data DIR] [--modes thesis,fastslam1] \
        [--particles 100,1000,10000] [--seeds 1-5] [--robots 2-5] [--jobs 1] \
        [--json-out runs.json] [--plot-dir DIR] [-- EXTRA REPLAY ARGS]

Standard library only. Exit status 0 when every run succeeded (the target need not be met).
"""
import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

TARGET_POSE_M = 0.15
TARGET_MAP_M = 0.15
TARGET_VS_DEAD_RECKONING = 5.0


def parse_range(text):
    """'1-5' or '1,3,7' -> [ints]."""
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def replay(args, robot, extra):
    """Runs one replay; returns (command, json dict, wall seconds, cpu seconds)."""
    cmd = [args.poleslam, "replay", "--format", "mrclam", args.data, "--robot", str(robot),
           "--estimate-period", str(args.estimate_period), "--json"] + extra + args.extra
    start = time.monotonic()
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, text=True)
        # wait4: this replay's own CPU time, also when several run at once (--jobs 2).
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.monotonic() - start
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
    cpu = usage.ru_utime + usage.ru_stime
    # 3: the run completed but no pose was scored (a robot without pose truth): maps still are.
    if proc.returncode not in (0, 3):
        raise RuntimeError("failed (%d): %s\n%s" % (proc.returncode, shlex.join(cmd),
                                                   stderr.strip()))
    result = json.loads(stdout.strip().splitlines()[-1])
    return shlex.join(cmd), result, wall, cpu


def fmt(values, digits=3):
    """'median (worst)' where worst is the largest value."""
    vals = [v for v in values if v is not None]
    if not vals:
        return "n/a"
    return "%.*f (%.*f)" % (digits, statistics.median(vals), digits, max(vals))


def fmt_int(values):
    return "%g [%d-%d]" % (statistics.median(values), min(values), max(values))


def times(runs):
    """'wall / cpu' medians of some runs, in seconds."""
    wall = statistics.median([r["wall_s"] for r in runs])
    cpus = [r["cpu_s"] for r in runs if r.get("cpu_s") is not None]
    return "%.1f / %s" % (wall, "%.1f" % statistics.median(cpus) if cpus else "-")


def meets_target(run, dead_reckoning_rmse):
    pose, m = run["pose_rmse_m"], run["map_rmse_m"]
    return (pose is not None and m is not None and pose <= TARGET_POSE_M and m <= TARGET_MAP_M and
            pose * TARGET_VS_DEAD_RECKONING <= dead_reckoning_rmse)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--poleslam", default="build/bin/poleslam")
    p.add_argument("--data", default="../shared/data/utias_mrclam/MRCLAM_Dataset1")
    p.add_argument("--modes", default="thesis,fastslam1,fastslam2")
    p.add_argument("--particles", default="100,1000,10000")
    p.add_argument("--seeds", default="1-5")
    p.add_argument("--robots", default="2-5", help="robots whose maps are scored ('' for none)")
    p.add_argument("--robot-particles", type=int, default=1000)
    p.add_argument("--robot-modes", default="", help="modes for robots 2-5 (default: --modes)")
    p.add_argument("--estimate-period", type=float, default=0.1,
                   help="seconds between scored poses without scans (replay --estimate-period)")
    p.add_argument("--jobs", type=int, default=1, help="replays run at once")
    p.add_argument("--json-out", help="write every run's JSON and command to this file")
    p.add_argument("--from-json", help="print the tables of a --json-out file, run nothing")
    p.add_argument("--plot-dir", help="SVG of the best and worst seed per mode (largest count)")
    p.add_argument("extra", nargs="*", help="further replay arguments (after --)")
    args = p.parse_args()
    modes = [m for m in args.modes.split(",") if m]
    counts = parse_range(args.particles)
    seeds = parse_range(args.seeds)
    robots = parse_range(args.robots)
    robot_modes = [m for m in (args.robot_modes or args.modes).split(",") if m]
    if not args.from_json and not os.path.isdir(args.data):
        sys.exit("no data set at %s (--data)" % args.data)

    jobs = [("dead-reckoning", 0, 0, 1, ["--dead-reckoning"])]
    for mode in modes:
        for n in counts:
            for s in seeds:
                jobs.append((mode, n, s, 1, ["--mode", mode, "--particles", str(n),
                                             "--seed", str(s)]))
    for r in robots:
        for mode in robot_modes:
            for s in seeds:
                jobs.append((mode, args.robot_particles, s, r,
                             ["--mode", mode, "--particles", str(args.robot_particles),
                              "--seed", str(s)]))
    # The cheap cells first, the largest particle count last (a shared machine sees results early).
    jobs = jobs[:1] + sorted(jobs[1:], key=lambda j: j[1])
    runs = []

    def work(job):
        mode, n, s, robot, extra = job
        cmd, res, wall, cpu = replay(args, robot, extra)
        print("%-60s %7.1f s wall %7.1f s cpu" %
              ("robot %d %s %d particles seed %d" % (robot, mode, n, s), wall, cpu),
              file=sys.stderr, flush=True)
        return {"robot": robot, "mode": mode, "particles": n, "seed": s, "command": cmd,
                "wall_s": wall, "cpu_s": cpu, "result": res}

    if args.from_json:
        with open(args.from_json) as f:
            runs = json.load(f)
    else:
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            runs = list(pool.map(work, jobs))
    if args.json_out:
        with open(args.json_out, "w") as f:
            json.dump(runs, f, indent=1)

    dr = runs[0]["result"]
    dr_rmse = dr["pose_rmse_m"]
    print("## Dataset 1, Robot 1, unknown association (%d seeds: %s)\n" %
          (len(seeds), ",".join(map(str, seeds))))
    print("median (worst) over seeds; found/spurious: median [range]; time: median wall and CPU s "
          "of one replay. Target: pose and map RMSE <= %.2f m and %.0fx better than dead reckoning on "
          "every seed.\n" % (TARGET_POSE_M, TARGET_VS_DEAD_RECKONING))
    print("| mode | particles | pose RMSE m | aligned m | heading rad | map RMSE m | found of 15 "
          "| spurious | time s (wall / CPU) | target met |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("| dead reckoning | - | %.3f | %.3f | %.3f | - | - | - | %s | - |" %
          (dr["pose_rmse_m"], dr["pose_rmse_aligned_m"], dr["heading_rmse_rad"],
           times([runs[0]])))
    for mode in modes:
        for n in counts:
            rs = [r for r in runs if r["robot"] == 1 and r["mode"] == mode and r["particles"] == n]
            res = [r["result"] for r in rs]
            met = sum(1 for x in res if meets_target(x, dr_rmse))
            print("| %s | %d | %s | %s | %s | %s | %s | %s | %s | %d of %d |" % (
                mode, n, fmt([x["pose_rmse_m"] for x in res]),
                fmt([x["pose_rmse_aligned_m"] for x in res]),
                fmt([x["heading_rmse_rad"] for x in res]), fmt([x["map_rmse_m"] for x in res]),
                fmt_int([x["landmarks_found"] for x in res]),
                fmt_int([x["landmarks_spurious"] for x in res]), times(rs), met, len(res)))
    if robots:
        print("\n## Dataset 1, Robots %s: maps only (%d particles, %d seeds)\n" %
              (",".join(map(str, robots)), args.robot_particles, len(seeds)))
        print("The start pose (the map's frame) is fitted to the first sightings; 'registered': "
              "the map after the rigid transform that puts it on the truth (its shape alone).\n")
        print("| robot | mode | start pose fit (x, y, theta; detections) | map RMSE m | found of 15 | "
              "spurious | registered: map RMSE m | found | time s (wall / CPU) |")
        print("|---|---|---|---|---|---|---|---|---|")
        for robot, mode in [(r, m) for r in robots for m in robot_modes]:
            rs = [r for r in runs if r["robot"] == robot and r["mode"] == mode]
            res = [r["result"] for r in rs]
            fit = res[0]["mrclam"].get("start_pose_fit", {})
            reg = [x.get("map_registered", {}) for x in res]
            print("| %d | %s | %.2f, %.2f, %.3f; %d | %s | %s | %s | %s | %s | %s |" % (
                robot, mode, fit.get("x_m", float("nan")), fit.get("y_m", float("nan")),
                fit.get("theta_rad", float("nan")), fit.get("detections", 0),
                fmt([x["map_rmse_m"] for x in res]), fmt_int([x["landmarks_found"] for x in res]),
                fmt_int([x["landmarks_spurious"] for x in res]),
                fmt([g.get("map_rmse_m") for g in reg]),
                fmt_int([g.get("landmarks_found", 0) for g in reg]), times(rs)))
    print("\nCommands (one per cell; vary --mode, --particles, --seed, --robot):")
    print("    " + runs[0]["command"])
    print("    " + runs[1]["command"])
    if robots:
        print("    " + [r for r in runs if r["robot"] != 1][0]["command"])

    if args.plot_dir and not args.from_json:
        os.makedirs(args.plot_dir, exist_ok=True)
        n = max(counts)
        for mode in modes:
            rs = [r for r in runs if r["robot"] == 1 and r["mode"] == mode and r["particles"] == n]
            rs.sort(key=lambda r: r["result"]["pose_rmse_m"])
            for tag, r in (("best", rs[0]), ("worst", rs[-1])):
                path = os.path.join(args.plot_dir, "robot1_%s_%d_%s_seed%d.svg" %
                                    (mode, n, tag, r["seed"]))
                replay(args, 1, ["--mode", mode, "--particles", str(n), "--seed", str(r["seed"]),
                                 "--plot", path])
                print("plot: %s (pose RMSE %.3f m)" % (path, r["result"]["pose_rmse_m"]))


if __name__ == "__main__":
    try:
        main()
    except RuntimeError as e:
        sys.exit(str(e))
