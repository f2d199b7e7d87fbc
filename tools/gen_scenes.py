#!/usr/bin/env python3
"""Seeded scene generator for uwmp's tests and benchmarks.

Every figure the README quotes names the command that made its scenes, and
the same command gives the same files on any machine: the generator uses
its own splitmix64 stream (not Python's `random`, whose algorithms may
change between versions) and writes numbers with repr().

  gen_scenes.py blobs  --cubes 10000 --domains 50 --seed 1 > load.problem
  gen_scenes.py family sparse|clutter|wall --count 200 --seed 1 --out DIR
  gen_scenes.py solvable sparse|clutter|wall|links --count 200 --seed 1 --out DIR \
                [--planner build/bin/uwmp-plan]

"solvable" scenes are known to have a solution: the start and goal are
planned first without obstacles (uwmp-plan --json), and obstacles are then
placed only where they keep at least MARGIN_MM from every link capsule of
that reference trajectory (and, for a wall, the window is cut around where
the reference arm crosses the wall's plane). The reference stays valid in
the scene, so a plan exists; whether the planner finds it is what the
benchmark measures.

Families (start near y = -300 mm, goal near y = -800 mm, as in Table I):
  sparse   2-5 boxes of 30-120 mm between start and goal
  clutter  20-60 small boxes (10-40 mm) in the corridor
  wall     a wall across the X-Z plane at one Y with one square window
  links    (solvable only) 3-8 boxes of 30-90 mm beside the upper arm and the
           forearm of the reference: each placed next to a point of link 2
           (shoulder-elbow) or link 3 (elbow-wrist) of one reference posture
           (waypoints 10-90 % of the way), across the link, 0-40 mm beyond
           LINKS_MARGIN_MM; kept only if the cubes it marks stay more than
           LINKS_MARGIN_MM (15 mm) from every link capsule of every reference
           waypoint (exact segment-to-box distances) and 80 mm from the ends
"""
import math
import argparse
import json
import os
import subprocess
import sys
import tempfile

from progress import Progress  # tools/progress.py

MASK = (1 << 64) - 1


class SplitMix64:
    """splitmix64 (Vigna), the same mixer the C core seeds from."""

    def __init__(self, seed):
        self.state = seed & MASK

    def next(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self, lo=0.0, hi=1.0):
        return lo + (hi - lo) * ((self.next() >> 11) * 2.0 ** -53)

    def below(self, n):
        # Rejection sampling: no modulo bias.
        limit = (1 << 64) - ((1 << 64) % n)
        while True:
            v = self.next()
            if v < limit:
                return v % n


HEADER = """uwmp-problem 1
cube_mm 10
bounds_mm -1000 -1000 -200  1000 1000 1200
base_pose 0 0 0  0 0 0
current_mps 0 0 0
fluid_density 1025
"""


def fmt(v):
    r = repr(round(v, 3))
    return r[:-2] if r.endswith(".0") else r


def box_distance(p, box):
    s = 0.0
    for a in range(3):
        lo, hi = box[a], box[a + 3]
        g = lo - p[a] if p[a] < lo else (p[a] - hi if p[a] > hi else 0.0)
        s += g * g
    return s ** 0.5


def ends(rng):
    start = (rng.uniform(250, 500), rng.uniform(-350, -250), rng.uniform(350, 650))
    goal = (rng.uniform(150, 450), rng.uniform(-850, -750), rng.uniform(100, 400))
    return start, goal


def lerp(a, b, t):
    return tuple(a[i] + (b[i] - a[i]) * t for i in range(3))


def corridor_box(rng, start, goal, size_lo, size_hi, spread):
    t = rng.uniform(0.15, 0.85)
    c = lerp(start, goal, t)
    c = tuple(c[i] + rng.uniform(-spread, spread) for i in range(3))
    h = [rng.uniform(size_lo, size_hi) / 2 for _ in range(3)]
    return (c[0] - h[0], c[1] - h[1], c[2] - h[2], c[0] + h[0], c[1] + h[1], c[2] + h[2])


def keep_clear(boxes, start, goal, clearance=80.0):
    return [b for b in boxes if box_distance(start, b) > clearance and box_distance(goal, b) > clearance]


def family_scene(kind, rng):
    start, goal = ends(rng)
    if kind == "sparse":
        boxes = [corridor_box(rng, start, goal, 30, 120, 60) for _ in range(2 + rng.below(4))]
    elif kind == "clutter":
        boxes = [corridor_box(rng, start, goal, 10, 40, 150) for _ in range(20 + rng.below(41))]
    elif kind == "wall":
        y = rng.uniform(-650, -450)
        w = rng.uniform(220, 320)  # window edge, mm: > 2 x clearance_min_mm + 100
        cx, cz = rng.uniform(150, 550), rng.uniform(150, 650)
        x0, x1, z0, z1, t = -1000, 1000, -200, 1200, 20
        boxes = [
            (x0, y, z0, cx - w / 2, y + t, z1),
            (cx + w / 2, y, z0, x1, y + t, z1),
            (cx - w / 2, y, z0, cx + w / 2, y + t, cz - w / 2),
            (cx - w / 2, y, cz + w / 2, cx + w / 2, y + t, z1),
        ]
    else:
        raise SystemExit(f"gen_scenes.py: unknown family '{kind}'")
    return start, goal, keep_clear(boxes, start, goal)


def write_problem(out, comment, start, goal, boxes=(), cubes=(), seed=1, deadline_ms=50):
    out.write(f"# {comment}\n")
    out.write(HEADER)
    for b in boxes:
        out.write("box_mm " + " ".join(fmt(v) for v in b) + "\n")
    for c in cubes:
        out.write("cube %d %d %d\n" % c)
    out.write("start_mm " + " ".join(fmt(v) for v in start) + "\n")
    out.write("goal_mm " + " ".join(fmt(v) for v in goal) + "\n")
    out.write("start_rpy 0 3.14159265358979 0\ngoal_rpy 0 3.14159265358979 0\n")
    out.write(f"seed {seed}\ndeadline_ms {deadline_ms}\n")


def blobs(rng, total, domains, dims=(200, 200, 140), origin=(-100, -100, -20)):
    """`domains` random-walk blobs of total/domains cubes each, never
    26-adjacent to one another, so the workspace finds exactly `domains`."""
    per = total // domains
    owner = {}
    cubes = []
    neighbours = [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1) if dx or dy or dz]

    def free_for(c, d):
        if not all(origin[a] <= c[a] < origin[a] + dims[a] for a in range(3)) or c in owner:
            return False
        return all(owner.get((c[0] + n[0], c[1] + n[1], c[2] + n[2]), d) == d for n in neighbours)

    for d in range(domains):
        while True:
            seed_cube = tuple(origin[a] + 2 + rng.below(dims[a] - 4) for a in range(3))
            if free_for(seed_cube, d):
                break
        blob = [seed_cube]
        owner[seed_cube] = d
        tries = 0
        while len(blob) < per and tries < per * 200:
            tries += 1
            base = blob[rng.below(len(blob))]
            n = neighbours[rng.below(26)]
            c = (base[0] + n[0], base[1] + n[1], base[2] + n[2])
            if free_for(c, d):
                owner[c] = d
                blob.append(c)
        cubes.extend(blob)
    return cubes


MARGIN_MM = 30.0
LINK_RADII = (60.0, 50.0, 45.0, 40.0)


def seg_box_distance(p0, p1, box, steps=24):
    """Distance from segment p0-p1 to a box, sampled finely (for placing
    obstacles with a margin; the planner's checks are exact)."""
    best = 1e300
    for k in range(steps + 1):
        t = k / steps
        p = tuple(p0[a] + (p1[a] - p0[a]) * t for a in range(3))
        best = min(best, box_distance(p, box))
    return best


def reference(planner, start, goal):
    with tempfile.NamedTemporaryFile("w", suffix=".problem", delete=False) as f:
        write_problem(f, "reference", start, goal, deadline_ms=5000)
        path = f.name
    try:
        out = subprocess.run([planner, "--json", path], capture_output=True, text=True)
        if out.returncode != 0:
            return None
        return json.loads(out.stdout)
    finally:
        os.unlink(path)


def capsules(traj):
    caps = []
    for w in traj["waypoints"]:
        pts = w["link_points_mm"]
        for m in range(4):
            caps.append((pts[m], pts[m + 1], LINK_RADII[m]))
    return caps


def clear_of(box, caps):
    return all(seg_box_distance(p0, p1, box) > r + MARGIN_MM for p0, p1, r in caps)


def wall_window(traj, y):
    """The (x, z) extent where the reference arm crosses the plane at y."""
    xs, zs = [], []
    for w in traj["waypoints"]:
        pts = w["link_points_mm"]
        for m in range(4):
            a, b, r = pts[m], pts[m + 1], LINK_RADII[m]
            if (a[1] - y) * (b[1] - y) <= 0 and a[1] != b[1]:
                t = (y - a[1]) / (b[1] - a[1])
                x, z = a[0] + t * (b[0] - a[0]), a[2] + t * (b[2] - a[2])
                xs += [x - r, x + r]
                zs += [z - r, z + r]
    if not xs:
        return None
    g = MARGIN_MM + 60.0  # room for the wall's thickness and the slope of the links
    return min(xs) - g, max(xs) + g, min(zs) - g, max(zs) + g


LINKS_MARGIN_MM = 15.0


def snapped(box, cube_mm=10.0):
    """The obstacle cubes a box marks (every cube its interior overlaps), as
    one box: what the planner sees."""
    return (tuple(math.floor(box[a] / cube_mm) * cube_mm for a in range(3)) +
            tuple(math.ceil(box[a + 3] / cube_mm) * cube_mm for a in range(3)))


def seg_box_distance_exact(p0, p1, box):
    """Segment-to-box distance: golden-section search of the (convex)
    distance along the segment."""
    def d(t):
        return box_distance(tuple(p0[a] + (p1[a] - p0[a]) * t for a in range(3)), box)
    g = (5 ** 0.5 - 1) / 2
    lo, hi = 0.0, 1.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = d(x1), d(x2)
    for _ in range(60):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = d(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = d(x2)
    return min(d(0.0), d(1.0), f1, f2)


def clear_by(box, caps, margin):
    """Every capsule's surface more than margin from the box (exact: a cheap
    bound first, golden-section search only near the limit)."""
    for p0, p1, r in caps:
        need = r + margin
        mid = tuple((p0[a] + p1[a]) / 2 for a in range(3))
        half = sum((p1[a] - p0[a]) ** 2 for a in range(3)) ** 0.5 / 2
        if box_distance(mid, box) - half > need:
            continue
        steps = 24
        if seg_box_distance(p0, p1, box, steps) - half / steps > need:
            continue  # every point is within half/steps of a sample; the distance is 1-Lipschitz
        if seg_box_distance_exact(p0, p1, box) <= need:
            return False
    return True


def links_box(rng, traj, size=(30.0, 90.0), gap=(0.0, 40.0)):
    """A box beside link 2 or 3 of one reference posture."""
    wps = traj["waypoints"]
    w = wps[min(len(wps) - 1, int(len(wps) * rng.uniform(0.1, 0.9)))]
    pts = w["link_points_mm"]
    m = 1 + rng.below(2)  # link 2 (shoulder-elbow) or link 3 (elbow-wrist), 0-based 1, 2
    a, b = pts[m], pts[m + 1]
    t = rng.uniform(0.3, 1.0) if m == 1 else rng.uniform(0.0, 0.9)  # the elbow's and the wrist's side
    anchor = lerp(a, b, t)
    axis = tuple(b[i] - a[i] for i in range(3))
    n = sum(x * x for x in axis) ** 0.5
    axis = tuple(x / n for x in axis)
    while True:  # a random direction across the link
        v = tuple(rng.uniform(-1, 1) for _ in range(3))
        dot = sum(v[i] * axis[i] for i in range(3))
        v = tuple(v[i] - dot * axis[i] for i in range(3))
        nv = sum(x * x for x in v) ** 0.5
        if nv > 0.1:
            v = tuple(x / nv for x in v)
            break
    h = [rng.uniform(size[0], size[1]) / 2 for _ in range(3)]
    reach = LINK_RADII[m] + LINKS_MARGIN_MM + rng.uniform(gap[0], gap[1]) + sum(abs(v[i]) * h[i] for i in range(3))
    c = tuple(anchor[i] + v[i] * reach for i in range(3))
    return (c[0] - h[0], c[1] - h[1], c[2] - h[2], c[0] + h[0], c[1] + h[1], c[2] + h[2])


def solvable_scene(kind, rng, planner):
    for _ in range(50):
        start, goal = ends(rng)
        traj = reference(planner, start, goal)
        if traj and traj["status"] == "ok":
            break
    else:
        raise SystemExit("gen_scenes.py: no reachable start/goal pair in 50 tries")
    caps = capsules(traj)
    if kind == "wall":
        y = rng.uniform(-650, -450)
        win = wall_window(traj, y) or wall_window(traj, -550.0)
        x0w, x1w, z0w, z1w = win
        x0, x1, z0, z1, t = -1000, 1000, -200, 1200, 20
        boxes = [(x0, y, z0, x0w, y + t, z1), (x1w, y, z0, x1, y + t, z1),
                 (x0w, y, z0, x1w, y + t, z0w), (x0w, y, z1w, x1w, y + t, z1)]
        return start, goal, [b for b in boxes if b[0] < b[3] and b[2] < b[5]]
    if kind == "links":
        want = 3 + rng.below(6)
        boxes = []
        for _ in range(want * 40):
            if len(boxes) == want:
                break
            b = links_box(rng, traj)
            sb = snapped(b)
            if clear_by(sb, caps, LINKS_MARGIN_MM) and box_distance(start, sb) > 80 and box_distance(goal, sb) > 80:
                boxes.append(b)
        return start, goal, boxes
    want = 2 + rng.below(4) if kind == "sparse" else 20 + rng.below(41)
    size, spread = ((30, 120), 120) if kind == "sparse" else ((10, 40), 200)
    boxes = []
    for _ in range(want * 30):
        if len(boxes) == want:
            break
        b = corridor_box(rng, start, goal, size[0], size[1], spread)
        if clear_of(b, caps) and box_distance(start, b) > 80 and box_distance(goal, b) > 80:
            boxes.append(b)
    return start, goal, boxes


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("blobs", help="one scene of N cubes in D separate domains over the Table I grid")
    b.add_argument("--cubes", type=int, default=10000)
    b.add_argument("--domains", type=int, default=50)
    b.add_argument("--seed", type=int, default=1)
    f = sub.add_parser("family", help="COUNT scenes of one family into DIR")
    f.add_argument("kind", choices=["sparse", "clutter", "wall"])
    f.add_argument("--count", type=int, default=200)
    f.add_argument("--seed", type=int, default=1)
    f.add_argument("--out", required=True)
    v = sub.add_parser("solvable", help="COUNT scenes of one family, each with a known solution, into DIR")
    v.add_argument("kind", choices=["sparse", "clutter", "wall", "links"])
    v.add_argument("--count", type=int, default=200)
    v.add_argument("--seed", type=int, default=1)
    v.add_argument("--out", required=True)
    v.add_argument("--planner", default="build/bin/uwmp-plan")
    args = ap.parse_args()
    rng = SplitMix64(args.seed)
    if args.cmd == "blobs":
        cubes = blobs(rng, args.cubes, args.domains)
        start, goal = (405.0, -295.0, 605.0), (255.0, -795.0, 155.0)
        write_problem(sys.stdout, f"gen_scenes.py blobs --cubes {args.cubes} --domains {args.domains} --seed {args.seed}",
                      start, goal, cubes=cubes)
        return
    os.makedirs(args.out, exist_ok=True)
    bar = Progress(args.count, f"solvable {args.kind}", "scene") if args.cmd == "solvable" else None
    for i in range(args.count):
        if args.cmd == "solvable":
            start, goal, boxes = solvable_scene(args.kind, rng, args.planner)
            bar.update(1)
        else:
            start, goal, boxes = family_scene(args.kind, rng)
        path = os.path.join(args.out, f"{args.kind}-{i:04d}.problem")
        with open(path, "w") as out:
            write_problem(out, f"gen_scenes.py {args.cmd} {args.kind} --seed {args.seed}, scene {i}", start,
                          goal, boxes=boxes, seed=i + 1)
    if bar is not None:
        bar.close()
        print(f"gen_scenes.py: {args.count} solvable {args.kind} scenes in {args.out} "
              f"({bar.elapsed():.1f} s, each checked by {args.planner})", file=sys.stderr)


if __name__ == "__main__":
    main()
