#!/usr/bin/env python3
"""Tim Bailey's FastSLAM worlds through `poleslam replay`: every world of DIR simulated by
bailey_sim.py with sim seeds 1..S, each log replayed with filter seeds 1..F in each mode, and
dead reckoning once per log; a markdown table of median / worst over the runs (docs/eval.md).

Usage: eval_bailey.py --data DIR [--poleslam build/bin/poleslam] [--modes fastslam1,fastslam2]
         [--sim-seeds 3] [--filter-seeds 3] [--particles 1000] [--jobs 2] [--logs DIR]
         [--param NAME=VALUE ...] [--match-radius M] [--sim-arg=--heading-known ...]
DIR holds example_W.mat.txt with example_W.ini (../shared/data/sim_worlds/
bailey_fastslam_sim_worlds/text_bushuhui). Standard library only.
"""
import argparse
import glob
import json
import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))


def replay(job):
    cmd, = job
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    out = {"rc": p.returncode, "wall_s": time.time() - t0, "cmd": " ".join(cmd),
           "warnings": [ln for ln in p.stderr.splitlines() if "warning" in ln]}
    try:
        out["json"] = json.loads(p.stdout.strip().splitlines()[-1])
    except (IndexError, ValueError):
        out["json"] = None
    return out


def fmt(values, digits=2):
    v = [x for x in values if isinstance(x, (int, float))]
    if not v:
        return "n/a"
    return f"{statistics.median(v):.{digits}f} / {max(v):.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--data", required=True)
    ap.add_argument("--poleslam", default="build/bin/poleslam")
    ap.add_argument("--modes", default="fastslam1,fastslam2")
    ap.add_argument("--sim-seeds", type=int, default=3)
    ap.add_argument("--filter-seeds", type=int, default=3)
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--logs", default="/tmp/bailey_logs")
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--match-radius", type=float, default=None,
                    help="replay's --match-radius (scoring only; replay's default 0.3 m)")
    ap.add_argument("--sim-arg", action="append", default=[],
                    help="passed to bailey_sim.py (--ids, --heading-known)")
    a = ap.parse_args()
    sys.path.insert(0, HERE)
    import bailey_sim  # noqa: E402 (next to this file)

    worlds = sorted(os.path.basename(w)[: -len(".mat.txt")]
                    for w in glob.glob(os.path.join(a.data, "*.mat.txt"))
                    if os.path.exists(w[: -len(".mat.txt")] + ".ini"))
    if not worlds:
        sys.exit(f"{a.data}: no X.mat.txt with X.ini")
    os.makedirs(a.logs, exist_ok=True)
    params = [x for p in a.param for x in ("--param", p)]
    if a.match_radius is not None:
        params += ["--match-radius", repr(a.match_radius)]
    jobs, keys = [], []
    for w in worlds:
        for s in range(1, a.sim_seeds + 1):
            log = os.path.join(a.logs, f"{w}_s{s}.log")
            bailey_sim.main(["--world", os.path.join(a.data, w + ".mat.txt"), "--ini",
                             os.path.join(a.data, w + ".ini"), "--seed", str(s), "--out", log]
                           + a.sim_arg)
            jobs.append(([a.poleslam, "replay", log, "--json", "--dead-reckoning"],))
            keys.append((w, "dead reckoning"))
            for m in a.modes.split(","):
                for f in range(1, a.filter_seeds + 1):
                    jobs.append(([a.poleslam, "replay", log, "--json", "--mode", m, "--particles",
                                  str(a.particles), "--seed", str(f)] + params,))
                    keys.append((w, m))
    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        results = list(ex.map(replay, jobs))
    cells = {}
    for k, r in zip(keys, results):
        cells.setdefault(k, []).append(r)
    print(f"Bailey's worlds: sim seeds 1-{a.sim_seeds} x filter seeds 1-{a.filter_seeds}, "
          f"{a.particles} particles; median / worst over the runs"
          + (f"; {' '.join(a.param)}" if a.param else "")
          + (f"; bailey_sim.py {' '.join(a.sim_arg)}" if a.sim_arg else "")
          + (f"; match radius {a.match_radius:g} m" if a.match_radius is not None else ""))
    print()
    print("| world | mode | pose RMSE m | aligned m | heading rad | map RMSE m | found / in view "
          "| spurious | warnings | s per run |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    failed = 0
    for (w, m), rs in cells.items():
        js = [r["json"] for r in rs if r["rc"] in (0, 3) and r["json"] is not None]
        failed += len(rs) - len(js)
        g = lambda key: [j.get(key) for j in js]  # noqa: E731
        in_view = [j["landmarks_true"] - j.get("landmarks_never_in_view", 0) for j in js]
        found = [x for x in g("landmarks_found") if x is not None] or [0]
        warn = sorted({x.split("warning: ", 1)[1].split(":")[0] for r in rs for x in r["warnings"]})
        dr = m == "dead reckoning"
        print(f"| {w} | {m} | {fmt(g('pose_rmse_m'))} | {fmt(g('pose_rmse_aligned_m'))} | "
              f"{fmt(g('heading_rmse_rad'), 3)} | {'-' if dr else fmt(g('map_rmse_m'))} | "
              f"{'-' if dr else f'{statistics.median(found):g} of {in_view[0]}'} | "
              f"{'-' if dr else fmt(g('landmarks_spurious'), 0)} | {'; '.join(warn) or '-'} | "
              f"{statistics.median(r['wall_s'] for r in rs):.1f} |")
    if failed:
        print(f"\n{failed} runs failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
