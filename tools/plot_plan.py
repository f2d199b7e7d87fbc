#!/usr/bin/env python3
"""Draw a uwmp plan: the paper's Fig. 11 (tip path and obstacle domains) and
Fig. 12 (arm postures along the path), for any problem file and plan.

  build/bin/uwmp-plan --json P.problem > plan.json
  build/venv/bin/python tools/plot_plan.py P.problem plan.json --out DIR
  build/bin/uwmp-plan --json P.problem | build/venv/bin/python tools/plot_plan.py P.problem -

Writes, for NAME (the problem file's name without .problem, or --name):
  DIR/NAME-fig11.png, .svg   obstacle cubes coloured by domain, start, goal and
                             the tip path through the cube centres, in Y-X,
                             Y-Z and 3-D
  DIR/NAME-fig12.png, .svg   every k-th posture: the four link vectors to scale
                             with their capsule radii (60, 50, 45, 40 mm), in
                             3-D, Y-X and Y-Z; below, joint angles, clearance
                             and drag against the waypoint
  DIR/NAME-timing.png, .svg  the timed motion (issue 16): joint speeds over time
                             against their limits (|q_j'| / vmax_j, the
                             trapezoids of include/uwmp/timing.h rebuilt here
                             from the joints, time_s and the limits), and the
                             drag force and moment on the
                             vehicle at the arm's base
  DIR/NAME-motion.gif        with --gif: the arm moving along the trajectory
and prints each path written, one a line.

Obstacle domains are computed here from the problem file, by the rules of
problem-format.md (a box marks every cube whose interior it overlaps, clipped
to the grid; explicit cubes add to that; domains are the 26-connected
components), numbered as uwmp-plan --summary numbers them.

Plan formats (--format; `auto` looks at the content):
  plan-json   the object `uwmp-plan --json` prints (problem-format.md)
  Waypoints without link_points_mm (e.g. from a recorded trajectory, whose
  waypoint_t carries joints only) get them from `uwmp-arm fk`; `joints` is
  read as `joints_rad`, and a numeric status as protocol.md's constant. A new
  input format (e.g. an LCM log of UWMP_TRAJECTORY, issue 6) is one function
  that returns a Plan, added to LOADERS.

Exit status 0 on success, 2 when an input is wrong (the message names the
file, the line or field, and what was expected), 1 when writing fails.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass, field

import uwmp_timing  # tools/uwmp_timing.py: the timed motion rebuilt from the waypoints

try:
    import numpy as np
    import matplotlib  # noqa: F401  (checked here, used through _mpl)
except ImportError as _e:
    # Run from the repository's venv when started with another Python.
    _root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "venv")
    _venv = os.path.join(_root, "bin", "python")
    if os.access(_venv, os.X_OK) and os.path.realpath(sys.prefix) != os.path.realpath(_root):
        os.execv(_venv, [_venv] + sys.argv)
    sys.exit(f"plot_plan: {_e.name} is missing: run it with build/venv/bin/python (`make venv` builds it)")

# Link radii (mm) of the PA-10 7C model, base->shoulder, shoulder->elbow,
# elbow->wrist, wrist->tip (docs/arm.md, link_radius_mm).
LINK_RADII_MM = (60.0, 50.0, 45.0, 40.0)
LINK_NAMES = ("base-shoulder", "shoulder-elbow", "elbow-wrist", "wrist-tip")
# Joint limits in degrees (docs/arm.md), for the joint-angle panel.
JOINT_LIMITS_DEG = (177, 91, 174, 137, 255, 165, 255)
# The PA-10 7C's joint speed and acceleration limits, for plans that do not
# carry the limits they were timed against (a trajectory_t over LCM).
JOINT_SPEED_RAD_S = uwmp_timing.PA10_SPEED_RAD_S
JOINT_ACCEL_RAD_S2 = uwmp_timing.PA10_ACCEL_RAD_S2
# protocol.md's trajectory_t status constants, for numeric statuses.
STATUS_NAMES = {0: "ok", 1: "bad_request", 2: "stale_scene", 3: "start_blocked",
                4: "goal_blocked", 5: "unreachable", 6: "no_path", 7: "no_posture",
                8: "deadline", 9: "internal"}


class InputError(Exception):
    """A wrong input: printed as `file:line: field: what` (line optional)."""

    def __init__(self, path, field_name, what, line=None):
        where = f"{path}:{line}" if line is not None else f"{path}"
        super().__init__(f"{where}: {field_name}: {what}")


# ---- the problem file ---------------------------------------------------------

@dataclass
class Problem:
    path: str
    name: str
    cube_mm: float = 10.0
    bounds_min: np.ndarray = None
    bounds_max: np.ndarray = None
    base_pose: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    boxes: list = field(default_factory=list)      # (min xyz, max xyz) mm
    cubes: list = field(default_factory=list)      # (i, j, k)
    start_mm: np.ndarray = None
    goal_mm: np.ndarray = None
    clearance_min_mm: float = 50.0
    link_clearance_min_mm: float = 10.0
    tip_speed_mps: float = 0.05

    def grid_range(self):
        """Index range [lo, hi] of the cubes whose interior overlaps bounds_mm."""
        c = self.cube_mm
        return (np.floor(self.bounds_min / c).astype(np.int64),
                (np.ceil(self.bounds_max / c) - 1).astype(np.int64))

    def cube_centre(self, ijk):
        return (np.asarray(ijk, dtype=float) + 0.5) * self.cube_mm


# Keys this tool reads, with their number of values; other keys are the
# planner's business (uwmp-plan --check validates a whole file).
_GEOMETRY_KEYS = {"cube_mm": 1, "bounds_mm": 6, "base_pose": 6, "box_mm": 6, "cube": 3,
                  "start_cube": 3, "start_mm": 3, "goal_cube": 3, "goal_mm": 3,
                  "clearance_min_mm": 1, "link_clearance_min_mm": 1, "tip_speed_mps": 1}
_INTEGER_KEYS = {"cube", "start_cube", "goal_cube"}


def load_problem(path, name=None):
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise InputError(path, "problem", f"cannot read: {e.strerror}")
    except UnicodeDecodeError:
        raise InputError(path, "problem", "not a text file")
    p = Problem(path=path, name=name or os.path.basename(path).removesuffix(".problem"))
    seen, version = {}, False
    for no, raw in enumerate(lines, 1):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        words = text.split()
        key, vals = words[0], words[1:]
        if not version:
            if key != "uwmp-problem" or vals != ["1"]:
                raise InputError(path, "uwmp-problem", "the first line must be `uwmp-problem 1`", no)
            version = True
            continue
        if key not in _GEOMETRY_KEYS:
            continue
        n = _GEOMETRY_KEYS[key]
        if len(vals) != n:
            raise InputError(path, key, f"expected {n} number{'s' if n > 1 else ''}, got {len(vals)}", no)
        try:
            if key in _INTEGER_KEYS:
                v = [int(x) for x in vals]
            else:
                v = [float(x) for x in vals]
                if not all(math.isfinite(x) for x in v):
                    raise ValueError
        except ValueError:
            kind = "integers" if key in _INTEGER_KEYS else "finite numbers"
            raise InputError(path, key, f"expected {kind}, got `{' '.join(vals)}`", no)
        if key not in ("box_mm", "cube"):
            if key in seen:
                raise InputError(path, key, f"repeated (first on line {seen[key]})", no)
            seen[key] = no
        if key == "cube_mm":
            if not v[0] > 0:
                raise InputError(path, key, "must be positive", no)
            p.cube_mm = v[0]
        elif key == "bounds_mm":
            p.bounds_min, p.bounds_max = np.array(v[:3]), np.array(v[3:])
            if not np.all(p.bounds_min < p.bounds_max):
                raise InputError(path, key, "min must be below max on every axis", no)
        elif key == "base_pose":
            p.base_pose = tuple(v)
        elif key == "box_mm":
            if not all(v[a] <= v[a + 3] for a in range(3)):
                raise InputError(path, key, "min must not exceed max", no)
            p.boxes.append((no, v))
        elif key == "cube":
            p.cubes.append((no, v))
        elif key == "clearance_min_mm":
            p.clearance_min_mm = v[0]
        elif key == "link_clearance_min_mm":
            p.link_clearance_min_mm = v[0]
        elif key == "tip_speed_mps":
            p.tip_speed_mps = v[0]
        else:
            setattr(p, key, v)
    if not version:
        raise InputError(path, "uwmp-problem", "empty file: no `uwmp-problem 1` line")
    if p.bounds_min is None:
        raise InputError(path, "bounds_mm", "missing (required)")
    for end in ("start", "goal"):
        cube, mm = getattr(p, f"{end}_cube", None), getattr(p, f"{end}_mm")
        if cube is not None and mm is not None:
            raise InputError(path, f"{end}_cube", f"conflicts with {end}_mm")
        if cube is not None:
            setattr(p, f"{end}_mm", p.cube_centre(cube))
        elif mm is not None:
            setattr(p, f"{end}_mm", np.asarray(mm, dtype=float))
        else:
            raise InputError(path, f"{end}_cube", f"missing (one of {end}_cube, {end}_mm is required)")
    lo, hi = p.grid_range()
    for no, c in p.cubes:
        if not all(lo[a] <= c[a] <= hi[a] for a in range(3)):
            raise InputError(path, "cube", f"({c[0]}, {c[1]}, {c[2]}) is outside the grid "
                             f"{tuple(lo)}..{tuple(hi)}", no)
    return p


# ---- obstacle cubes and domains -----------------------------------------------

def obstacle_cubes(p):
    """The obstacle cubes (n x 3 int64, sorted by z, y, x), marked as the core
    marks them: a box's range floor(min/c)..ceil(max/c)-1, clipped to the grid."""
    lo, hi = p.grid_range()
    parts = []
    for _, b in p.boxes:
        first = np.maximum(np.floor(np.array(b[:3]) / p.cube_mm).astype(np.int64), lo)
        last = np.minimum((np.ceil(np.array(b[3:]) / p.cube_mm) - 1).astype(np.int64), hi)
        if np.any(last < first):
            continue                      # wholly outside the grid: marks nothing
        axes = [np.arange(first[a], last[a] + 1) for a in range(3)]
        g = np.meshgrid(*axes, indexing="ij")
        parts.append(np.stack([x.ravel() for x in g], axis=1))
    if p.cubes:
        parts.append(np.array([c for _, c in p.cubes], dtype=np.int64))
    if not parts:
        return np.zeros((0, 3), dtype=np.int64)
    cubes = np.concatenate(parts)
    # Unique, in the core's scan order (z slowest, x fastest).
    keys = _linear_keys(cubes, lo, hi)
    _, first = np.unique(keys, return_index=True)
    return cubes[first]


def _linear_keys(cubes, lo, hi):
    dims = hi - lo + 3                     # one spare layer each side for neighbours
    rel = cubes - lo + 1
    return (rel[:, 2] * dims[1] + rel[:, 1]) * dims[0] + rel[:, 0]


def domains(cubes, p):
    """26-connected components of the obstacle cubes. Returns one label per
    cube, numbered like the core: domain 0 holds the first cube in z, y, x
    scan order, and so on. Vectorised hook-and-shortcut union on the
    neighbour pairs: O(n log n) per round, a few rounds."""
    n = len(cubes)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    lo, hi = p.grid_range()
    dims = hi - lo + 3
    keys = _linear_keys(cubes, lo, hi)
    order = np.argsort(keys)
    skeys = keys[order]
    us, vs = [], []
    for dz in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                off = (dz * dims[1] + dy) * dims[0] + dx
                if off <= 0:
                    continue                  # each pair once
                nk = keys + off
                pos = np.searchsorted(skeys, nk)
                pos = np.minimum(pos, n - 1)
                hit = skeys[pos] == nk
                us.append(np.nonzero(hit)[0])
                vs.append(order[pos[hit]])
    u, v = np.concatenate(us), np.concatenate(vs)
    label = np.arange(n)
    while True:
        lu, lv = label[u], label[v]
        m = np.minimum(lu, lv)
        new = label.copy()
        np.minimum.at(new, lu, m)             # hook the roots
        np.minimum.at(new, lv, m)
        while True:                           # shortcut to the roots
            jumped = new[new]
            if np.array_equal(jumped, new):
                break
            new = jumped
        if np.array_equal(new, label):
            break
        label = new
    # Number the components by their first cube in scan order (the cubes
    # come sorted by key from obstacle_cubes, but do not rely on it).
    first_key = np.full(n, np.iinfo(np.int64).max)
    np.minimum.at(first_key, label, keys)
    roots = np.unique(label)
    rank = np.empty(n, dtype=np.int64)
    rank[roots[np.argsort(first_key[roots])]] = np.arange(len(roots))
    return rank[label]


def point_box_distance(points, cubes, cube_mm, chunk=4096):
    """Distance (mm) from each point to the nearest obstacle cube's closed box."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    if len(cubes) == 0:
        return np.full(len(pts), np.inf)
    lo = cubes * cube_mm
    hi = lo + cube_mm
    out = np.empty(len(pts))
    step = max(1, chunk * 64 // max(1, len(cubes)))
    for s in range(0, len(pts), step):
        q = pts[s:s + step, None, :]
        g = np.maximum(np.maximum(lo[None] - q, q - hi[None]), 0.0)
        out[s:s + step] = np.sqrt((g * g).sum(axis=2)).min(axis=1)
    return out


# ---- plans ----------------------------------------------------------------------

@dataclass
class Plan:
    source: str
    status: str
    message: str = ""
    plan_us: float = None
    fallbacks: int = None
    backtracks: int = None
    generations_total: int = None
    ik_calls: int = None
    sweep_axis: str = "y"
    tip: np.ndarray = None          # n x 3 mm
    cubes: np.ndarray = None        # n x 3
    joints: np.ndarray = None       # n x 7 rad
    links: np.ndarray = None        # n x 5 x 3 mm
    clearance: np.ndarray = None    # n mm (smallest link surface clearance)
    drag_area: np.ndarray = None    # n m^2 (the paper's g3)
    drag_n: np.ndarray = None       # n N
    evaluation: np.ndarray = None   # n
    time_s: np.ndarray = None       # n s (timing.h), or None
    force: np.ndarray = None        # n x 3 N, drag on the vehicle at the arm's base
    moment: np.ndarray = None       # n x 3 N m
    vmax: tuple = JOINT_SPEED_RAD_S  # what the plan was timed against
    amax: tuple = JOINT_ACCEL_RAD_S2
    tip_speed_mps: float = None

    @property
    def n(self):
        return 0 if self.tip is None else len(self.tip)


def _read_text(path):
    try:
        if path == "-":
            return "<stdin>", sys.stdin.read()
        with open(path, encoding="utf-8") as f:
            return path, f.read()
    except OSError as e:
        raise InputError(path, "plan", f"cannot read: {e.strerror}")


def _array(src, name, wps, key, shape, required=True, aliases=()):
    vals = []
    for i, w in enumerate(wps):
        k = next((a for a in (key,) + aliases if a in w), None)
        if k is None:
            if required:
                raise InputError(src, f"waypoints[{i}].{key}", "missing")
            return None
        try:
            a = np.asarray(w[k], dtype=float)
        except (TypeError, ValueError):
            raise InputError(src, f"waypoints[{i}].{k}", "expected numbers")
        if a.shape != shape:
            raise InputError(src, f"waypoints[{i}].{k}", f"expected shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(src, f"waypoints[{i}].{k}", "not finite")
        vals.append(a)
    return np.array(vals).reshape((len(wps),) + shape)


def load_plan_json(src, text, problem, uwmp_arm):
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(src, "json", f"not JSON ({e.msg})", e.lineno)
    if not isinstance(d, dict):
        raise InputError(src, "json", "expected one JSON object")
    if "status" not in d:
        raise InputError(src, "status", "missing")
    status = d["status"]
    if isinstance(status, int):
        status = STATUS_NAMES.get(status, f"status {status}")
    wps = d.get("waypoints", [])
    if not isinstance(wps, list) or not all(isinstance(w, dict) for w in wps):
        raise InputError(src, "waypoints", "expected a list of objects")
    plan = Plan(source=src, status=str(status), message=str(d.get("message", "")),
                plan_us=d.get("plan_us"), fallbacks=d.get("fallbacks"),
                backtracks=d.get("backtracks"), generations_total=d.get("generations_total"),
                ik_calls=d.get("ik_calls"), sweep_axis=d.get("sweep_axis", "y"))
    if not wps:
        return plan
    plan.tip = _array(src, "tip", wps, "tip_mm", (3,))
    plan.joints = _array(src, "joints", wps, "joints_rad", (7,), aliases=("joints",))
    cubes = _array(src, "cube", wps, "cube", (3,), required=False)
    plan.cubes = cubes.astype(np.int64) if cubes is not None else \
        np.floor(plan.tip / problem.cube_mm).astype(np.int64)
    plan.links = _array(src, "links", wps, "link_points_mm", (5, 3), required=False)
    if plan.links is None:
        plan.links = fk_links(plan.joints, problem, uwmp_arm, src)
    n = len(wps)
    for attr, key in (("clearance", "clearance_mm"), ("drag_area", "drag_area_m2"),
                      ("drag_n", "drag_n"), ("evaluation", "evaluation")):
        a = _array(src, attr, wps, key, (), required=False)
        setattr(plan, attr, a if a is not None else np.full(n, np.nan))
    plan.time_s = _array(src, "time_s", wps, "time_s", (), required=False)
    plan.force = _array(src, "base_force_n", wps, "base_force_n", (3,), required=False)
    plan.moment = _array(src, "base_moment_nm", wps, "base_moment_nm", (3,), required=False)
    for attr, key in (("vmax", "max_velocity_rad_s"), ("amax", "max_acceleration_rad_s2")):
        if key in d:
            v = d[key]
            if not (isinstance(v, list) and len(v) == 7 and all(isinstance(x, (int, float)) and x > 0 for x in v)):
                raise InputError(src, key, "expected 7 numbers > 0")
            setattr(plan, attr, tuple(float(x) for x in v))
    plan.tip_speed_mps = d.get("tip_speed_mps", problem.tip_speed_mps)
    return plan


def fk_links(joints, problem, uwmp_arm, src):
    """Link points in W from the joints, through `uwmp-arm fk` (the model's
    one source), for inputs that carry joints only."""
    exe = uwmp_arm or shutil.which("uwmp-arm") or os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "build", "bin", "uwmp-arm")
    if not os.access(exe, os.X_OK):
        raise InputError(src, "link_points_mm", f"missing, and no uwmp-arm to compute them "
                         f"(looked for {exe}; give --uwmp-arm)")
    lines = "\n".join(" ".join(repr(float(q)) for q in row) for row in joints) + "\n"
    pose = " ".join(repr(float(x)) for x in problem.base_pose)
    r = subprocess.run([exe, "--base-pose", pose, "fk"], input=lines, capture_output=True, text=True)
    if r.returncode != 0:
        raise InputError(src, "joints_rad", f"uwmp-arm fk failed: {r.stderr.strip() or r.stdout.strip()}")
    out = [json.loads(l)["link_points_mm"] for l in r.stdout.splitlines() if l.strip()]
    return np.array(out, dtype=float)


def _sniff(text):
    s = text.lstrip()
    if s.startswith("{"):
        return "plan-json"
    raise ValueError


LOADERS = {"plan-json": load_plan_json}


def load_plan(path, fmt, problem, uwmp_arm):
    src, text = _read_text(path)
    if not text.strip():
        raise InputError(src, "plan", "empty (did uwmp-plan fail before printing JSON?)")
    if fmt == "auto":
        try:
            fmt = _sniff(text)
        except ValueError:
            raise InputError(src, "format", f"not recognised; expected one of {', '.join(LOADERS)}")
    return LOADERS[fmt](src, text, problem, uwmp_arm)


# ---- drawing ---------------------------------------------------------------------

AXIS = {"x": 0, "y": 1, "z": 2}
ARM_VIEW = (25, -120)     # elevation, azimuth of the 3-D posture views: the elbow arcs show


def _mpl():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import ListedColormap
    return matplotlib, plt, PolyCollection, ListedColormap


def domain_colours(nd):
    import matplotlib
    base = list(matplotlib.colormaps["tab10"].colors)
    # Skip the blue, green and red the path, start and goal use.
    base = [c for i, c in enumerate(base) if i not in (0, 2, 3)] + [base[0], base[2], base[3]]
    if nd > len(base):
        base = list(matplotlib.colormaps["tab20"].colors)
    return [base[i % len(base)] for i in range(max(nd, 1))]


class Scene:
    """The problem with its obstacle cubes, domains and the plan's extent."""

    def __init__(self, problem, plan):
        self.p, self.plan = problem, plan
        self.cubes = obstacle_cubes(problem)
        self.label = domains(self.cubes, problem)
        self.nd = int(self.label.max()) + 1 if len(self.label) else 0
        self.colours = domain_colours(self.nd)
        self.sizes = np.bincount(self.label, minlength=self.nd) if self.nd else np.zeros(0, int)

    def extent(self, with_arm):
        pts = [self.p.start_mm[None], self.p.goal_mm[None]]
        if self.plan.n:
            pts.append(self.plan.tip)
            if with_arm:
                pts.append(self.plan.links.reshape(-1, 3))
        if len(self.cubes) and not with_arm:    # Fig. 12 zooms on the arm
            c = self.p.cube_mm
            pts += [self.cubes.min(axis=0)[None] * c, (self.cubes.max(axis=0)[None] + 1) * c]
        pts = np.concatenate(pts)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        margin = max(80.0 if not with_arm else 90.0, 0.08 * float((hi - lo).max()))
        return lo - margin, hi + margin


def draw_obstacles_2d(ax, sc, h, v, alpha=0.9, zorder=2):
    """Obstacle cubes projected on the (h, v) plane, coloured by domain; where
    domains overlap in projection the one nearest the viewer is shown."""
    _, _, PolyCollection, ListedColormap = _mpl()
    if not len(sc.cubes):
        return
    c = sc.p.cube_mm
    depth_axis = 3 - h - v
    cell = sc.cubes[:, [h, v]]
    depth = sc.cubes[:, depth_axis]
    key = (cell[:, 0] - cell[:, 0].min()) * (int(np.ptp(cell[:, 1])) + 1) + (cell[:, 1] - cell[:, 1].min())
    order = np.lexsort((-depth, key))
    _, first = np.unique(key[order], return_index=True)
    pick = order[first]
    cells, labs = cell[pick], sc.label[pick]
    if len(cells) <= 20000:
        x0, y0 = cells[:, 0] * c, cells[:, 1] * c
        verts = np.stack([np.stack([x0, y0], 1), np.stack([x0 + c, y0], 1),
                          np.stack([x0 + c, y0 + c], 1), np.stack([x0, y0 + c], 1)], axis=1)
        cols = [sc.colours[l] for l in labs]
        ax.add_collection(PolyCollection(verts, facecolors=cols, edgecolors="k", linewidths=0.3,
                                         alpha=alpha, zorder=zorder))
    else:                                 # many cubes: one raster
        lo = cells.min(axis=0)
        shape = cells.max(axis=0) - lo + 1
        img = np.full((shape[1], shape[0]), np.nan)
        img[cells[:, 1] - lo[1], cells[:, 0] - lo[0]] = labs
        ax.imshow(img, origin="lower", interpolation="nearest", alpha=alpha, zorder=zorder,
                  extent=(lo[0] * c, (lo[0] + shape[0]) * c, lo[1] * c, (lo[1] + shape[1]) * c),
                  cmap=ListedColormap(sc.colours), vmin=-0.5, vmax=len(sc.colours) - 0.5)


def draw_obstacles_3d(ax, sc, alpha=0.85, crop=None):
    """Obstacle cubes as voxels coloured by domain (points when there are
    many); crop=(lo, hi) mm keeps those inside (3-D axes do not clip)."""
    c = sc.p.cube_mm
    cubes, labels = sc.cubes, sc.label
    if crop is not None and len(cubes):
        keep = np.all((cubes + 1) * c > crop[0], axis=1) & np.all(cubes * c < crop[1], axis=1)
        cubes, labels = cubes[keep], labels[keep]
    if not len(cubes):
        return
    lo, hi = cubes.min(axis=0), cubes.max(axis=0)
    shape = hi - lo + 1
    if len(cubes) <= 4000 and int(np.prod(shape)) <= 400000:
        filled = np.zeros(shape, dtype=bool)
        rel = cubes - lo
        filled[rel[:, 0], rel[:, 1], rel[:, 2]] = True
        face = np.empty(shape, dtype=object)
        for (i, j, k), l in zip(rel, labels):
            face[i, j, k] = sc.colours[l]
        edges = np.meshgrid(*[np.arange(lo[a], hi[a] + 2) * c for a in range(3)], indexing="ij")
        ax.voxels(*edges, filled, facecolors=face, edgecolor=(0, 0, 0, 0.35), linewidth=0.2,
                  alpha=alpha)
    else:                                 # many cubes: the outer ones as points
        pts, labs = cubes, labels
        if len(pts) > 30000:
            sel = np.linspace(0, len(pts) - 1, 30000).astype(int)
            pts, labs = pts[sel], labs[sel]
        cols = np.array(sc.colours)[labs]
        ax.scatter(*((pts + 0.5) * c).T, c=cols, s=2, marker="s", depthshade=True)


def _domain_handles(sc):
    from matplotlib.patches import Patch
    hs = [Patch(facecolor=sc.colours[d], edgecolor="k", linewidth=0.4,
                label=f"domain {d} ({sc.sizes[d]} cubes)") for d in range(min(sc.nd, 8))]
    if sc.nd > 8:
        hs.append(Patch(facecolor="none", edgecolor="none", label=f"... {sc.nd - 8} more domains"))
    return hs


def _ends(ax, sc, h=None, v=None, ax3d=False):
    s, g = sc.p.start_mm, sc.p.goal_mm
    if ax3d:
        ax.scatter(*s, s=70, c="tab:green", marker="o", edgecolors="k", zorder=6, depthshade=False)
        ax.scatter(*g, s=130, c="tab:red", marker="*", edgecolors="k", zorder=6, depthshade=False)
    else:
        ax.plot(s[h], s[v], "o", ms=8, mfc="tab:green", mec="k", zorder=6, label="start")
        ax.plot(g[h], g[v], "*", ms=13, mfc="tab:red", mec="k", zorder=6, label="goal")


def _set_2d(ax, lo, hi, h, v):
    names = "XYZ"
    ax.set_xlim(lo[h], hi[h])
    ax.set_ylim(lo[v], hi[v])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{names[h]} [mm]")
    ax.set_ylabel(f"{names[v]} [mm]")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title(f"{names[h]}-{names[v]}", fontsize=10)


def _set_3d(ax, lo, hi, zoom=1.0, view=(22, -35)):
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo), zoom=zoom)
    ax.set_xlabel("X [mm]")
    ax.set_ylabel("Y [mm]")
    ax.set_zlabel("Z [mm]")
    ax.tick_params(labelsize=7)
    ax.view_init(elev=view[0], azim=view[1])


def _title(sc):
    pl = sc.plan
    bits = [f"{sc.p.name}", f"status {pl.status}"]
    if pl.plan_us is not None:
        bits.append(f"plan {pl.plan_us / 1000:.2f} ms")
    bits.append(f"{pl.n} waypoints")
    if pl.fallbacks is not None:
        bits.append(f"{pl.fallbacks} fallbacks")
    if pl.backtracks is not None:
        bits.append(f"{pl.backtracks} backtracks")
    if pl.generations_total is not None:
        bits.append(f"{pl.generations_total} GA generations")
    t = " · ".join(bits)
    if pl.message:
        t += f"\n{pl.message}"
    return t


def outer_cubes(cubes, p):
    """The obstacle cubes with a 6-neighbour that is not an obstacle: the
    nearest point of the obstacles to any free point lies on one of them."""
    if not len(cubes):
        return cubes
    lo, hi = p.grid_range()
    keys = _linear_keys(cubes, lo, hi)
    skeys = np.sort(keys)
    dims = hi - lo + 3
    inner = np.ones(len(cubes), dtype=bool)
    for off in (1, -1, dims[0], -dims[0], dims[0] * dims[1], -dims[0] * dims[1]):
        pos = np.minimum(np.searchsorted(skeys, keys + off), len(skeys) - 1)
        inner &= skeys[pos] == keys + off
    return cubes[~inner]


# The link clearance is recomputed here by sampling each link vector every
# SAMPLE_MM (distance is 1-Lipschitz: at most SAMPLE_MM/2 high), against the
# outer cubes that a coarse pass leaves as candidates.
SAMPLE_MM = 2.0
COARSE_MM = 40.0


def _segment_distance(p0, p1, cubes, cube_mm):
    L = float(np.linalg.norm(p1 - p0))
    t = np.linspace(0.0, 1.0, max(2, int(math.ceil(L / COARSE_MM)) + 1))[:, None]
    upper = point_box_distance(p0 + (p1 - p0) * t, cubes, cube_mm).min()
    # A cube nearer than `upper` to the segment is nearer than that to its box.
    lo_b, hi_b = np.minimum(p0, p1), np.maximum(p0, p1)
    clo = cubes * cube_mm
    g = np.maximum(np.maximum(clo - hi_b, lo_b - (clo + cube_mm)), 0.0)
    near = cubes[np.sqrt((g * g).sum(axis=1)) <= upper + 1e-9]
    t = np.linspace(0.0, 1.0, max(2, int(math.ceil(L / SAMPLE_MM)) + 1))[:, None]
    return point_box_distance(p0 + (p1 - p0) * t, near, cube_mm).min()


def link_clearance(sc):
    """Smallest capsule-surface clearance per waypoint (n), or None."""
    pl = sc.plan
    outer = outer_cubes(sc.cubes, sc.p)
    if not pl.n or not len(outer):
        return None
    return np.array([min(_segment_distance(L[m], L[m + 1], outer, sc.p.cube_mm) - LINK_RADII_MM[m]
                         for m in range(4)) for L in pl.links])


def path_stats(sc):
    pl, p = sc.plan, sc.p
    out = {"straight_mm": float(np.linalg.norm(p.goal_mm - p.start_mm))}
    if pl.n:
        out["length_mm"] = float(np.linalg.norm(np.diff(pl.tip, axis=0), axis=1).sum())
        out["tip_clearance_mm"] = point_box_distance(pl.tip, outer_cubes(sc.cubes, p), p.cube_mm)
    return out


def fig11(sc, plt):
    lo, hi = sc.extent(with_arm=False)
    pl = sc.plan
    st = path_stats(sc)
    # Width of the projections' column from their aspect, so nothing is wasted.
    span = hi - lo
    w_in = 7.0
    h_yx, h_yz = w_in * span[0] / span[1], w_in * span[2] / span[1]
    fig = plt.figure(figsize=(w_in + 7.5, max(h_yx + h_yz + 2.2, 6.5)))
    gs = fig.add_gridspec(2, 2, width_ratios=[w_in, 7.0], height_ratios=[h_yx, h_yz],
                          wspace=0.08, hspace=0.18, left=0.06, right=0.98, top=0.86, bottom=0.16)
    ax_top = None
    for row, (h, v) in enumerate(((1, 0), (1, 2))):
        ax = fig.add_subplot(gs[row, 0], sharex=ax_top)
        ax_top = ax_top or ax
        draw_obstacles_2d(ax, sc, h, v)
        ax.plot([sc.p.start_mm[h], sc.p.goal_mm[h]], [sc.p.start_mm[v], sc.p.goal_mm[v]], ls=":",
                c="0.45", lw=1.2, label=f"straight line ({st['straight_mm']:.0f} mm)", zorder=3)
        if pl.n:
            ax.plot(pl.tip[:, h], pl.tip[:, v], "-", c="tab:blue", lw=1.8, zorder=4,
                    label=f"tip path, {pl.n} cube centres ({st['length_mm']:.0f} mm)")
            ax.plot(pl.tip[:, h], pl.tip[:, v], ".", c="tab:blue", ms=4, zorder=4)
        _ends(ax, sc, h, v)
        _set_2d(ax, lo, hi, h, v)
        if row == 0:
            ax.set_xlabel("")
            handles, _ = ax.get_legend_handles_labels()
    ax = fig.add_subplot(gs[:, 1], projection="3d")
    draw_obstacles_3d(ax, sc)
    ax.plot(*np.stack([sc.p.start_mm, sc.p.goal_mm]).T, ls=":", c="0.45", lw=1.2)
    if pl.n:
        ax.plot(*pl.tip.T, "-", c="tab:blue", lw=2.0)
        ax.scatter(*pl.tip.T, c="tab:blue", s=5, depthshade=False)
    _ends(ax, sc, ax3d=True)
    _set_3d(ax, lo, hi, zoom=0.92)
    ax.set_title("3-D", fontsize=10)
    fig.legend(handles=handles + _domain_handles(sc), loc="lower center", ncol=4, fontsize=9,
               frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle("Fig. 11 — tip path and obstacle domains\n" + _title(sc), fontsize=11)
    return fig


def posture_indices(n, every):
    if n == 0:
        return []
    if every <= 0:
        every = max(1, round((n - 1) / 8))
    idx = list(range(0, n, every))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    return idx


def _capsule_outline(p0, p1, r, steps=16):
    """The outline of a capsule's projection: a 2-D stadium around p0-p1."""
    d = p1 - p0
    L = float(np.hypot(*d))
    ang = math.atan2(d[1], d[0]) if L > 1e-9 else 0.0
    a1 = np.linspace(ang + math.pi / 2, ang + 3 * math.pi / 2, steps)
    a2 = np.linspace(ang - math.pi / 2, ang + math.pi / 2, steps)
    arc0 = p0 + r * np.stack([np.cos(a1), np.sin(a1)], 1)
    arc1 = p1 + r * np.stack([np.cos(a2), np.sin(a2)], 1)
    return np.concatenate([arc0, arc1])


def draw_arm_2d(ax, links, h, v, colour, lw=1.2, fill_alpha=0.10, label=None, first_link=True):
    """Link vectors projected on (h, v), each inside the outline of its
    capsule's projection (radius to scale)."""
    from matplotlib.patches import Polygon
    pts = links[:, [h, v]]
    ms = range(len(pts) - 1) if first_link else range(1, len(pts) - 1)
    for m in ms:
        poly = _capsule_outline(pts[m], pts[m + 1], LINK_RADII_MM[m])
        ax.add_patch(Polygon(poly, closed=True, facecolor=(*colour[:3], fill_alpha),
                             edgecolor=colour, lw=0.7, zorder=3))
    pts = pts[ms[0]:]
    ax.plot(pts[:, 0], pts[:, 1], "-o", c=colour, lw=lw, ms=2.5, zorder=4, label=label)


def _cylinder(p0, p1, r, n=14):
    d = p1 - p0
    L = np.linalg.norm(d)
    if L < 1e-9:
        return None
    e = d / L
    a = np.array([1.0, 0, 0]) if abs(e[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(e, a)
    u /= np.linalg.norm(u)
    w = np.cross(e, u)
    t = np.linspace(0, 2 * math.pi, n)
    ring = r * (np.outer(np.cos(t), u) + np.outer(np.sin(t), w))
    X = np.stack([p0 + ring, p1 + ring])
    return X[..., 0], X[..., 1], X[..., 2]


def draw_arm_3d(ax, links, colour, alpha=0.22, surfaces=True, lw=1.5, first_link=True):
    """Link vectors m as lines, with their capsules' cylinders (radius to scale)."""
    ms = range(4) if first_link else range(1, 4)
    if len(links) == 2:
        ms = range(1)
    if surfaces:
        for m in ms:
            cyl = _cylinder(links[m], links[m + 1], LINK_RADII_MM[m])
            if cyl is not None:
                ax.plot_surface(*cyl, color=colour, alpha=alpha, linewidth=0, shade=True)
    pts = links[ms[0]:ms[-1] + 2]
    ax.plot(*pts.T, "-o", c=colour, lw=lw, ms=2.5)


def _posture_cmap():
    import matplotlib
    from matplotlib.colors import ListedColormap
    return ListedColormap(matplotlib.colormaps["plasma"](np.linspace(0.0, 0.85, 256)))


def _posture_colours(idx, n):
    cmap = _posture_cmap()
    return [cmap(i / max(1, n - 1)) for i in idx]


def fig12(sc, plt, every):
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    pl = sc.plan
    lo, hi = sc.extent(with_arm=True)
    idx = posture_indices(pl.n, every)
    cols = _posture_colours(idx, pl.n)
    span = hi - lo
    w_in = 7.2
    h_yx, h_yz = w_in * span[0] / span[1], w_in * span[2] / span[1]
    top_h, bot_h = h_yx + h_yz + 0.6, 6.4
    fig = plt.figure(figsize=(16, top_h + bot_h + 1.3))
    gs = fig.add_gridspec(2, 1, height_ratios=[top_h, bot_h], hspace=0.12,
                          left=0.06, right=0.93, top=1 - 0.9 / (top_h + bot_h + 1.3), bottom=0.04)
    top = gs[0].subgridspec(2, 2, width_ratios=[8.0, w_in], height_ratios=[h_yx, h_yz],
                            wspace=0.06, hspace=0.14)
    bot = gs[1].subgridspec(3, 1, hspace=0.10)

    ax3d = ax = fig.add_subplot(top[:, 0], projection="3d")
    draw_obstacles_3d(ax, sc, crop=(lo, hi))
    if pl.n:
        ax.plot(*pl.tip.T, "-", c="tab:blue", lw=1.5)
        draw_arm_3d(ax, pl.links[0][:2], (0.5, 0.5, 0.5, 1.0))   # the base link never moves
    for i, c in zip(idx, cols):
        draw_arm_3d(ax, pl.links[i], c, first_link=False)
    _ends(ax, sc, ax3d=True)
    _set_3d(ax, lo, hi, zoom=1.0, view=ARM_VIEW)
    ax.set_title("3-D (the same postures as the projections)", fontsize=10)

    first = None
    for row, (h, v) in enumerate(((1, 0), (1, 2))):
        ax = fig.add_subplot(top[row, 1], sharex=first)
        first = first or ax
        for i, c in zip(idx, cols):
            draw_arm_2d(ax, pl.links[i], h, v, c, first_link=False)
        if pl.n:
            draw_arm_2d(ax, pl.links[0][:2], h, v, (0.5, 0.5, 0.5, 1.0))   # the base link never moves
        draw_obstacles_2d(ax, sc, h, v, alpha=1.0, zorder=5)
        if pl.n:
            ax.plot(pl.tip[:, h], pl.tip[:, v], "-", c="tab:blue", lw=1.4, zorder=6, label="tip path")
        _ends(ax, sc, h, v)
        _set_2d(ax, lo, hi, h, v)
        if row == 0:
            ax.set_xlabel("")
            ax.tick_params(labelbottom=False)
            handles, _ = ax.get_legend_handles_labels()
            ax3d.legend(handles=handles + _domain_handles(sc), fontsize=7, loc="lower left",
                        framealpha=0.9)
    cmap = _posture_cmap()
    cb = fig.colorbar(ScalarMappable(norm=Normalize(0, max(1, pl.n - 1)), cmap=cmap),
                      ax=fig.axes[-2:], fraction=0.03, pad=0.02, ticks=idx)
    cb.set_label("posture at waypoint (capsules: link radii 60/50/45/40 mm, to scale)", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    if pl.n:
        _series(fig, bot, sc, idx, cols)
    fig.suptitle("Fig. 12 — arm postures along the path\n" + _title(sc), fontsize=11)
    return fig


def _series(fig, bot, sc, idx, cols):
    import matplotlib
    pl = sc.plan
    w = np.arange(pl.n)
    st = path_stats(sc)
    axes = [fig.add_subplot(bot[r]) for r in range(3)]
    for a in axes[1:]:
        a.sharex(axes[0])
    jc = matplotlib.colormaps["tab10"].colors
    qd = np.degrees(pl.joints)
    for j in range(7):
        axes[0].plot(w, qd[:, j], "-", c=jc[j], lw=1.4, label=f"q{j + 1} (±{JOINT_LIMITS_DEG[j]}°)")
    axes[0].set_ylabel("joint angle [deg]")
    axes[0].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.005, 0.5), frameon=False)

    ax = axes[1]
    ax.plot(w, pl.clearance, "-o", c="tab:purple", ms=2.5, lw=1.4, label="arm, as planned (nearest link surface)")
    exact = link_clearance(sc)
    if exact is not None:
        ax.plot(w, exact, "--", c="k", lw=0.9, label=f"arm, recomputed here (±{SAMPLE_MM / 2:g} mm)")
    ax.plot(w, st["tip_clearance_mm"], "-", c="tab:blue", lw=1.2, label="tip point")
    ax.axhline(sc.p.clearance_min_mm, c="tab:blue", ls="--", lw=0.8,
               label=f"tip minimum ({sc.p.clearance_min_mm:g} mm)")
    ax.axhline(sc.p.link_clearance_min_mm, c="tab:purple", ls="--", lw=0.8,
               label=f"link minimum ({sc.p.link_clearance_min_mm:g} mm)")
    ax.axhline(0, c="k", lw=0.8)
    k = int(np.nanargmin(pl.clearance)) if np.any(np.isfinite(pl.clearance)) else None
    if k is not None:
        ax.annotate(f"min {pl.clearance[k]:.1f} mm @ {k}", (k, pl.clearance[k]), xytext=(8, 14),
                    textcoords="offset points", fontsize=7, arrowprops=dict(arrowstyle="-", lw=0.6))
    ax.set_ylabel("clearance [mm]")
    ax.set_ylim(bottom=min(-5, np.nanmin(pl.clearance) - 5) if k is not None else -5)
    ax.legend(fontsize=7, loc="upper right", ncol=2)

    ax = axes[2]
    ax.plot(w, pl.drag_area, "-o", c="tab:brown", ms=2.5, lw=1.4, label="projected area g3 [m²]")
    ax.set_ylabel("g3 area [m²]", color="tab:brown")
    ax2 = ax.twinx()
    ax2.plot(w, pl.drag_n, "-", c="tab:cyan", lw=1.2, label="drag force [N]")
    ax2.set_ylabel("drag [N]", color="tab:cyan")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    ax.set_xlabel("waypoint")
    for a in axes:
        a.grid(True, lw=0.3, alpha=0.5)
        for i, c in zip(idx, cols):
            a.axvline(i, c=c, lw=0.8, alpha=0.5, zorder=0)
        a.set_xlim(-0.5, pl.n - 0.5)
    for a in axes[:2]:
        a.tick_params(labelbottom=False)
    # The sweep coordinate on top, when the tip steps one plane a waypoint.
    s = pl.tip[:, AXIS.get(pl.sweep_axis, 1)]
    d = np.diff(s)
    if pl.n > 1 and np.allclose(d, d[0]) and d[0] != 0:
        s0, step = s[0], d[0]
        top = axes[0].secondary_xaxis("top", functions=(lambda x: s0 + step * x, lambda y: (y - s0) / step))
        top.set_xlabel(f"tip {pl.sweep_axis.upper()} [mm]", fontsize=8, labelpad=2)
        top.tick_params(labelsize=7)


# ---- the timed motion (issue 16) ----------------------------------------------

def timed_motion(pl, per_segment=48):
    """Times and joint velocities sampled over the whole motion from the
    waypoints' joints and time_s and the joint limits, and per segment
    whether its time is feasible within the limits."""
    ts, qds, feasible = [], [], []
    for i in range(pl.n - 1):
        q0, q1 = pl.joints[i], pl.joints[i + 1]
        T, ta, v, a, ok = uwmp_timing.segment_profile(q0, q1, float(pl.time_s[i + 1] - pl.time_s[i]),
                                                      pl.vmax, pl.amax)
        feasible.append(ok)
        tau = np.linspace(0.0, T, per_segment + 1)
        rate = np.where(tau < ta, a * tau, np.where(tau <= T - ta, v, a * (T - tau)))
        ts.append(pl.time_s[i] + tau)
        qds.append(rate[:, None] * (q1 - q0)[None, :])
    if not ts:
        return np.zeros(1), np.zeros((1, 7)), np.zeros(0, dtype=bool)
    return np.concatenate(ts), np.concatenate(qds), np.asarray(feasible)


def figtiming(sc, plt):
    import matplotlib
    pl = sc.plan
    fig, axes = plt.subplots(2, 1, figsize=(14, 8.5), sharex=True,
                             gridspec_kw=dict(hspace=0.08, left=0.07, right=0.86, top=0.9, bottom=0.08))
    t, qd, feasible = timed_motion(pl)
    if not feasible.all():
        bad = [int(i) for i in np.flatnonzero(~feasible)]
        print(f"plot_plan: {pl.source}: segments {bad[:8]}{'...' if len(bad) > 8 else ''} are faster than the "
              f"joint limits allow (timed with other limits?)", file=sys.stderr)
    jc = matplotlib.colormaps["tab10"].colors
    ax = axes[0]
    ratio = np.abs(qd) / np.asarray(pl.vmax)[None, :]
    for j in range(7):
        ax.plot(t, ratio[:, j], "-", c=jc[j], lw=1.1,
                label=f"q{j + 1}: peak {np.max(np.abs(qd[:, j])):.3f} of {pl.vmax[j]:.3g} rad/s")
    ax.axhline(1.0, c="k", ls="--", lw=0.9, label="the limit")
    ax.set_ylabel("|joint speed| / its limit")
    ax.set_ylim(0, max(1.05, float(ratio.max()) * 1.05))
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.005, 0.5), frameon=False)
    ax.set_title("rest to rest per straight joint segment (trapezoid, include/uwmp/timing.h); "
                 f"tip at {pl.tip_speed_mps:g} m/s where the limits allow", fontsize=9)

    ax = axes[1]
    if pl.force is not None and pl.moment is not None:
        f = np.linalg.norm(pl.force, axis=1)
        m = np.linalg.norm(pl.moment, axis=1)
        for k, name in enumerate("xyz"):
            ax.step(pl.time_s, pl.force[:, k], where="pre", lw=0.9, label=f"F{name}")
        ax.step(pl.time_s, f, where="pre", c="k", lw=1.4, label=f"|F| (peak {f.max():.3g} N)")
        ax.set_ylabel("drag force on the vehicle [N]")
        ax2 = ax.twinx()
        ax2.step(pl.time_s, m, where="pre", c="tab:red", ls="--", lw=1.2, label=f"|M| (peak {m.max():.3g} N m)")
        ax2.set_ylabel("moment about the arm's base [N m]", color="tab:red")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="center left", bbox_to_anchor=(1.06, 0.5), frameon=False)
        ax.set_title("each segment: the wrench at its instant of largest |F| (W axes, about the arm's base)",
                     fontsize=9)
    else:
        ax.text(0.5, 0.5, "the plan carries no base_force_n / base_moment_nm", ha="center",
                transform=ax.transAxes)
    ax.set_xlabel("time [s]")
    for a in axes:
        a.grid(True, lw=0.3, alpha=0.5)
    fig.suptitle(f"The timed motion — duration {pl.time_s[-1]:.2f} s\n" + _title(sc), fontsize=11)
    return fig


def motion_gif(sc, plt, path, fps):
    from matplotlib.animation import FuncAnimation, PillowWriter
    pl = sc.plan
    lo, hi = sc.extent(with_arm=True)
    fig = plt.figure(figsize=(10, 4.8), dpi=80)
    fig.subplots_adjust(left=0.0, right=0.98, top=0.9, bottom=0.1, wspace=0.05)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    draw_obstacles_3d(ax3, sc, crop=(lo, hi))
    ax3.plot(*pl.tip.T, "-", c="tab:blue", lw=1)
    _set_3d(ax3, lo, hi, view=ARM_VIEW)
    draw_obstacles_2d(ax2, sc, 1, 2)
    ax2.plot(pl.tip[:, 1], pl.tip[:, 2], "-", c="tab:blue", lw=1)
    _set_2d(ax2, lo, hi, 1, 2)
    _ends(ax3, sc, ax3d=True)
    _ends(ax2, sc, 1, 2)
    title = fig.suptitle("", fontsize=10)
    dyn = []

    def frame(i):
        for a in dyn:
            a.remove()
        dyn.clear()
        L = pl.links[i]
        for m in range(4):
            cyl = _cylinder(L[m], L[m + 1], LINK_RADII_MM[m], n=10)
            if cyl is not None:
                dyn.append(ax3.plot_surface(*cyl, color="tab:orange", alpha=0.35, linewidth=0))
        dyn.extend(ax3.plot(*L.T, "-o", c="tab:orange", lw=1.5, ms=2))
        from matplotlib.patches import Polygon
        pts = L[:, [1, 2]]
        for m in range(4):
            dyn.append(ax2.add_patch(Polygon(_capsule_outline(pts[m], pts[m + 1], LINK_RADII_MM[m]),
                                             facecolor=(1, 0.5, 0, 0.15), edgecolor="tab:orange", lw=0.8)))
        dyn.extend(ax2.plot(pts[:, 0], pts[:, 1], "-o", c="tab:orange", lw=1.5, ms=2))
        x, y, z = pl.tip[i]
        title.set_text(f"{sc.p.name} · waypoint {i} of 0..{pl.n - 1} · tip ({x:.0f}, {y:.0f}, {z:.0f}) mm"
                       f" · arm clearance {pl.clearance[i]:.1f} mm")
        return dyn

    anim = FuncAnimation(fig, frame, frames=pl.n, blit=False)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)


def summary_line(sc):
    pl = sc.plan
    bits = [f"{sc.p.name}: {pl.status}", f"{pl.n} waypoints"]
    if pl.n:
        st = path_stats(sc)
        bits.append(f"tip path {st['length_mm']:.0f} mm (straight line {st['straight_mm']:.0f} mm)")
        bits.append(f"arm clearance min {np.nanmin(pl.clearance):.1f} mm")
    if pl.fallbacks is not None:
        bits.append(f"{pl.fallbacks} fallbacks")
    if pl.plan_us is not None:
        bits.append(f"plan {pl.plan_us / 1000:.2f} ms")
    return ", ".join(bits)


def print_domains(p):
    cubes = obstacle_cubes(p)
    label = domains(cubes, p)
    nd = int(label.max()) + 1 if len(label) else 0
    print(f"obstacles    {len(cubes)} cubes in {nd} domain{'' if nd == 1 else 's'}")
    for d in range(nd):
        c = cubes[label == d]
        lo, hi = c.min(axis=0), c.max(axis=0)
        print(f"  domain {d:<3d} {len(c):5d} cubes, x {lo[0]}..{hi[0]}, y {lo[1]}..{hi[1]}, z {lo[2]}..{hi[2]}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("problem", help="the problem file (.problem) the plan was made for")
    ap.add_argument("plan", nargs="?", default="-", help="the plan: a file, or - for stdin (default)")
    ap.add_argument("--out", default="build/plots", help="output directory (default build/plots)")
    ap.add_argument("--name", help="file name stem and title (default: the problem file's name)")
    ap.add_argument("--format", default="auto", choices=["auto"] + list(LOADERS),
                    help="plan format (default auto)")
    ap.add_argument("--every", type=int, default=0,
                    help="draw every k-th posture in Fig. 12 (default: about 8 postures; first and last always)")
    ap.add_argument("--types", default="png,svg", help="image types, comma-separated (default png,svg)")
    ap.add_argument("--dpi", type=int, default=110, help="PNG resolution (default 110)")
    ap.add_argument("--palette", action="store_true",
                    help="write PNGs with a 256-colour palette (about 3x smaller; for committed images)")
    ap.add_argument("--gif", action="store_true", help="also write NAME-motion.gif, the arm along the trajectory")
    ap.add_argument("--fps", type=int, default=8, help="GIF frame rate (default 8)")
    ap.add_argument("--domains", action="store_true",
                    help="only print the obstacle domains as `uwmp-plan --summary` does, then exit (no plan read)")
    ap.add_argument("--uwmp-arm", help="uwmp-arm program, for plans without link points "
                    "(default: on PATH, else build/bin/uwmp-arm)")
    args = ap.parse_args(argv)
    types = [t.strip().lower() for t in args.types.split(",") if t.strip()]
    bad = [t for t in types if t not in ("png", "svg", "pdf")]
    if bad or not types:
        ap.error(f"--types: expected png, svg or pdf, got {','.join(bad) or 'nothing'}")
    try:
        problem = load_problem(args.problem, args.name)
        if args.domains:
            print_domains(problem)
            return 0
        plan = load_plan(args.plan, args.format, problem, args.uwmp_arm)
    except InputError as e:
        print(f"plot_plan: {e}", file=sys.stderr)
        return 2
    _, plt, _, _ = _mpl()
    sc = Scene(problem, plan)
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        print(f"plot_plan: {args.out}: cannot create: {e.strerror}", file=sys.stderr)
        return 1
    written = []
    figs = [("fig11", fig11(sc, plt))]
    if plan.n:
        figs.append(("fig12", fig12(sc, plt, args.every)))
        if plan.time_s is not None:
            figs.append(("timing", figtiming(sc, plt)))
    else:
        print(f"plot_plan: {plan.source}: waypoints: none (status {plan.status}); Fig. 12 not drawn",
              file=sys.stderr)
    try:
        for stem, fig in figs:
            for t in types:
                path = os.path.join(args.out, f"{problem.name}-{stem}.{t}")
                fig.savefig(path, dpi=args.dpi, bbox_inches="tight",
                            metadata={"Date": None} if t == "svg" else None)
                if t == "png" and args.palette:
                    from PIL import Image
                    with Image.open(path) as im:
                        im = im.convert("RGB").quantize(256, method=Image.Quantize.MEDIANCUT)
                    im.save(path, optimize=True)
                written.append(path)
            plt.close(fig)
        if args.gif and plan.n:
            path = os.path.join(args.out, f"{problem.name}-motion.gif")
            motion_gif(sc, plt, path, args.fps)
            written.append(path)
    except OSError as e:
        print(f"plot_plan: {e.filename or args.out}: cannot write: {e.strerror}", file=sys.stderr)
        return 1
    print(f"plot_plan: {summary_line(sc)}", file=sys.stderr)
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:               # e.g. `... | head`
        sys.stderr.close()
        sys.exit(1)
