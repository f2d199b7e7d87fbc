#!/usr/bin/env python3
"""make replay LOG=FILE: play a recorded uwmp session into a fresh uwmpd and
compare its replies with the recorded ones.

1. Reads the LCM log (`make record`, lcm-logger) and finds the session's
   channel prefix (the channel ending in PLAN_REQUEST; --prefix when the log
   holds more than one).
2. Filters it to the controller's channels (SCENE, PLAN_REQUEST,
   JOINT_STATE), renamed to a prefix of its own (REPLAY<pid>_), so that no
   other planner on the network answers and the recorded replies are not
   played: OUT/controller.lcmlog.
3. Starts a fresh build/bin/uwmpd on that prefix and plays the filtered log
   into it with lcm-logplayer (the recorded timing; --speed), collecting
   every trajectory_t.
4. Compares each request's reply with the recorded one, times aside (utime,
   plan_us, and any waypoint field with "time" in its name): status,
   num_waypoints, generations_total, fallbacks, message, and every other
   waypoint field, exactly (same scene + request + seed = the same bytes).
   A reply that is DEADLINE or OVERLOADED on either side depends on the
   machine's load, not on the planner: it is reported as timing-dependent
   and not compared.

Prints one line per difference (at most --show) and a summary. Exit status:
0 every compared reply identical (and at least one compared), 1 a
difference, a reply missing or nothing to compare, 2 bad usage or input.

  make record                                     # while the controller runs
  make replay LOG=build/logs/uwmp-20261215-101500.lcmlog
  build/venv/bin/python tools/replay.py --speed 2 LOG
"""
import argparse
import os
import signal
import subprocess
import sys
import time

import uwmp_lcm  # tools/uwmp_lcm.py: the lcm package and the generated types

ROOT, DEFAULT_URL = uwmp_lcm.ROOT, uwmp_lcm.DEFAULT_URL
lcm, _types = uwmp_lcm.load("replay")
trajectory_t = _types.trajectory_t
CONTROLLER = ("SCENE", "PLAN_REQUEST", "JOINT_STATE")
TIMING = {trajectory_t.DEADLINE, trajectory_t.OVERLOADED}
STATUS_NAMES = {v: k for k, v in vars(trajectory_t).items() if k.isupper() and isinstance(v, int)
                and k != "MAX_WAYPOINTS"}


def read_log(path, prefix):
    """(prefix, controller events [(utime, suffix, data)], recorded replies {request_id: trajectory_t})."""
    try:
        events = list(lcm.EventLog(path, "r"))
    except (IOError, OSError, ValueError) as e:
        raise SystemExit(f"replay: {path}: cannot read the log: {e}")
    prefixes = sorted({e.channel[:-len("PLAN_REQUEST")] for e in events if e.channel.endswith("PLAN_REQUEST")})
    if prefix is None:
        if len(prefixes) != 1:
            raise SystemExit(f"replay: {path}: {len(prefixes)} sessions (prefixes {prefixes}); pick one with --prefix")
        prefix = prefixes[0]
    controller, recorded, dupes = [], {}, 0
    for e in events:
        if not e.channel.startswith(prefix):
            continue
        suffix = e.channel[len(prefix):]
        if suffix in CONTROLLER:
            controller.append((e.timestamp, suffix, e.data))
        elif suffix == "TRAJECTORY":
            t = trajectory_t.decode(e.data)
            if t.request_id in recorded:
                dupes += 1
            recorded.setdefault(t.request_id, t)
    if dupes:
        print(f"replay: the recording holds {dupes} duplicate replies (the first of each is compared)")
    return prefix, controller, recorded


def write_filtered(controller, prefix, path):
    out = lcm.EventLog(path, "w", overwrite=True)
    for utime, suffix, data in controller:
        out.write_event(utime, prefix + suffix, data)
    out.close()


def waypoint_fields(w):
    return [f for f in w.__slots__ if "time" not in f]


def compare(request_id, rec, new):
    """A list of differences (strings), empty when identical; None when timing-dependent."""
    if rec.status in TIMING or new.status in TIMING:
        return None
    diffs = []
    for f in ("status", "num_waypoints", "generations_total", "fallbacks", "message"):
        a, b = getattr(rec, f), getattr(new, f)
        if a != b:
            if f == "status":
                a, b = STATUS_NAMES.get(a, a), STATUS_NAMES.get(b, b)
            diffs.append(f"request {request_id}: {f}: recorded {a!r}, replayed {b!r}")
    for i, (wa, wb) in enumerate(zip(rec.waypoints, new.waypoints)):
        for f in waypoint_fields(wa):
            a, b = getattr(wa, f), getattr(wb, f)
            if list(a) != list(b) if isinstance(a, (list, tuple)) else a != b:
                diffs.append(f"request {request_id}: waypoint {i}: {f}: recorded {a!r}, replayed {b!r}")
    return diffs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", help="an LCM log of a uwmp session (make record)")
    ap.add_argument("--prefix", help="the session's channel prefix (default: the only one in the log)")
    ap.add_argument("--lcm-url", default=DEFAULT_URL)
    ap.add_argument("--uwmpd", default=os.path.join(ROOT, "build", "bin", "uwmpd"))
    ap.add_argument("--daemon-arg", action="append", default=[],
                    help="an argument for the fresh uwmpd (repeat), e.g. --daemon-arg=--settings=FILE")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "replay"), help="where the filtered log and the "
                    "daemon's log go (default build/replay)")
    ap.add_argument("--speed", type=float, default=1.0, help="lcm-logplayer's speed (default 1: as recorded)")
    ap.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the last replies (default 5)")
    ap.add_argument("--show", type=int, default=20, help="differences printed at most (default 20)")
    args = ap.parse_args()
    if not os.path.isfile(args.log):
        sys.exit(f"replay: {args.log}: no such file")
    if not os.access(args.uwmpd, os.X_OK):
        sys.exit(f"replay: {args.uwmpd}: not built (make)")

    prefix, controller, recorded = read_log(args.log, args.prefix)
    if not any(s == "PLAN_REQUEST" for _, s, _ in controller):
        sys.exit(f"replay: {args.log}: no plan requests under prefix {prefix}")
    os.makedirs(args.out, exist_ok=True)
    fresh = f"REPLAY{os.getpid()}_"
    filtered = os.path.join(args.out, "controller.lcmlog")
    write_filtered(controller, fresh, filtered)
    print(f"replay: {args.log}: prefix {prefix}, {len(controller)} controller messages, {len(recorded)} recorded "
          f"replies -> {filtered} (prefix {fresh})")

    lc = lcm.LCM(args.lcm_url)
    replies, statuses = {}, []
    lc.subscribe(fresh + "TRAJECTORY", lambda c, d: replies.setdefault(trajectory_t.decode(d).request_id,
                                                                        trajectory_t.decode(d)))
    lc.subscribe(fresh + "STATUS", lambda c, d: statuses.append(1))
    log = open(os.path.join(args.out, "uwmpd.log"), "wb")
    daemon = subprocess.Popen([args.uwmpd, "--lcm-url", args.lcm_url, "--channel-prefix", fresh, "--status-hz", "20"]
                              + args.daemon_arg, stdout=log, stderr=subprocess.STDOUT)
    try:
        end = time.monotonic() + 5.0
        while not statuses and time.monotonic() < end and daemon.poll() is None:
            lc.handle_timeout(50)
        if not statuses:
            sys.exit(f"replay: no status from the fresh uwmpd within 5 s; see {args.out}/uwmpd.log")
        player = subprocess.Popen(["lcm-logplayer", f"--lcm-url={args.lcm_url}", f"--speed={args.speed}", filtered],
                                  stdout=subprocess.DEVNULL)
        while player.poll() is None:
            lc.handle_timeout(20)
        if player.returncode:
            sys.exit(f"replay: lcm-logplayer exited {player.returncode}")
        asked = {rid for rid in recorded}
        end = time.monotonic() + args.timeout
        while time.monotonic() < end and not asked <= replies.keys():
            lc.handle_timeout(50)
        lc.handle_timeout(200)
    finally:
        daemon.send_signal(signal.SIGTERM)
        try:
            daemon.wait(10)
        except subprocess.TimeoutExpired:
            daemon.kill()
        log.close()

    identical = timing = 0
    differences, missing = [], []
    for rid, rec in sorted(recorded.items()):
        new = replies.get(rid)
        if new is None:
            missing.append(rid)
            continue
        d = compare(rid, rec, new)
        if d is None:
            timing += 1
        elif d:
            differences.append(d)
        else:
            identical += 1
    for d in [x for ds in differences for x in ds][:args.show]:
        print(f"replay: {d}")
    unrecorded = len(set(replies) - set(recorded))
    print(f"replay: {len(recorded)} recorded replies: {identical} identical (times aside), {len(differences)} "
          f"different, {timing} timing-dependent (DEADLINE/OVERLOADED, not compared), {len(missing)} not answered "
          f"by the fresh daemon; {unrecorded} replies to requests the recording has no reply for")
    if missing:
        print(f"replay: not answered: {missing[:10]}")
    return 0 if identical > 0 and not differences and not missing else 1


if __name__ == "__main__":
    sys.exit(main())
