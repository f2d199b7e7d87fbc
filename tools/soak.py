#!/usr/bin/env python3
"""Soak test for uwmpd (issue 9 section 4): many requests over random scenes.

Starts its own build/bin/uwmpd on a private channel prefix (SOAK<pid>_),
sends --requests plan requests (default 10,000), a new scene (new scene_id)
every --per-scene requests (default 1), cycling in a seeded random order
through the solvable scene families (build/scenes/solvable-{sparse,clutter,
wall}/, generated when missing) and tools/scenes/table1.problem, and stops
the daemon with SIGTERM at the end. It reports and checks:

  crashes            the daemon must stay alive until the final SIGTERM,
                     and exit 0 on it                              target 0
  replies lost       every request gets exactly one trajectory_t within
                     deadline + --margin; late and duplicate replies are
                     counted too                                   target 0
  RSS                VmRSS of the daemon after --warmup requests and at the
                     end (and sampled in between)        target: end - start
                                                         <= --rss-tolerance-kib
  plan_us            maximum against the deadline                  target:
                     max plan_us <= deadline + --overrun-tolerance-us
  statuses           the distribution (informative)
  collisions         every OK trajectory, independently: PA-10 forward
                     kinematics in numpy from the DH table (checked against
                     `uwmp-arm fk` at start-up), link capsules (radii 60, 50,
                     45, 40 mm) against every obstacle box of the problem
                     (box_mm clipped to the bounds; cube lines as boxes of
                     cube_mm), exact segment-box distances, at every waypoint
                     and at --interp-steps - 1 joint-space postures between
                     consecutive waypoints; clearance <= 0 is a violation
                                                                   target 0
  trajectory sanity  finite, within the joint limits (from `uwmp-arm urdf`),
                     start/goal tip, max joint step, tip_mm = FK  target 0

Progress goes to stderr when it is a terminal; the summary table to stdout
and, as JSON, to --json (default build/soak/summary.json); the daemon's log
to build/soak/uwmpd-PID.log.

  make venv lcm-python && make
  build/venv/bin/python tools/soak.py                  # 10,000 requests
  build/venv/bin/python tools/soak.py --requests 200   # quick

Exit status: 0 every target met, 1 a target missed, 2 bad usage or set-up
(missing binaries, FK mismatch), 130 interrupted.
"""
import argparse
import collections
import ctypes
import json
import math
import os
import random
import re
import select
import signal
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
# mock_controller checks lcm and the generated types, and holds the one
# problem -> scene_t / plan_request_t conversion of the tools.
from mock_controller import DEFAULT_URL, STATUS_NAMES, load_problem, make_request, make_scene  # noqa: E402
from progress import Progress  # noqa: E402  (tools/progress.py)

import lcm  # noqa: E402
from uwmp import planner_status_t, trajectory_t  # noqa: E402

BIN = os.path.join(ROOT, "build", "bin")
FAMILIES = ("sparse", "clutter", "wall")

# ---- the arm, independently of the C code ------------------------------------------

# PA-10 7C, standard DH: T(i-1,i) = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i) (docs/arm.md)
DH_ALPHA = np.array([-np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, 0.0])
DH_D = np.array([317.0, 0.0, 450.0, 0.0, 480.0, 0.0, 70.0])
DH_A = np.zeros(7)
POINT_FRAMES = (2, 4, 6, 7)   # after the base origin: shoulder, elbow, wrist, tool
LINK_RADII = np.array([60.0, 50.0, 45.0, 40.0])


def rpy_matrix(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def fk_points(q, base_pose=None):
    """q (n, 7) rad -> (n, 5, 3) mm: base origin, frames 2, 4, 6, 7, in W."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n = len(q)
    T = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    if base_pose is not None and any(base_pose):
        T[:, :3, :3] = rpy_matrix(base_pose[3:6])
        T[:, :3, 3] = base_pose[:3]
    pts = [T[:, :3, 3].copy()]
    ca, sa = np.cos(DH_ALPHA), np.sin(DH_ALPHA)
    for i in range(7):
        c, s = np.cos(q[:, i]), np.sin(q[:, i])
        A = np.zeros((n, 4, 4))
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = c, -s * ca[i], s * sa[i], DH_A[i] * c
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = s, c * ca[i], -c * sa[i], DH_A[i] * s
        A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sa[i], ca[i], DH_D[i]
        A[:, 3, 3] = 1.0
        T = T @ A
        if i + 1 in POINT_FRAMES:
            pts.append(T[:, :3, 3].copy())
    return np.stack(pts, axis=1)


def joint_limits():
    """(lower, upper) rad of joint1..joint7, from `uwmp-arm urdf`."""
    urdf = subprocess.run([os.path.join(BIN, "uwmp-arm"), "urdf"], check=True, capture_output=True, text=True).stdout
    lims = re.findall(r'<limit lower="([^"]+)" upper="([^"]+)"', urdf)
    if len(lims) != 7:
        raise SystemExit(f"soak: uwmp-arm urdf gave {len(lims)} joint limits, expected 7")
    return np.array([float(lo) for lo, _ in lims]), np.array([float(hi) for _, hi in lims])


def verify_fk(lower, upper, count, rng):
    """Compare fk_points with `uwmp-arm fk` on random joint vectors (and the zero
    pose), in B and with a non-trivial base pose; returns the largest difference."""
    qs = [np.zeros(7)] + [lower + (upper - lower) * np.array([rng.random() for _ in range(7)]) * 0.98 + 0.01 *
                          (upper - lower) for _ in range(count)]
    text = "".join(" ".join(repr(float(v)) for v in q) + "\n" for q in qs)
    worst = 0.0
    for base in (None, [120.0, -35.0, 40.0, 0.3, -0.2, 1.1]):
        cmd = [os.path.join(BIN, "uwmp-arm")]
        if base is not None:
            cmd += ["--base-pose", " ".join(repr(v) for v in base)]
        out = subprocess.run(cmd + ["fk"], input=text, check=True, capture_output=True, text=True).stdout
        got = [json.loads(line) for line in out.splitlines() if line.strip()]
        if len(got) != len(qs):
            raise SystemExit(f"soak: uwmp-arm fk answered {len(got)} lines for {len(qs)}")
        mine = fk_points(np.array(qs), base)
        ref = np.array([g["link_points_mm"] for g in got])
        worst = max(worst, float(np.max(np.abs(mine - ref))))
    if not np.allclose(fk_points(np.zeros(7))[0, 1:], [[0, 0, 317], [0, 0, 767], [0, 0, 1247], [0, 0, 1317]]):
        raise SystemExit("soak: FK zero pose is not straight up")
    return worst, len(qs)


# ---- capsule against box, exact ----------------------------------------------------

def seg_box_distance(p0, p1, lo, hi):
    """Exact distance from segments p0-p1 to axis-aligned boxes [lo, hi] (all
    broadcast against each other, last axis xyz). The squared distance along
    the segment is convex and piecewise quadratic in t, with breakpoints where
    a coordinate crosses a face plane; its minimum is at a breakpoint, an end,
    or the stationary point of one piece: evaluate all of them."""
    p0, p1, lo, hi = np.broadcast_arrays(p0, p1, lo, hi)
    d = p1 - p0
    with np.errstate(divide="ignore", invalid="ignore"):
        tc = np.concatenate([(lo - p0) / d, (hi - p0) / d], axis=-1)
    tc = np.where(np.isfinite(tc), np.clip(tc, 0.0, 1.0), 0.0)
    shape = p0.shape[:-1]
    bp = np.sort(np.concatenate([np.zeros(shape + (1,)), np.ones(shape + (1,)), tc], axis=-1), axis=-1)  # (..., 8)
    mid = 0.5 * (bp[..., :-1] + bp[..., 1:])                                                           # (..., 7)
    P0, D, LO, HI = p0[..., None, :], d[..., None, :], lo[..., None, :], hi[..., None, :]
    x = P0 + mid[..., :, None] * D
    below, above = x < LO, x > HI
    target = np.where(below, LO, HI)
    active = below | above
    num = np.sum(np.where(active, D * (target - P0), 0.0), axis=-1)
    den = np.sum(np.where(active, D * D, 0.0), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = np.where(den > 0, num / den, mid)
    ts = np.clip(ts, bp[..., :-1], bp[..., 1:])
    t = np.concatenate([bp, ts], axis=-1)                                                              # (..., 15)
    x = P0 + t[..., :, None] * D
    g = np.maximum(LO - x, 0.0) + np.maximum(x - HI, 0.0)
    return np.sqrt(np.min(np.sum(g * g, axis=-1), axis=-1))


def point_box_distance(p, lo, hi):
    g = np.maximum(lo - p, 0.0) + np.maximum(p - hi, 0.0)
    return np.sqrt(np.sum(g * g, axis=-1))


def obstacles(keys):
    """(lo, hi) arrays (B, 3): each box clipped to the bounds (one wholly outside,
    or only touching a face, marks nothing: README), each explicit cube."""
    b = np.array([float(w) for w in keys["bounds_mm"][:6]])
    c = float(keys["cube_mm"][0])
    los, his = [], []
    for v in keys["box_mm"]:
        lo, hi = np.maximum(v[:3], b[:3]), np.minimum(v[3:], b[3:])
        if np.all(lo < hi):
            los.append(lo)
            his.append(hi)
    for ijk in keys["cube"]:
        lo = np.array(ijk, dtype=float) * c
        los.append(lo)
        his.append(lo + c)
    if not los:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return np.array(los), np.array(his)


def arm_clearance(points, lo, hi):
    """points (n, 5, 3) -> clearance (n,) mm: min over links and boxes of the
    capsule surface distance. Exact distances only where a cheap lower bound
    (bounding sphere of the segment) could reach the minimum or contact."""
    n = len(points)
    if len(lo) == 0:
        return np.full(n, np.inf)
    p0, p1 = points[:, :-1, None, :], points[:, 1:, None, :]          # (n, 4, 1, 3)
    L, H = lo[None, None], hi[None, None]                             # (1, 1, B, 3)
    r = LINK_RADII[None, :, None]
    half = 0.5 * np.linalg.norm(points[:, 1:] - points[:, :-1], axis=-1)[:, :, None]
    dmid = point_box_distance(0.5 * (p0 + p1), L, H)                 # (n, 4, B)
    upper = np.minimum(np.minimum(point_box_distance(p0, L, H), point_box_distance(p1, L, H)), dmid) - r
    lower = dmid - half - r
    per_pose_upper = upper.reshape(n, -1).min(axis=1)                 # an upper bound of each pose's clearance
    need = lower <= np.maximum(per_pose_upper, 0.0)[:, None, None] + 1e-9
    clear = upper.copy()
    idx = np.nonzero(need)
    if idx[0].size:
        ex = seg_box_distance(points[idx[0], idx[1]], points[idx[0], idx[1] + 1], lo[idx[2]], hi[idx[2]])
        clear[idx] = ex - LINK_RADII[idx[1]]
    return clear.reshape(n, -1).min(axis=1)


def check_trajectory(traj, req, keys, lower, upper, steps):
    """Independent checks of an OK trajectory: {'clear_wp', 'clear_motion', 'hits', 'problems', 'tip_err'}."""
    base = [float(w) for w in keys["base_pose"][:6]]
    q = np.array([list(w.joints) for w in traj.waypoints], dtype=float)
    tip = np.array([list(w.tip_mm) for w in traj.waypoints], dtype=float)
    problems = []
    out = {"clear_wp": math.inf, "clear_motion": math.inf, "hits": [], "problems": problems, "tip_err": 0.0}
    if len(q) < 1:
        problems.append("OK with no waypoints")
        return out
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(tip))):
        problems.append("a waypoint is not finite")
        return out
    bad = np.nonzero(np.any((q < lower - 1e-12) | (q > upper + 1e-12), axis=1))[0]
    if bad.size:
        problems.append(f"waypoint {int(bad[0])} outside the joint limits ({bad.size} waypoints)")
    cube = float(keys["cube_mm"][0])
    for name, got, want in (("start", tip[0], req.start_mm), ("goal", tip[-1], req.goal_mm)):
        dist = float(np.linalg.norm(got - np.array(want)))
        if dist > cube * math.sqrt(3) + 1e-9:
            problems.append(f"{name} tip {dist:.1f} mm from the request's {name}")
    max_step = float(keys["max_joint_step_rad"][0])
    if len(q) > 1:
        step = np.max(np.abs(np.diff(q, axis=0)))
        if step > max_step + 1e-9:
            problems.append(f"joint step {step:.4f} rad > {max_step}")
    lo, hi = obstacles(keys)
    pts = fk_points(q, base)
    out["tip_err"] = float(np.max(np.linalg.norm(pts[:, -1] - tip, axis=1)))
    if out["tip_err"] > 1e-3:
        problems.append(f"tip_mm is {out['tip_err']:.4f} mm from FK(joints)")
    c_wp = arm_clearance(pts, lo, hi)
    out["clear_wp"] = float(np.min(c_wp))
    for i in np.nonzero(c_wp <= 0.0)[0]:
        out["hits"].append({"waypoint": int(i), "clearance_mm": float(c_wp[i])})
    if len(q) > 1 and steps > 1:
        f = (np.arange(1, steps) / steps)[None, :, None]
        qi = (q[:-1, None, :] + (q[1:] - q[:-1])[:, None, :] * f).reshape(-1, 7)
        c_mo = arm_clearance(fk_points(qi, base), lo, hi).reshape(len(q) - 1, steps - 1)
        out["clear_motion"] = float(np.min(c_mo))
        for i, s in zip(*np.nonzero(c_mo <= 0.0)):
            out["hits"].append({"motion": f"{int(i)}->{int(i) + 1}", "step": f"{int(s) + 1}/{steps}",
                                "clearance_mm": float(c_mo[i, s])})
    return out


# ---- the daemon --------------------------------------------------------------------

def _die_with_parent():
    """In the child: SIGTERM when soak.py dies, whatever kills it."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class Daemon:
    def __init__(self, url, prefix, status_hz, log_path):
        self.url, self.prefix, self.status_hz, self.log_path = url, prefix, status_hz, log_path
        self.proc = None
        self.log = None

    def start(self):
        self.log = open(self.log_path, "ab")
        self.proc = subprocess.Popen(
            [os.path.join(BIN, "uwmpd"), "--lcm-url", self.url, "--channel-prefix", self.prefix,
             "--status-hz", repr(self.status_hz)],
            stdin=subprocess.DEVNULL, stdout=self.log, stderr=subprocess.STDOUT,
            start_new_session=True,  # Ctrl-C reaches soak.py only; it stops the daemon itself
            preexec_fn=_die_with_parent)

    @property
    def pid(self):
        return self.proc.pid

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def rss_kib(self):
        try:
            with open(f"/proc/{self.proc.pid}/status") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        return int(line.split()[1])
        except OSError:
            pass
        return None

    def stop(self, timeout=10.0):
        """SIGTERM, wait; SIGKILL if it does not go. Returns the exit status (negative: signal)."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            try:
                self.proc.send_signal(signal.SIGTERM)
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self.log:
            self.log.close()
            self.log = None
        return self.proc.returncode


def describe_rc(rc):
    if rc is None:
        return "not run"
    return f"killed by {signal.Signals(-rc).name}" if rc < 0 else f"exit {rc}"


class Client:
    def __init__(self, url, prefix):
        self.lc = lcm.LCM(url)
        self.status = None
        self.waiting = None
        self.reply = None
        self.counts = collections.Counter()   # request_id -> trajectories received
        self.late = 0
        self.lc.subscribe(prefix + "TRAJECTORY", self._on_traj)
        self.lc.subscribe(prefix + "STATUS", self._on_status)
        self.prefix = prefix

    def _on_traj(self, channel, data):
        m = trajectory_t.decode(data)
        self.counts[m.request_id] += 1
        if m.request_id == self.waiting and self.reply is None:
            self.reply = (time.monotonic(), m)
        elif self.counts[m.request_id] == 1:
            self.late += 1  # first reply, but after its wait gave up

    def _on_status(self, channel, data):
        self.status = planner_status_t.decode(data)

    def publish(self, suffix, msg):
        self.lc.publish(self.prefix + suffix, msg.encode())

    def spin(self, until, timeout_s, alive=None):
        end = time.monotonic() + timeout_s
        while not until():
            left = end - time.monotonic()
            if left <= 0 or (alive is not None and not alive()):
                return until()
            r, _, _ = select.select([self.lc.fileno()], [], [], min(left, 0.02))
            if r:
                self.lc.handle()
        return True


# ---- the run -----------------------------------------------------------------------

def scene_files(args):
    files = []
    for fam in FAMILIES:
        d = os.path.join(args.scenes_root, f"solvable-{fam}")
        if not (os.path.isdir(d) and any(f.endswith(".problem") for f in os.listdir(d))):
            print(f"soak: generating {d}", file=sys.stderr)
            subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_scenes.py"), "solvable", fam,
                            "--count", "200", "--seed", "1", "--out", d,
                            "--planner", os.path.join(BIN, "uwmp-plan")], check=True)
        files += sorted(os.path.join(d, f) for f in os.listdir(d) if f.endswith(".problem"))
    files.append(os.path.join(ROOT, "tools", "scenes", "table1.problem"))
    return files


def percentile(values, p):
    if not values:
        return None
    v = sorted(values)
    return v[min(len(v) - 1, int(math.ceil(p / 100.0 * len(v))) - 1)]


class SoakProgress:
    """tools/progress.py's bar over the requests, with the running counts."""

    def __init__(self, total):
        self.bar = Progress(total, "soak", "req")
        self.done_n = 0

    def show(self, i, stats, force=False):
        self.bar.update(i - self.done_n, ok=stats["ok"], lost=stats["lost"], crashes=stats["crashes"],
                        violations=stats["violations"])
        self.done_n = i

    def done(self):
        self.bar.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--requests", type=int, default=10000, help="plan requests to send (default 10000)")
    ap.add_argument("--per-scene", type=int, default=1, help="requests per scene (default 1: a new scene each time)")
    ap.add_argument("--warmup", type=int, default=50, help="requests before the start RSS (default 50)")
    ap.add_argument("--seed", type=int, default=1, help="order of the scenes and the GA seeds (default 1)")
    ap.add_argument("--problem-seed", action="store_true",
                    help="plan with each problem's own seed (default: a random GA seed per request)")
    ap.add_argument("--deadline-ms", type=float, help="override the problems' deadline_ms (default theirs: 50)")
    ap.add_argument("--margin", type=float, default=1.0, help="seconds to wait beyond the deadline (default 1)")
    ap.add_argument("--interp-steps", type=int, default=8,
                    help="check the motion at k/N, k = 1..N-1, between waypoints (default 8; at least 5)")
    ap.add_argument("--rss-tolerance-kib", type=int, default=1024, help="end - start RSS allowed (default 1024)")
    ap.add_argument("--overrun-pct", type=float, default=10.0,
                    help="plan_us allowed beyond the deadline, in %% of it (default 10: the deadline is read at "
                         "points, README 'Time bound'; 0 = strict)")
    ap.add_argument("--status-hz", type=float, default=200.0,
                    help="daemon heartbeat; a new scene is waited for on it (default 200)")
    ap.add_argument("--lcm-url", default=DEFAULT_URL)
    ap.add_argument("--scenes-root", default=os.path.join(ROOT, "build", "scenes"))
    ap.add_argument("--json", default=os.path.join(ROOT, "build", "soak", "summary.json"))
    ap.add_argument("--fk-checks", type=int, default=20, help="random joint vectors compared with uwmp-arm fk")
    args = ap.parse_args()
    if args.requests < 1 or args.per_scene < 1 or args.interp_steps < 5 or args.warmup < 0:
        ap.error("--requests and --per-scene must be >= 1, --interp-steps >= 5, --warmup >= 0")
    for b in ("uwmpd", "uwmp-plan", "uwmp-arm"):
        if not os.access(os.path.join(BIN, b), os.X_OK):
            print(f"soak: {BIN}/{b} is missing: run `make`", file=sys.stderr)
            return 2

    rng = random.Random(args.seed)
    lower, upper = joint_limits()
    fk_err, fk_n = verify_fk(lower, upper, args.fk_checks, rng)
    if fk_err > 1e-6:
        print(f"soak: numpy FK differs from uwmp-arm fk by {fk_err:.3g} mm", file=sys.stderr)
        return 2
    print(f"soak: FK agrees with uwmp-arm fk on {fk_n} joint vectors x 2 base poses (max diff {fk_err:.2e} mm)",
          file=sys.stderr)

    files = scene_files(args)
    cache = {}

    def problem(path):
        if path not in cache:
            keys = load_problem(path, os.path.join(BIN, "uwmp-plan"))
            cache[path] = (keys, obstacles(keys))
        return cache[path][0]

    os.makedirs(os.path.dirname(args.json) or ".", exist_ok=True)
    log_dir = os.path.join(ROOT, "build", "soak")
    os.makedirs(log_dir, exist_ok=True)
    prefix = f"SOAK{os.getpid()}_"
    log_path = os.path.join(log_dir, f"uwmpd-{os.getpid()}.log")
    daemon = Daemon(args.lcm_url, prefix, args.status_hz, log_path)

    def on_signal(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGINT, on_signal)   # also when started in the background (SIG_IGN inherited)
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGHUP, on_signal)

    stats = collections.Counter(ok=0, lost=0, crashes=0, violations=0)
    statuses = collections.Counter()
    status_by_family = collections.defaultdict(collections.Counter)
    plan_us, plan_us_by_status, rtt_ms = [], collections.defaultdict(list), []
    overruns, over_deadline = [], []
    rss = []            # (requests done, kib)
    rss_start = rss_end = None
    worst = {"clearance_mm": math.inf}
    worst_motion = math.inf
    min_planner_clearance = math.inf
    tip_err_max = 0.0
    violations, problems, crash_log, scene_failures = [], [], [], []
    deadline_us_max = 0
    rc_final = None
    interrupted = False
    sent = 0
    t0 = time.monotonic()
    client = Client(args.lcm_url, prefix)
    progress = SoakProgress(args.requests)
    order = []
    scene_id = 0
    keys = path = None

    def start_daemon():
        daemon.start()
        client.status = None
        if not client.spin(lambda: client.status is not None, 5.0, daemon.alive):
            raise RuntimeError(f"no {prefix}STATUS from uwmpd (pid {daemon.pid}) within 5 s; see {log_path}")

    try:
        start_daemon()
        print(f"soak: uwmpd pid {daemon.pid} on {prefix}*, {len(files)} problem files, {args.requests} requests, "
              f"a new scene every {args.per_scene}; log {log_path}", file=sys.stderr)
        for i in range(args.requests):
            if i % args.per_scene == 0:
                if not order:
                    order = files[:]
                    rng.shuffle(order)
                path = order.pop()
                keys = problem(path)
                scene_id += 1
                client.publish("SCENE", make_scene(keys, scene_id))
                if not client.spin(lambda: client.status is not None and client.status.scene_id == scene_id,
                                   5.0, daemon.alive):
                    if daemon.alive():
                        scene_failures.append({"scene_id": scene_id, "file": path,
                                               "status_scene_id": client.status.scene_id if client.status else None})
            req = make_request(keys, 1000000 + i, scene_id, args.deadline_ms)
            if not args.problem_seed:
                req.seed = rng.randrange(1, 2 ** 31)
            deadline_us_max = max(deadline_us_max, req.deadline_us)
            client.waiting, client.reply = req.request_id, None
            t_send = time.monotonic()
            client.publish("PLAN_REQUEST", req)
            sent += 1
            got = client.spin(lambda: client.reply is not None, req.deadline_us / 1e6 + args.margin, daemon.alive)
            if not daemon.alive():
                rc = daemon.stop()
                stats["crashes"] += 1
                crash_log.append({"request": i, "request_id": req.request_id, "file": path, "seed": req.seed,
                                  "how": describe_rc(rc)})
                print(f"\nsoak: uwmpd died ({describe_rc(rc)}) at request {i} ({path}); restarting", file=sys.stderr)
                start_daemon()
                client.publish("SCENE", make_scene(keys, scene_id))
                client.spin(lambda: client.status is not None and client.status.scene_id == scene_id, 5.0,
                            daemon.alive)
            if not got:
                stats["lost"] += 1
                progress.show(i + 1, stats)
                continue
            t_reply, traj = client.reply
            client.waiting = None
            rtt_ms.append((t_reply - t_send) * 1000)
            name = STATUS_NAMES.get(traj.status, str(traj.status))
            fam = os.path.basename(os.path.dirname(path)).replace("solvable-", "") if "solvable-" in path else "table1"
            statuses[name] += 1
            status_by_family[fam][name] += 1
            plan_us.append(traj.plan_us)
            plan_us_by_status[name].append(traj.plan_us)
            if traj.plan_us > req.deadline_us:
                over_deadline.append(traj.plan_us)
            if traj.plan_us > req.deadline_us * (1 + args.overrun_pct / 100.0):
                overruns.append({"request_id": req.request_id, "plan_us": traj.plan_us, "file": path, "seed": req.seed,
                                 "deadline_us": req.deadline_us, "status": name})
            if traj.status == trajectory_t.OK:
                stats["ok"] += 1
                c = check_trajectory(traj, req, keys, lower, upper, args.interp_steps)
                min_planner_clearance = min(min_planner_clearance,
                                            min(w.clearance_mm for w in traj.waypoints) if traj.waypoints else math.inf)
                tip_err_max = max(tip_err_max, c["tip_err"])
                worst_motion = min(worst_motion, c["clear_motion"])
                here = min(c["clear_wp"], c["clear_motion"])
                if here < worst["clearance_mm"]:
                    worst = {"clearance_mm": here, "request_id": req.request_id, "file": path, "seed": req.seed}
                if c["hits"]:
                    stats["violations"] += 1
                    violations.append({"request_id": req.request_id, "file": path, "seed": req.seed,
                                       "deadline_us": req.deadline_us, "hits": c["hits"][:5],
                                       "postures": len(c["hits"])})
                if c["problems"]:
                    problems.append({"request_id": req.request_id, "file": path, "seed": req.seed,
                                     "problems": c["problems"]})
            if i + 1 == args.warmup or (args.warmup == 0 and i == 0):
                rss_start = daemon.rss_kib()
                rss.append((i + 1, rss_start))
            elif (i + 1) % 500 == 0:
                rss.append((i + 1, daemon.rss_kib()))
            progress.show(i + 1, stats)
        progress.show(args.requests, stats, force=True)
    except KeyboardInterrupt:
        interrupted = True
    except RuntimeError as e:
        print(f"\nsoak: {e}", file=sys.stderr)
        interrupted = True
    finally:
        progress.done()
        if daemon.alive() and not interrupted:
            # Late replies and the final counters, then the end RSS.
            client.waiting = None
            client.spin(lambda: False, 0.3)
            rss_end = daemon.rss_kib()
            rss.append((sent, rss_end))
            final_status = client.status
        else:
            final_status = client.status
        was_alive = daemon.alive()
        rc_final = daemon.stop()
        if not was_alive and rc_final is not None and not interrupted and not crash_log:
            stats["crashes"] += 1
            crash_log.append({"request": sent, "how": describe_rc(rc_final)})
    wall = time.monotonic() - t0

    # ---- the summary ----
    received = sum(1 for rid, n in client.counts.items() if 1000000 <= rid < 1000000 + sent)
    lost_final = sent - received
    duplicates = sum(n - 1 for n in client.counts.values() if n > 1)
    deadline_us = deadline_us_max
    max_plan = max(plan_us) if plan_us else None
    max_plan_ok = max(plan_us_by_status.get("OK", [0]) or [0])
    rss_growth = (rss_end - rss_start) if (rss_end is not None and rss_start is not None) else None
    targets = [
        ("crashes", stats["crashes"], "0", stats["crashes"] == 0),
        ("SIGTERM exit", describe_rc(rc_final), "exit 0", rc_final == 0),
        ("replies lost", f"{lost_final} (timed out {stats['lost']}, late {client.late})", "0", lost_final == 0 and stats["lost"] == 0),
        ("duplicate replies", duplicates, "0", duplicates == 0),
        ("scenes not taken", len(scene_failures), "0", not scene_failures),
        ("RSS start -> end (KiB)", f"{rss_start} -> {rss_end} ({'+' if (rss_growth or 0) >= 0 else ''}{rss_growth})",
         f"<= +{args.rss_tolerance_kib}", rss_growth is not None and rss_growth <= args.rss_tolerance_kib),
        ("max plan_us / deadline_us", f"{max_plan} / {deadline_us} (OK replies: {max_plan_ok})",
         f"<= deadline{' + %g %%' % args.overrun_pct if args.overrun_pct else ''}", not overruns),
        ("collision violations", f"{stats['violations']} of {stats['ok']} OK", "0", stats["violations"] == 0),
        ("trajectory problems", len(problems), "0", not problems),
    ]
    if interrupted:
        targets.append(("interrupted", f"after {sent} of {args.requests} requests", "no", False))
    ok_all = all(t[3] for t in targets)

    def fmt_c(v):
        return "n/a" if v is None or v == math.inf else f"{v:.2f} mm"

    lines = [f"uwmpd soak: {sent} requests over {scene_id} scenes ({len(files)} problem files), "
             f"wall {wall:.1f} s ({sent / wall if wall else 0:.0f} req/s)", ""]
    w = max(len(t[0]) for t in targets)
    lines.append(f"{'check':<{w}}  {'result':<46} {'target':<14} ")
    for name, val, tgt, good in targets:
        lines.append(f"{name:<{w}}  {str(val):<46} {tgt:<14} {'ok' if good else 'MISSED'}")
    lines += ["",
              "statuses: " + ", ".join(f"{k} {v} ({100.0 * v / max(1, sum(statuses.values())):.1f} %)"
                                       for k, v in statuses.most_common())]
    for fam in sorted(status_by_family):
        lines.append(f"  {fam:<8} " + ", ".join(f"{k} {v}" for k, v in status_by_family[fam].most_common()))
    for name in sorted(plan_us_by_status):
        v = plan_us_by_status[name]
        lines.append(f"plan_us {name:<12} n {len(v):5d}  median {percentile(v, 50):6d}  p99 {percentile(v, 99):6d}  "
                     f"max {max(v):6d}")
    if rtt_ms:
        lines.append(f"request -> reply ms   median {percentile(rtt_ms, 50):.2f}  p99 {percentile(rtt_ms, 99):.2f}  "
                     f"max {max(rtt_ms):.2f}")
    lines.append(f"plan_us over the deadline: {len(over_deadline)} replies" +
                 (f" (worst {max(over_deadline)} us, median {percentile(over_deadline, 50)} us)" if over_deadline else "") +
                 f"; over deadline + {args.overrun_pct:g} %: {len(overruns)}")
    lines.append(f"RSS samples (requests: KiB): " + ", ".join(f"{n}: {k}" for n, k in rss))
    lines.append(f"worst independent clearance {fmt_c(worst['clearance_mm'])} (between waypoints {fmt_c(worst_motion)}; "
                 f"planner's smallest waypoint clearance_mm {fmt_c(min_planner_clearance)}); "
                 f"|tip_mm - FK| max {tip_err_max:.2e} mm; {args.interp_steps - 1} postures between waypoints")
    if "file" in worst:
        lines.append(f"  worst at request {worst['request_id']} seed {worst['seed']}: {os.path.relpath(worst['file'], ROOT)}")
    if final_status is not None:
        s = final_status
        lines.append(f"daemon counters: requests {s.requests}, ok {s.replies_ok}, failed {s.replies_failed}, "
                     f"bad_messages {s.bad_messages}, deadline_misses {s.deadline_misses}, max_plan_us {s.max_plan_us}")
    for v in violations[:5]:
        lines.append(f"VIOLATION request {v['request_id']} seed {v['seed']} {os.path.relpath(v['file'], ROOT)}: "
                     f"{v['postures']} postures, first {v['hits'][0]}")
    for p in problems[:5]:
        lines.append(f"PROBLEM request {p['request_id']} seed {p['seed']} {os.path.relpath(p['file'], ROOT)}: "
                     + "; ".join(p["problems"]))
    for c in crash_log[:5]:
        lines.append(f"CRASH {c}")
    for s in scene_failures[:5]:
        lines.append(f"SCENE NOT TAKEN {s}")
    lines.append(f"result: {'every target met' if ok_all else 'TARGET MISSED'}")
    print("\n".join(lines), flush=True)
    print(f"soak: {sent} requests in {wall:.0f} s: ok {stats['ok']}, lost {stats['lost']}, crashes {stats['crashes']}, "
          f"violations {stats['violations']}; {'every target met' if ok_all else 'TARGET MISSED'}", file=sys.stderr)

    summary = {
        "requests": sent, "scenes": scene_id, "wall_s": wall, "crashes": stats["crashes"], "crash_log": crash_log,
        "sigterm_rc": rc_final, "lost": lost_final, "timed_out": stats["lost"], "late": client.late,
        "duplicates": duplicates, "rss_kib": rss, "rss_start_kib": rss_start, "rss_end_kib": rss_end,
        "deadline_us": deadline_us, "max_plan_us": max_plan, "over_deadline": len(over_deadline), "overruns": overruns[:100],
        "statuses": dict(statuses), "status_by_family": {k: dict(v) for k, v in status_by_family.items()},
        "ok": stats["ok"], "violations": violations, "problems": problems, "worst_clearance": worst,
        "worst_motion_clearance_mm": worst_motion, "interp_steps": args.interp_steps, "fk_max_diff_mm": fk_err,
        "scene_failures": scene_failures, "args": vars(args), "targets_met": ok_all,
    }
    def clean(o):
        if isinstance(o, float) and not math.isfinite(o):
            return None
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        return o
    with open(args.json, "w") as f:
        json.dump(clean(summary), f, indent=1, default=str)
        f.write("\n")
    if interrupted:
        return 130
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
