#!/usr/bin/env python3
"""Tim Bailey's FastSLAM simulation (steered vehicle, waypoint controller, range-bearing sensor)
written out as a PoleSLAM text log (docs/log_format.md) for `poleslam replay`.

Written from the published model description of the classic FastSLAM simulator (no code copied):

  Vehicle: front reference point (x, y, phi) and steering angle G, wheelbase WB, speed V.
  Controller, every DT_CONTROLS = dt:
    if |(wx, wy) - (x, y)| < AT_WAYPOINT: go to the next waypoint (after the last one: count a
      loop, wrap to the first; stop after NUMBER_LOOPS loops);
    dG = wrap(atan2(wy - y, wx - x) - phi - G), limited to +-RATEG*dt;  G += dG;  |G| <= MAXG.
  Motion:  x += V dt cos(G + phi);  y += V dt sin(G + phi);  phi = wrap(phi + V dt sin(G) / WB).
  Start (0, 0, 0), G = 0 (the loop worlds' first waypoint is the origin; webmap's is not).
  Observations every DT_OBSERVE (an integer number of control steps, rounded): every landmark
    within MAX_RANGE of the front point with a positive projection onto the heading (a 180 deg
    field of view), range + N(0, sigmaR^2), bearing (from phi) + N(0, sigmaB^2).

What the log holds
  truth    the REAR axle (the robot centre of a unicycle): rear = front - WB (cos phi, sin phi),
           heading phi, at every control step. In these coordinates the exact body twist is
           v = V cos G, omega = V sin G / WB (the rear axle has no lateral velocity), and the
           sensor (at the front point, looking along phi) sits mount_x_m = WB ahead of it.
  twist    the controls the filter sees: Vn = V + N(0, sigmaV^2), Gn = G + N(0, sigmaG^2), drawn
           independently for every control step (the simulator's noisy controls), written as
           twist,t,Vn cos(Gn),Vn sin(Gn)/WB. A twist at t_k holds until t_{k+1}. After the last
           step a twist 0,0 ends the run (the vehicle stops), so the last real input is applied.
  obs/scan one scan per observation instant, all its observations on one stamp; `scan,t,0` when
           nothing is visible. No landmark ids are written (unknown association, as the original
           SWITCH_ASSOCIATION_KNOWN = 0); --ids writes them, and the filter then associates by
           id (a diagnostic that takes data association out of the test).
  landmark every landmark of the world (ids 0..N-1 in file order).
  param    settings a user would take from the .ini (docs/config.md):
             mount_x_m = WB, max_range_m = MAX_RANGE, fov_rad = pi          (geometry; always)
             sigma_range_m = sigmaR, sigma_bearing_rad = sigmaB               (sensor noise)
             twist_* (below)                                                   (motion noise)
           --no-params leaves out everything but the geometry, to see the filter's defaults.
  gyro     with --gyro SD: one per control step, the true turn rate V sin G / WB + bias + N(0, SD^2)
           (a yaw-rate sensor; its own random stream), with param gyro_turn = true and the
           filter's turn noise twist_w_abs_radps = SD (the twist's omega is then not used).
  meta     world, source, sim seed, the .ini values used, and sim statistics.

Twist noise: derivation (no tuning on results)
  The filter (estimator/motion_model.hpp perturb_twist) draws, once per twist input and held over
  that input's dt (platform/runtime: the twist is held from its record to the next motion record
  or scan), v' = v + n_v sv, w' = w + n_w sw with independent unit normals and
    sv = twist_v_rel |v| + twist_v_abs_mps,
    sw = twist_w_rel |w| + twist_w_per_v_rad_per_m |v| + twist_w_abs_radps.
  The simulator draws one (dV, dG) per control step and the log has one twist per control step
  (scans fall on control steps, so no input is split), so the per-input sds must equal the
  per-step sds of v = V cos G and w = V sin G / WB. To first order in (dV, dG):
    dv = cos G dV - V sin G dG
    dw = (sin G / WB) dV + (V cos G / WB) dG = (|w| / V) dV + (|v| / WB) dG   (in magnitude)
  so  sd(v) = sqrt(sigmaV^2 cos^2 G + V^2 sigmaG^2 sin^2 G)
      sd(w) = sqrt((sigmaV/V)^2 w^2 + (sigmaG/WB)^2 v^2).
  Mapping onto the filter's linear form:
    twist_v_abs_mps = sigmaV, twist_v_rel = 0: exact at G = 0 (straight driving, most of the time);
      at |G| = 30 deg the true sd is 0.272 vs 0.3 m/s (webmap); the model cannot vary sv with G.
    twist_w_rel = sigmaV / V and twist_w_per_v_rad_per_m = sigmaG / WB: each term exact alone;
      the filter adds the two sds instead of adding them in quadrature, so sw is exact when one
      term dominates and at most sqrt(2) too large when both are equal (tight turns); at G = 0
      it is exact (sigmaG V / WB).
    twist_w_abs_radps = 0 (the simulator has no floor).
  Not expressible: the correlation of dv and dw (both depend on dV and dG); the filter draws them
  independently. odometry_calibration (default true: learn scale errors) is not in the .ini and is
  left at its default; the simulated controls have no scale error.

Usage:
  bailey_sim.py --world X.mat.txt --ini X.ini --seed S --out FILE.log [--no-params]
                [--truth-every N] [--ids] [--heading-known | --gyro SD [--gyro-bias B]] [--wait-s S]
Pure Python 3 standard library; the same arguments give the same file (random.Random(S)).
"""
import argparse
import math
import os
import random
import sys


def wrap(a):
    """Angle to (-pi, pi]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def read_ini(path):
    """KEY = VALUE lines; '#' starts a comment. Values as floats where they parse."""
    out = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if not line or "=" not in line:
                continue
            k, v = line.split("=", 1)
            k, v = k.strip(), v.strip()
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    return out


def read_world(path):
    """Sections 'lm 2 N' and 'wp 2 M', each followed by N (M) lines 'x y'."""
    sections = {}
    with open(path) as f:
        lines = [ln.split("#", 1)[0].strip() for ln in f]
    lines = [ln for ln in lines if ln]
    i = 0
    while i < len(lines):
        head = lines[i].split()
        if len(head) != 3 or head[1] != "2":
            raise SystemExit(f"{path}: expected a section header 'NAME 2 COUNT', got {lines[i]!r}")
        name, n = head[0], int(head[2])
        pts = []
        for j in range(n):
            xy = lines[i + 1 + j].split()
            if len(xy) != 2:
                raise SystemExit(f"{path}: section {name}: expected 'x y', got {lines[i + 1 + j]!r}")
            pts.append((float(xy[0]), float(xy[1])))
        sections[name] = pts
        i += 1 + n
    if "lm" not in sections or "wp" not in sections:
        raise SystemExit(f"{path}: needs sections lm and wp, found {sorted(sections)}")
    return sections["lm"], sections["wp"]


REQUIRED = ["V", "MAXG", "RATEG", "WHEELBASE", "DT_CONTROLS", "sigmaV", "sigmaG", "MAX_RANGE",
            "DT_OBSERVE", "sigmaR", "sigmaB", "AT_WAYPOINT", "NUMBER_LOOPS"]


def fmt_t(us):
    return f"{us // 1000000}.{us % 1000000:06d}"


def g9(x):
    return f"{x:.9g}"


def g12(x):
    return f"{x:.12g}"


def simulate(landmarks, waypoints, p, seed, truth_every=1, ids=False, heading_known=False,
             gyro_sd=None, gyro_bias=0.0, wait_s=0.0, max_steps=2_000_000):
    """Runs the simulation; returns (records, stats). Records are strings in time order."""
    rng = random.Random(seed)
    # The gyro draws from its own stream, so a run with a gyro sees the same controls and
    # observations as the run without.
    gyro_rng = random.Random(f"gyro-{seed}")
    V, WB = p["V"], p["WHEELBASE"]
    maxg, rateg = p["MAXG"], p["RATEG"]
    dt = p["DT_CONTROLS"]
    dt_us = int(round(dt * 1e6))
    obs_every = max(1, int(round(p["DT_OBSERVE"] / dt)))
    rmax = p["MAX_RANGE"]
    at_wp = p["AT_WAYPOINT"]
    loops = int(p["NUMBER_LOOPS"])
    sV, sG, sR, sB = p["sigmaV"], p["sigmaG"], p["sigmaR"], p["sigmaB"]

    x = y = phi = G = 0.0
    iwp = 0
    loops_done = 0
    recs = []
    st = {"steps": 0, "scans": 0, "empty_scans": 0, "observations": 0, "max_per_scan": 0,
          "scans_over_32": 0, "obs_over_32": 0, "max_abs_G": 0.0, "steps_v_negative": 0,
          "dropped_nonpositive_range": 0, "distance_m": 0.0}
    seen_ids = set()

    def truth(us):
        rx, ry = x - WB * math.cos(phi), y - WB * math.sin(phi)
        recs.append(f"truth,{fmt_t(us)},{g12(rx)},{g12(ry)},{g12(phi)}")

    truth(0)
    k = 0
    wait_steps = int(round(wait_s / dt))

    def observe(us):
        c, s = math.cos(phi), math.sin(phi)
        seen = []
        for i, (lx, ly) in enumerate(landmarks):
            dx, dy = lx - x, ly - y
            if dx * dx + dy * dy < rmax * rmax and dx * c + dy * s > 0.0:
                seen_ids.add(i)
                r = math.hypot(dx, dy) + rng.gauss(0.0, sR)
                b = wrap(math.atan2(dy, dx) - phi + rng.gauss(0.0, sB))
                if r <= 0.0:
                    st["dropped_nonpositive_range"] += 1
                    continue
                seen.append((r, b, i))
        st["scans"] += 1
        n = len(seen)
        st["observations"] += n
        st["max_per_scan"] = max(st["max_per_scan"], n)
        if n > 32:
            st["scans_over_32"] += 1
            st["obs_over_32"] += n - 32
        if n == 0:
            st["empty_scans"] += 1
            recs.append(f"scan,{fmt_t(us)},0")
        for r, b, i in seen:
            tail = f",{i}" if ids else ""
            recs.append(f"obs,{fmt_t(us)},{g9(r)},{g9(b)}{tail}")

    # --wait-s: the vehicle stands at the start (zero controls, no control noise); the gyro reads
    # its bias and noise, the sensor sees what is in view.
    for _ in range(wait_steps):
        recs.append(f"twist,{fmt_t(k * dt_us)},0,0")
        if gyro_sd is not None:
            recs.append(f"gyro,{fmt_t(k * dt_us)},{g9(gyro_bias + gyro_rng.gauss(0.0, gyro_sd))}")
        k += 1
        if k % truth_every == 0:
            truth(k * dt_us)
        if k % obs_every == 0:
            observe(k * dt_us)
    k0 = k
    while True:
        # Controller at step k.
        wx, wy = waypoints[iwp]
        if math.hypot(wx - x, wy - y) < at_wp:
            iwp += 1
            if iwp >= len(waypoints):
                loops_done += 1
                if loops_done >= loops:
                    break
                iwp = 0
            wx, wy = waypoints[iwp]
        dG = wrap(math.atan2(wy - y, wx - x) - phi - G)
        lim = rateg * dt
        dG = max(-lim, min(lim, dG))
        G = max(-maxg, min(maxg, G + dG))
        st["max_abs_G"] = max(st["max_abs_G"], abs(G))
        if math.cos(G) < 0.0:
            st["steps_v_negative"] += 1
        # Noisy controls: what the filter sees from t_k to t_{k+1}.
        Vn = V + rng.gauss(0.0, sV)
        Gn = G + rng.gauss(0.0, sG)
        # heading_known: the turn rate is the true one (the heading is known up to integration).
        w = V * math.sin(G) / WB if heading_known else Vn * math.sin(Gn) / WB
        recs.append(f"twist,{fmt_t(k * dt_us)},{g9(Vn * math.cos(Gn))},{g9(w)}")
        if gyro_sd is not None:
            # The true turn rate over this step, + bias + white noise: a yaw-rate sensor.
            rate = V * math.sin(G) / WB + gyro_bias + gyro_rng.gauss(0.0, gyro_sd)
            recs.append(f"gyro,{fmt_t(k * dt_us)},{g9(rate)}")
        # True motion.
        x += V * dt * math.cos(G + phi)
        y += V * dt * math.sin(G + phi)
        phi = wrap(phi + V * dt * math.sin(G) / WB)
        st["distance_m"] += V * dt
        k += 1
        us = k * dt_us
        if k % truth_every == 0:
            truth(us)
        if k % obs_every == 0:
            observe(us)
        if k - k0 >= max_steps:
            raise SystemExit(f"no end after {max_steps} control steps (waypoint {iwp}, "
                             f"loop {loops_done}): the vehicle does not reach its waypoints")
    # The vehicle stops: a zero twist closes the last input's interval.
    recs.append(f"twist,{fmt_t(k * dt_us)},0,0")
    if k % truth_every != 0:
        truth(k * dt_us)
    st["steps"] = k
    st["landmarks_seen"] = len(seen_ids)
    st["landmarks_never_seen"] = " ".join(str(i) for i in range(len(landmarks)) if i not in seen_ids) or "none"
    st["duration_s"] = k * dt
    return recs, st


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--world", required=True, help="X.mat.txt (sections lm, wp)")
    ap.add_argument("--ini", required=True, help="X.ini (V, MAXG, ... NUMBER_LOOPS)")
    ap.add_argument("--seed", type=int, required=True, help="simulation seed (random.Random)")
    ap.add_argument("--out", required=True, help="log file to write")
    ap.add_argument("--no-params", action="store_true",
                    help="write only the geometry params (mount_x_m, max_range_m, fov_rad)")
    ap.add_argument("--truth-every", type=int, default=1, help="truth every N control steps")
    ap.add_argument("--ids", action="store_true",
                    help="write each observation's landmark id (known association; diagnostic)")
    ap.add_argument("--heading-known", action="store_true",
                    help="the twist's turn rate is the true one and the filter's turn noise is "
                         "(almost) 0: the .ini's SWITCH_HEADING_KNOWN = 1 (diagnostic)")
    ap.add_argument("--gyro", type=float, default=None, metavar="SD",
                    help="write a gyro record per control step (true turn rate + N(0, SD^2) "
                         "rad/s + --gyro-bias) and the settings that use it (gyro_turn, "
                         "twist_w_abs_radps = SD)")
    ap.add_argument("--gyro-bias", type=float, default=0.0, metavar="RADPS",
                    help="constant gyro bias (not told to the filter)")
    ap.add_argument("--wait-s", type=float, default=0.0, metavar="S",
                    help="the vehicle stands this long before it drives (the filter may learn "
                         "the gyro's bias: gyro_bias_standstill_s)")
    a = ap.parse_args(argv)
    if a.gyro is not None and a.heading_known:
        ap.error("--gyro and --heading-known are two ways to give the heading: one at a time")

    p = read_ini(a.ini)
    missing = [k for k in REQUIRED if not isinstance(p.get(k), float)]
    if missing:
        raise SystemExit(f"{a.ini}: missing or non-numeric: {', '.join(missing)}")
    landmarks, waypoints = read_world(a.world)
    recs, st = simulate(landmarks, waypoints, p, a.seed, a.truth_every, a.ids, a.heading_known,
                        a.gyro, a.gyro_bias, a.wait_s)

    world = os.path.basename(a.world)
    for suffix in (".mat.txt", ".txt", ".mat"):
        if world.endswith(suffix):
            world = world[: -len(suffix)]
            break
    V, WB = p["V"], p["WHEELBASE"]
    head = [
        f"# bailey_sim.py: Tim Bailey's FastSLAM simulation, world {world}, seed {a.seed}",
        f"# truth: rear axle; sensor at the front point (mount_x_m = WHEELBASE); twist = noisy controls",
        f"meta,world,{world}",
        "meta,source,Tim Bailey's FastSLAM simulator worlds (text: bushuhui/fastslam data/); "
        "simulated by platform/sim/tools/bailey_sim.py",
        f"meta,world_file,{os.path.abspath(a.world)}",
        f"meta,ini_file,{os.path.abspath(a.ini)}",
        f"meta,sim_seed,{a.seed}",
        f"meta,known_ids,{'true' if a.ids else 'false'}",
        f"meta,heading_known,{'true' if a.heading_known else 'false'}",
        f"meta,gyro_sd_radps,{'none' if a.gyro is None else g12(a.gyro)}",
        f"meta,gyro_bias_radps,{g12(a.gyro_bias)}",
        f"meta,wait_s,{g12(a.wait_s)}",
    ]
    for k in REQUIRED:
        head.append(f"meta,ini_{k},{g12(p[k])}")
    for k in ("steps", "duration_s", "distance_m", "scans", "empty_scans", "observations",
              "max_per_scan", "scans_over_32", "obs_over_32", "max_abs_G", "steps_v_negative",
              "dropped_nonpositive_range", "landmarks_seen", "landmarks_never_seen"):
        v = st[k]
        head.append(f"meta,sim_{k},{g12(v) if isinstance(v, float) else v}")
    head += [f"param,mount_x_m,{g12(WB)}",
             f"param,max_range_m,{g12(p['MAX_RANGE'])}",
             f"param,fov_rad,{g12(math.pi)}"]
    if not a.no_params:
        head += [f"param,sigma_range_m,{g12(p['sigmaR'])}",
                 f"param,sigma_bearing_rad,{g12(p['sigmaB'])}",
                 "param,twist_v_rel,0",
                 f"param,twist_v_abs_mps,{g12(p['sigmaV'])}",
                 f"param,twist_w_rel,{0 if a.heading_known else g12(p['sigmaV'] / V)}",
                 f"param,twist_w_per_v_rad_per_m,{0 if a.heading_known else g12(p['sigmaG'] / WB)}",
                 f"param,twist_w_abs_radps,{'0.0001' if a.heading_known else '0'}"]
        if a.gyro is not None:
            # The turn comes from the gyro: its noise per step is the twist's omega noise.
            head = [h for h in head if not h.startswith(("param,twist_w_",))]
            head += ["param,gyro_turn,true",
                     "param,twist_w_rel,0",
                     "param,twist_w_per_v_rad_per_m,0",
                     f"param,twist_w_abs_radps,{g12(max(a.gyro, 1e-4))}"]
    for i, (lx, ly) in enumerate(landmarks):
        head.append(f"landmark,{i},{g12(lx)},{g12(ly)}")
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as f:
        f.write("\n".join(head + recs) + "\n")
    print(f"{a.out}: {world} seed {a.seed}: {st['steps']} steps, {st['duration_s']:.1f} s, "
          f"{st['scans']} scans ({st['empty_scans']} empty), {st['observations']} observations, "
          f"max {st['max_per_scan']} per scan, {st['scans_over_32']} scans over 32, "
          f"max |G| {math.degrees(st['max_abs_G']):.1f} deg, {st['landmarks_seen']} of "
          f"{len(landmarks)} landmarks ever visible", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
