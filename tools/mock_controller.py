#!/usr/bin/env python3
"""A mock vehicle controller for uwmpd (../shared/docs/protocol.md).

Loads a problem file, publishes its scene and plan request over LCM, waits
for the one trajectory_t, checks it and prints a summary. With --execute it
plays the trajectory in real time from its waypoints' time_s (--time-scale
to play it faster), publishing joint_state_t at --rate-hz; with
--moving-obstacle it shifts the first obstacle box part-way through, sends
the new scene, asks again from the arm's current joints, and reports the
scene-update + replan latency.

Needs the venv's lcm (make venv) and the generated Python types (make
lcm-python); the problem file is read through `uwmp-plan --write` so that the
C parser stays the only one.

  build/venv/bin/python tools/mock_controller.py tools/scenes/table1.problem
  build/venv/bin/python tools/mock_controller.py --execute --moving-obstacle tools/scenes/table1.problem

Exit status: 0 every reply OK and checked, 1 a reply was not OK or failed a
check, 2 bad usage or input, 3 no answer within the timeout.
"""
import argparse
import math
import os
import select
import subprocess
import sys
import time

import uwmp_timing  # tools/uwmp_timing.py: the timed motion rebuilt from the waypoints

import uwmp_lcm  # tools/uwmp_lcm.py: the lcm package and the generated types

ROOT, DEFAULT_URL = uwmp_lcm.ROOT, uwmp_lcm.DEFAULT_URL
lcm, _types = uwmp_lcm.load("mock_controller")
joint_state_t, plan_request_t, planner_status_t = _types.joint_state_t, _types.plan_request_t, _types.planner_status_t
scene_t, box_t, trajectory_t = _types.scene_t, _types.box_t, _types.trajectory_t

STATUS_NAMES = {v: k for k, v in vars(trajectory_t).items() if k.isupper() and isinstance(v, int) and k != "MAX_WAYPOINTS"}


def load_problem(path, uwmp_plan):
    """Every key of the problem, in canonical form, as {key: [words, ...]} (boxes/cubes as lists)."""
    try:
        out = subprocess.run([uwmp_plan, "--write", path], check=True, capture_output=True, text=True).stdout
    except FileNotFoundError:
        sys.exit(f"mock_controller: {uwmp_plan} not found: run `make`")
    except subprocess.CalledProcessError as e:
        sys.exit(e.stderr.strip() or f"mock_controller: {path}: cannot read")
    keys, boxes, cubes = {}, [], []
    for line in out.splitlines():
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        if words[0] == "box_mm":
            boxes.append([float(w) for w in words[1:7]])
        elif words[0] == "cube":
            cubes.append([int(w) for w in words[1:4]])
        else:
            keys[words[0]] = words[1:]
    keys["box_mm"], keys["cube"] = boxes, cubes
    return keys


def floats(keys, key, n):
    return [float(w) for w in keys[key][:n]]


def point_mm(keys, which):
    c = float(keys["cube_mm"][0])
    if which + "_mm" in keys:
        return floats(keys, which + "_mm", 3)
    return [(int(i) + 0.5) * c for i in keys[which + "_cube"][:3]]


def make_scene(keys, scene_id):
    m = scene_t()
    m.utime = int(time.time() * 1e6)
    m.scene_id = scene_id
    m.cube_mm = float(keys["cube_mm"][0])
    b = floats(keys, "bounds_mm", 6)
    m.bounds_min_mm, m.bounds_max_mm = b[:3], b[3:]
    m.base_pose = floats(keys, "base_pose", 6)
    m.current_mps = floats(keys, "current_mps", 3)
    m.fluid_density = float(keys["fluid_density"][0])
    m.boxes = []
    for v in keys["box_mm"]:
        box = box_t()
        box.min_mm, box.max_mm = v[:3], v[3:]
        m.boxes.append(box)
    m.num_boxes = len(m.boxes)
    m.cubes = [list(c) for c in keys["cube"]]
    m.num_cubes = len(m.cubes)
    return m


def make_request(keys, request_id, scene_id, deadline_ms=None):
    m = plan_request_t()
    m.utime = int(time.time() * 1e6)
    m.request_id = request_id
    m.scene_id = scene_id
    m.start_mm, m.goal_mm = point_mm(keys, "start"), point_mm(keys, "goal")
    m.start_rpy, m.goal_rpy = floats(keys, "start_rpy", 3), floats(keys, "goal_rpy", 3)
    if "start_joints" in keys:
        m.has_start_joints, m.start_joints = True, floats(keys, "start_joints", 7)
    else:
        m.has_start_joints, m.start_joints = False, [0.0] * 7
    m.seed = int(keys["seed"][0])
    m.deadline_us = int(round(1000 * (deadline_ms if deadline_ms else float(keys["deadline_ms"][0]))))
    m.population, m.generations = int(keys["population"][0]), int(keys["generations"][0])
    m.crossover_p, m.mutation_p = float(keys["crossover_p"][0]), float(keys["mutation_p"][0])
    m.alpha, m.fitness_stop = floats(keys, "alpha", 3), float(keys["fitness_stop"][0])
    m.theta3_samples, m.k = int(keys["theta3_samples"][0]), floats(keys, "k", 3)
    m.clearance_min_mm = float(keys["clearance_min_mm"][0])
    # 0 on the wire is the default (10 mm): a real 0 (contact only) goes as a negative value.
    link_clearance = float(keys["link_clearance_min_mm"][0])
    m.link_clearance_min_mm = link_clearance if link_clearance != 0.0 else -1.0
    m.max_joint_step_rad = float(keys["max_joint_step_rad"][0])
    return m


class Controller:
    def __init__(self, url, prefix):
        self.lc = lcm.LCM(url)
        self.prefix = prefix
        self.replies = {}
        self.status = None
        self.lc.subscribe(prefix + "TRAJECTORY", self._on_traj)
        self.lc.subscribe(prefix + "STATUS", self._on_status)

    def _on_traj(self, channel, data):
        m = trajectory_t.decode(data)
        self.replies.setdefault(m.request_id, []).append((time.monotonic(), m))

    def _on_status(self, channel, data):
        self.status = planner_status_t.decode(data)

    def publish(self, suffix, msg):
        self.lc.publish(self.prefix + suffix, msg.encode())

    def spin(self, until, timeout_s):
        end = time.monotonic() + timeout_s
        while not until():
            left = end - time.monotonic()
            if left <= 0:
                return False
            r, _, _ = select.select([self.lc.fileno()], [], [], min(left, 0.05))
            if r:
                self.lc.handle()
        return True

    def send_scene(self, scene, timeout_s):
        """Publish a scene and wait until a status shows it current (or rejected)."""
        bad0 = self.status.bad_messages if self.status else 0
        self.publish("SCENE", scene)
        ok = self.spin(lambda: self.status is not None and (self.status.scene_id == scene.scene_id or
                                                             self.status.bad_messages > bad0), timeout_s)
        return ok and self.status.scene_id == scene.scene_id

    def ask(self, request, timeout_s):
        t0 = time.monotonic()
        self.publish("PLAN_REQUEST", request)
        if not self.spin(lambda: request.request_id in self.replies, timeout_s):
            return None, None
        t, m = self.replies[request.request_id][0]
        return m, t - t0


def check(traj, req, max_step, cube_mm):
    """The checks a controller would make before moving the arm; a list of problems."""
    problems = []
    if traj.num_waypoints < 1:
        return ["no waypoints"]
    for name, got, want in (("start", traj.waypoints[0].tip_mm, req.start_mm),
                            ("goal", traj.waypoints[-1].tip_mm, req.goal_mm)):
        d = math.dist(got, want)
        if d > cube_mm * math.sqrt(3):
            problems.append(f"{name} tip {d:.1f} mm from the request's {name}")
    for i in range(1, traj.num_waypoints):
        step = max(abs(a - b) for a, b in zip(traj.waypoints[i].joints, traj.waypoints[i - 1].joints))
        if step > max_step + 1e-9:
            problems.append(f"waypoint {i}: joint step {step:.3f} rad > {max_step}")
            break
    for i, w in enumerate(traj.waypoints):
        if not all(math.isfinite(v) for v in list(w.joints) + list(w.tip_mm) + [w.time_s]):
            problems.append(f"waypoint {i}: not finite")
            break
    if traj.waypoints[0].time_s != 0.0:
        problems.append(f"waypoint 0: time_s {traj.waypoints[0].time_s} s, expected 0")
    for i in range(1, traj.num_waypoints):
        a, b = traj.waypoints[i - 1], traj.waypoints[i]
        if b.time_s < a.time_s:
            problems.append(f"waypoint {i}: time_s {b.time_s} s goes back in time")
            break
        if not uwmp_timing.segment_profile(a.joints, b.joints, b.time_s - a.time_s)[4]:
            problems.append(f"waypoint {i}: {b.time_s - a.time_s:.4f} s from waypoint {i - 1} is faster than "
                            f"the PA-10's joint limits allow")
            break
    return problems


def summary(label, traj, rtt_s):
    name = STATUS_NAMES.get(traj.status, str(traj.status))
    line = (f"{label}: request {traj.request_id} scene {traj.scene_id}: {name}, {traj.num_waypoints} waypoints, "
            f"plan {traj.plan_us / 1000:.3f} ms, reply {rtt_s * 1000:.3f} ms, {traj.generations_total} generations, "
            f"{traj.fallbacks} fallbacks")
    if traj.num_waypoints:
        clear = min(w.clearance_mm for w in traj.waypoints)
        line += f", smallest clearance {clear:.1f} mm"
    if traj.message:
        line += f": {traj.message}"
    print(line)


def execute(ctl, traj, upto, hz, time_scale=1.0):
    """Play the trajectory up to waypoint upto in real time from its time_s
    (time_scale > 1 plays faster), publishing joint_state_t at hz; returns the
    last joints (those of waypoint upto). Between waypoints the joints follow
    the planner's rest-to-rest trapezoid on the straight joint segment, rebuilt
    from time_s and the PA-10's limits (tools/uwmp_timing.py)."""
    js = joint_state_t()
    joints = [list(w.joints) for w in traj.waypoints]
    times = [w.time_s for w in traj.waypoints]
    end_s = traj.waypoints[upto].time_s
    period = 1.0 / hz if hz > 0 else 0.02
    t0 = time.monotonic()
    while True:
        t = min(end_s, (time.monotonic() - t0) * time_scale)
        js.utime = int(time.time() * 1e6)
        js.joints = uwmp_timing.joints_at(joints, times, t) if t < end_s else joints[upto]
        ctl.publish("JOINT_STATE", js)
        if t >= end_s:
            break
        ctl.spin(lambda: False, period)
    return js.joints


def save_json(path, traj, keys):
    """The trajectory in the JSON form of uwmp-plan --json (problem-format.md);
    link points are left out: tools/plot_plan.py computes them with uwmp-arm."""
    name = STATUS_NAMES.get(traj.status, str(traj.status)).lower()
    doc = {
        "status": name, "message": traj.message, "arm": "pa10-7c",
        "seed": int(keys.get("seed", ["0"])[0]), "plan_us": traj.plan_us,
        "fallbacks": traj.fallbacks, "generations_total": traj.generations_total,
        "source": "uwmpd over LCM (tools/mock_controller.py)",
        "waypoints": [{
            "cube": list(w.cube), "tip_mm": list(w.tip_mm), "rpy": list(w.rpy),
            "joints_rad": list(w.joints), "clearance_mm": w.clearance_mm,
            "drag_area_m2": w.drag_area_m2, "drag_n": w.drag_n, "evaluation": w.evaluation,
            "time_s": w.time_s, "joint_velocities_rad_s": list(w.joint_velocities_rad_s),
            "base_force_n": list(w.base_force_n), "base_moment_nm": list(w.base_moment_nm),
        } for w in traj.waypoints],
    }
    import json
    with open(path, "w") as out:
        json.dump(doc, out, indent=1)
        out.write("\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("problem")
    ap.add_argument("--lcm-url", default=DEFAULT_URL)
    ap.add_argument("--channel-prefix", default="UWMP_")
    ap.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for each answer (default 5)")
    ap.add_argument("--deadline-ms", type=float, help="override the problem's deadline")
    ap.add_argument("--scene-id", type=int, default=int(time.time()) % 1000000 * 1000,
                    help="first scene id (default: from the clock, so that reruns increase)")
    ap.add_argument("--execute", action="store_true",
                    help="play the trajectory in real time from its time_s, publishing joint_state_t")
    ap.add_argument("--rate-hz", type=float, default=50.0, help="joint_state_t rate while executing")
    ap.add_argument("--time-scale", type=float, default=1.0,
                    help="play the trajectory this many times faster than its time_s (default 1: real time)")
    ap.add_argument("--moving-obstacle", action="store_true",
                    help="half-way, shift the first box by --shift-mm, send the scene, replan from the current joints")
    ap.add_argument("--shift-mm", type=float, nargs=3, default=[0.0, 0.0, 30.0])
    ap.add_argument("--uwmp-plan", default=os.path.join(ROOT, "build", "bin", "uwmp-plan"))
    ap.add_argument("--save-json", metavar="FILE",
                    help="write the (first) trajectory as uwmp-plan --json does, for tools/plot_plan.py")
    args = ap.parse_args()
    if not args.time_scale > 0:
        ap.error(f"--time-scale: expected a number > 0, got {args.time_scale}")

    keys = load_problem(args.problem, args.uwmp_plan)
    cube_mm = float(keys["cube_mm"][0])
    max_step = float(keys["max_joint_step_rad"][0])
    ctl = Controller(args.lcm_url, args.channel_prefix)
    if not ctl.spin(lambda: ctl.status is not None, args.timeout):
        print(f"mock_controller: no {args.channel_prefix}STATUS within {args.timeout} s: is uwmpd running?", file=sys.stderr)
        return 3
    scene_id = args.scene_id
    if not ctl.send_scene(make_scene(keys, scene_id), args.timeout):
        print(f"mock_controller: scene {scene_id} was not taken (status: scene_id {ctl.status.scene_id}, "
              f"bad_messages {ctl.status.bad_messages})", file=sys.stderr)
        return 1
    req = make_request(keys, scene_id * 10 + 1, scene_id, args.deadline_ms)
    traj, rtt = ctl.ask(req, args.timeout + req.deadline_us / 1e6)
    if traj is None:
        print(f"mock_controller: no trajectory for request {req.request_id}", file=sys.stderr)
        return 3
    summary("plan", traj, rtt)
    if args.save_json:
        save_json(args.save_json, traj, keys)
    rc = 0
    if traj.status != trajectory_t.OK:
        return 1
    problems = check(traj, req, max_step, cube_mm)
    for p in problems:
        print(f"check: {p}", file=sys.stderr)
    rc = 1 if problems else 0

    if args.execute or args.moving_obstacle:
        half = traj.num_waypoints // 2 if args.moving_obstacle else traj.num_waypoints - 1
        joints = execute(ctl, traj, half, args.rate_hz, args.time_scale)
        print(f"execute: waypoints 0..{half} played in {traj.waypoints[half].time_s / args.time_scale:.2f} s "
              f"(time_s {traj.waypoints[half].time_s:.2f} s, time scale {args.time_scale:g}), joint_state_t at "
              f"{args.rate_hz:g} Hz")
        if args.moving_obstacle:
            if not keys["box_mm"]:
                print("moving-obstacle: the problem has no box to move", file=sys.stderr)
                return 2
            b = keys["box_mm"][0]
            keys["box_mm"][0] = [v + args.shift_mm[i % 3] for i, v in enumerate(b)]
            scene_id += 1
            here = traj.waypoints[half]
            # Scene and request back to back: the daemon takes them in order, so
            # the reply time is the scene update plus the replan.
            ctl.publish("SCENE", make_scene(keys, scene_id))
            req2 = make_request(keys, scene_id * 10 + 1, scene_id, args.deadline_ms)
            req2.start_mm, req2.start_rpy = list(here.tip_mm), list(here.rpy)
            req2.has_start_joints, req2.start_joints = True, list(joints)
            traj2, rtt2 = ctl.ask(req2, args.timeout + req2.deadline_us / 1e6)
            if traj2 is None:
                print(f"mock_controller: no trajectory for request {req2.request_id}", file=sys.stderr)
                return 3
            summary("replan", traj2, rtt2)
            print(f"moving-obstacle: box 0 shifted by {args.shift_mm} mm; scene update + replan from the current "
                  f"joints: {rtt2 * 1000:.3f} ms from publishing the scene to the reply")
            if traj2.status != trajectory_t.OK:
                return 1
            problems = check(traj2, req2, max_step, cube_mm)
            for p in problems:
                print(f"check: {p}", file=sys.stderr)
            rc = rc or (1 if problems else 0)
            if args.execute:
                execute(ctl, traj2, traj2.num_waypoints - 1, args.rate_hz, args.time_scale)
    return rc


if __name__ == "__main__":
    sys.exit(main())
