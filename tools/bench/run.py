#!/usr/bin/env python3
"""`make bench`: uwmp against its peers on the same scenes, in one run.

  tools/bench/run.py [--quick] [--out build/bench] [--bin build/bin]

Runs, in order (progress on stderr when it is a terminal):
  1. scenes: Table I, `gen_scenes.py solvable sparse|clutter|wall|links --seed 1`
     (200 a family, 20 with --quick; cached under OUT/scenes), blob scenes for
     the obstacle-count scaling, Table I at cube edges 10, 5, 2.5 mm;
  2. `uwmp-bench record` on every scene: scene load, tip path alone, whole
     plans (all run times), A* on the cube grid, memory;
  3. `uwmp-ompl-tip`: OMPL RRTConnect + simplification on the same scenes;
  3b. whole-arm peers (`uwmp-ompl-arm`): `uwmp-plan --json` on every scene
     (OUT/plans), then OMPL RRTConnect in joint space at link margins 0 and
     10 mm and tool-down constrained RRTConnect at 10 mm from the same start
     and goal postures, and uwmp's own trajectory measured the same way;
  4. `uwmp-bench ik` with the KDL peer; `uwmp-bench path` for the GA gap;
  5. scaling: obstacle cubes, cube edge, theta3_samples, population x generations;
and writes OUT/results.json, OUT/results.md and OUT/scaling.png (when
matplotlib is importable: run it with build/venv/bin/python).
"""
import argparse
import json
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from progress import Progress, wanted  # noqa: E402  (tools/progress.py)

TTY = wanted()
T0 = time.time()
# One step per program run; the total is not known ahead (it follows the
# scenes found and the peers built), so the bar counts steps and time.
BAR = Progress(None, "bench", "step")


def log(msg):
    if TTY:
        BAR.write(f"[bench {time.time() - T0:6.1f}s] {msg}")


def run(cmd, **kw):
    log(" ".join(cmd[:4]) + (" ..." if len(cmd) > 4 else ""))
    BAR.update(1)
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, **kw)
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit(f"bench: {' '.join(cmd[:3])} ... failed ({out.returncode})")
    return out.stdout


def jsonl(text):
    return [json.loads(line) for line in text.splitlines() if line.startswith("{")]


def pct(v, q):
    """Nearest-rank percentile, as uwmp_stats does."""
    v = sorted(v)
    return v[int((len(v) - 1) * q + 0.5)] if v else float("nan")


def stats(v):
    v = list(v)
    if not v:
        return {"n": 0}
    return {"n": len(v), "median": statistics.median(v), "p99": pct(v, 0.99), "max": max(v), "min": min(v)}


# ---- scenes ---------------------------------------------------------------------

def family_scenes(out, kind, count, planner="build/bin/uwmp-plan"):
    d = os.path.join(out, "scenes", f"solvable-{kind}")
    have = sorted(f for f in os.listdir(d) if f.endswith(".problem")) if os.path.isdir(d) else []
    if len(have) < count:
        run([sys.executable, "tools/gen_scenes.py", "solvable", kind, "--count", str(count), "--seed", "1",
             "--out", d, "--planner", planner])
        have = sorted(f for f in os.listdir(d) if f.endswith(".problem"))
    return [os.path.join(d, f) for f in have[:count]]


TABLE1_START = (405.0, -295.0, 605.0)
TABLE1_GOAL = (255.0, -795.0, 155.0)


def seg_dist(p, a, b):
    ab = [b[i] - a[i] for i in range(3)]
    t = sum((p[i] - a[i]) * ab[i] for i in range(3)) / sum(x * x for x in ab)
    t = max(0.0, min(1.0, t))
    return math.dist(p, [a[i] + t * ab[i] for i in range(3)])


ARM_BASE = (0.0, 0.0, 0.0)
# The arm's reach at the ends: the base to the start and to the goal, and the
# tip's straight line between them.
CORRIDOR = ((TABLE1_START, TABLE1_GOAL), (ARM_BASE, TABLE1_START), (ARM_BASE, TABLE1_GOAL))


def blob_scene(out, cubes, domains, corridor_mm=300.0):
    """gen_scenes.py blobs, then the cubes within corridor_mm of the straight
    start-goal line and of the lines from the arm's base to the start and to
    the goal dropped, so that the ends are not blocked (the blobs are placed
    anywhere in the grid)."""
    path = os.path.join(out, "scenes", f"blobs-{cubes}-{domains}.problem")
    if not os.path.exists(path):
        text = run([sys.executable, "tools/gen_scenes.py", "blobs", "--cubes", str(cubes), "--domains",
                    str(domains), "--seed", "1"])
        lines, dropped = [], 0
        for line in text.splitlines():
            if line.startswith("cube "):
                c = [int(x) for x in line.split()[1:]]
                centre = [10.0 * x + 5.0 for x in c]
                if min(seg_dist(centre, a, b) for a, b in CORRIDOR) < corridor_mm:
                    dropped += 1
                    continue
            lines.append(line)
        lines.insert(1, f"# tools/bench/run.py: {dropped} cubes within {corridor_mm} mm of the start-goal line dropped")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
    return path


# The cube-edge series: Table I's boxes, start and goal over a workspace small
# enough that 2.5 mm cubes fit UWMP_MAX_FIELD_CELLS (8,388,608): 350 x 600 x
# 560 mm = 140 x 240 x 224 cubes at 2.5 mm (7.5 M). The whole Table I bounds
# would be 800 x 800 x 560 = 358 M cells at 2.5 mm.
EDGE_BOUNDS = "150 -850 100  500 -250 660"


def edge_scene(out, cube_mm):
    path = os.path.join(out, "scenes", f"table1-edge-{cube_mm}.problem")
    with open(os.path.join(ROOT, "tools/scenes/table1.problem")) as f:
        src = f.read()
    text = []
    for line in src.splitlines():
        if line.startswith("cube_mm"):
            line = f"cube_mm {cube_mm}"
        elif line.startswith("bounds_mm"):
            line = f"bounds_mm {EDGE_BOUNDS}"
        elif line.startswith("start_cube"):
            line = "start_mm " + " ".join(repr(v) for v in TABLE1_START)
        elif line.startswith("goal_cube"):
            line = "goal_mm " + " ".join(repr(v) for v in TABLE1_GOAL)
        text.append(line)
    with open(path, "w") as f:
        f.write(f"# tools/bench/run.py: Table I at cube_mm {cube_mm} over bounds {EDGE_BOUNDS}\n")
        f.write("\n".join(text) + "\n")
    return path


# ---- peers' text outputs ----------------------------------------------------------

def parse_ik(text):
    r = {"text": text}
    m = re.search(r"round trip\s+(\d+) / (\d+) recovered", text)
    if m:
        r["uwmp_recovered"] = int(m.group(1)) / int(m.group(2))
    m = re.search(r"time\s+([\d.]+) ns per call", text)
    if m:
        r["uwmp_ns_all_poses"] = float(m.group(1))
    m = re.search(r"KDL\s+converged ([\d.]+) % \(([\d.]+) % with every joint within the limits\); mean ([\d.]+) us, median ([\d.]+) us", text)
    if m:
        r["kdl_converged"] = float(m.group(1)) / 100
        r["kdl_in_limits"] = float(m.group(2)) / 100
        r["kdl_mean_us"] = float(m.group(3))
        r["kdl_median_us"] = float(m.group(4))
    m = re.search(r"uwmp\s+([\d.]+) ns per call on the same poses", text)
    if m:
        r["uwmp_ns_same_poses"] = float(m.group(1))
    m = re.search(r"ratio\s+KDL / uwmp time per call: (\d+)x \(KDL mean\), (\d+)x \(KDL median\)", text)
    if m:
        r["ratio_mean"] = int(m.group(1))
        r["ratio_median"] = int(m.group(2))
    return r


def parse_path(text):
    rows = {}
    for line in text.splitlines():
        m = re.match(r"(tuned \(default\)|paper\S*|exact \(reference\))\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)x\s+(\d+)/(\d+)\s+(\S+)\s+(\S+)\s+(\S+)", line)
        if m:
            rows[m.group(1)] = {"median_ms": float(m.group(2)), "max_ms": float(m.group(3)),
                                "vs_exact": float(m.group(4)), "ok": int(m.group(5)), "of": int(m.group(6)),
                                "planes_within_2pct": m.group(7), "cost_over_exact": m.group(8),
                                "worst_gap": m.group(9)}
    return rows


# ---- aggregation ------------------------------------------------------------------

def summarise(records, ompl):
    """Figures of one scene set."""
    recs = [r for r in records if "file" in r]
    om = {o["file"]: o for o in ompl}
    plan_all = [t for r in recs for t in r["plan_ms"]]
    path_all = [t for r in recs for t in r["path_ms"]]
    plan_med = [statistics.median(r["plan_ms"]) for r in recs]
    path_med = [statistics.median(r["path_ms"]) for r in recs]
    posture_med = [max(0.0, a - b) for a, b in zip(plan_med, path_med)]
    ok = [r for r in recs if r["plan"]["status"] == "ok"]
    ratio_astar = [r["path_mm"] / r["astar"]["mm"] for r in recs
                   if r["path_status"] == "ok" and r["astar"]["ok"] and r["astar"]["mm"] > 0]
    ratio_short = [r["path_mm"] / r["astar"]["shortcut_mm"] for r in recs
                   if r["path_status"] == "ok" and r["astar"]["ok"] and r["astar"]["shortcut_mm"] > 0]
    fails = {}
    for r in recs:
        s = r["plan"]["status"]
        if s != "ok":
            fails[s] = fails.get(s, 0) + 1
    deadline = max(r["deadline_ms"] for r in recs)
    s = {
        "scenes": len(recs),
        "runs_per_scene": len(recs[0]["plan_ms"]) if recs else 0,
        "load_ms": stats(r["load_ms"] for r in recs),
        "path_ms": stats(path_med),
        "posture_ms_plan_minus_path": stats(posture_med),
        "plan_ms": stats(plan_med),
        "plan_ms_all_runs": stats(plan_all),
        "path_ms_all_runs": stats(path_all),
        "plans_ok": len(ok),
        "path_ok": sum(r["path_status"] == "ok" for r in recs),
        "failures": fails,
        "fallbacks": sum(r["plan"]["fallbacks"] for r in ok),
        "min_clearance_mm": min((r["plan"]["min_clearance_mm"] for r in ok), default=None),
        "astar_ok": sum(r["astar"]["ok"] for r in recs),
        "astar_ms": stats(r["astar"]["ms"] for r in recs if r["astar"]["ok"]),
        "astar_paths_with_unclear_edge": sum(r["astar"]["ok"] and r["astar"]["edges_unclear"] > 0 for r in recs),
        "ratio_ga_astar": stats(ratio_astar),
        "ratio_ga_astar_within_10pct": (sum(x <= 1.10 for x in ratio_astar) / len(ratio_astar)) if ratio_astar else None,
        "ratio_ga_shortcut": stats(ratio_short),
        "deadline_ms": deadline,
        "worst_ms": max(plan_all) if plan_all else None,
        "runs_over_deadline": sum(t > deadline for t in plan_all),
        "runs": len(plan_all),
    }
    with_k0 = [r for r in recs if "plan_k3_0" in r and r["plan"]["status"] == "ok" and r["plan_k3_0"]["status"] == "ok"]
    if with_k0:
        a1 = statistics.mean(r["plan"]["mean_area_m2"] for r in with_k0)
        a0 = statistics.mean(r["plan_k3_0"]["mean_area_m2"] for r in with_k0)
        s["drag"] = {"scenes_both_ok": len(with_k0), "k3_0_ok": sum(r["plan_k3_0"]["status"] == "ok" for r in recs),
                     "mean_area_m2_k3": a1, "mean_area_m2_k3_0": a0, "area_reduction": 1 - a1 / a0,
                     "mean_clearance_mm_k3": statistics.mean(r["plan"]["mean_clearance_mm"] for r in with_k0),
                     "mean_clearance_mm_k3_0": statistics.mean(r["plan_k3_0"]["mean_clearance_mm"] for r in with_k0),
                     "plan_ms_k3_0": stats(statistics.median(r["plan_k3_0_ms"]) for r in with_k0)}
        # The timed motion (issue 16): duration and the drag wrench on the vehicle.
        for key in ("duration_s", "peak_force_n", "mean_force_n", "peak_moment_nm", "mean_moment_nm"):
            if all(key in r["plan"] and key in r["plan_k3_0"] for r in with_k0):
                s["drag"][key + "_k3"] = stats(r["plan"][key] for r in with_k0)
                s["drag"][key + "_k3_0"] = stats(r["plan_k3_0"][key] for r in with_k0)
    if ompl:
        ot = [t for o in ompl for t in o["ms"]]
        omed = [statistics.median(o["ms"]) for o in ompl]
        olen = [statistics.median(o["length_mm"]) for o in ompl if o["length_mm"]]
        s["ompl"] = {"scenes": len(ompl), "runs": sum(o["runs"] for o in ompl), "ok": sum(o["ok"] for o in ompl),
                     "ms": stats(omed), "ms_all_runs": stats(ot), "length_mm": stats(olen)}
        # Side by side, scene by scene: uwmp whole plan / OMPL tip path (time),
        # uwmp GA tip path / OMPL length.
        tr, lr, pr = [], [], []
        for r in recs:
            o = om.get(r["file"])
            if not o or not o["length_mm"]:
                continue
            tr.append(statistics.median(r["plan_ms"]) / statistics.median(o["ms"]))
            pr.append(statistics.median(r["path_ms"]) / statistics.median(o["ms"]))
            if r["path_status"] == "ok":
                lr.append(r["path_mm"] / statistics.median(o["length_mm"]))
        s["ompl"]["ratio_plan_time"] = stats(tr)
        s["ompl"]["ratio_path_time"] = stats(pr)
        s["ompl"]["ratio_length_ga_over_ompl"] = stats(lr)
        if s["ratio_ga_astar"]["n"]:
            s["ompl"]["ratio_length_ompl_over_astar"] = stats(
                statistics.median(om[r["file"]]["length_mm"]) / r["astar"]["mm"]
                for r in recs if r["file"] in om and om[r["file"]]["length_mm"] and r["astar"]["ok"])
    return s


# ---- whole-arm peers (issue 12) ----------------------------------------------------

# label, uwmp-ompl-arm --mode, --margin-mm
ARM_PEERS = (("OMPL RRTConnect, margin 0", "rrt", "0"),
             ("OMPL RRTConnect, margin 10", "rrt", "10"),
             ("OMPL tool-down, margin 10", "tooldown", "10"))


def tilt_deg_of_rpy(rpy):
    """Angle of the tool z axis from world -z for URDF rpy (R = Rz Ry Rx):
    the z axis' z component is cos(pitch) cos(roll)."""
    c = max(-1.0, min(1.0, -math.cos(rpy[1]) * math.cos(rpy[0])))
    return math.degrees(math.acos(c))


def uwmp_arm_figures(plan):
    """uwmp's own figures from its --json: joint-space length over the
    waypoints, smallest clearance_mm, largest tool tilt from rpy."""
    wps = plan.get("waypoints") or []
    if plan.get("status") != "ok" or len(wps) < 2:
        return None
    q = [w["joints_rad"] for w in wps]
    return {"joint_path_rad": sum(math.dist(a, b) for a, b in zip(q, q[1:])),
            "min_clearance_mm": min(w["clearance_mm"] for w in wps),
            "max_tool_tilt_deg": max(tilt_deg_of_rpy(w["rpy"]) for w in wps)}


def uwmp_plans(out, B, name, files):
    """`uwmp-plan --json` of every file into OUT/plans/NAME/STEM.json."""
    d = os.path.join(out, "plans", re.sub(r"[^a-z0-9]+", "-", name.lower()))
    os.makedirs(d, exist_ok=True)
    log(f"uwmp-plan --json x {len(files)} ({name})")
    plans = {}
    for f in files:
        r = subprocess.run([B("uwmp-plan"), "--json", f], capture_output=True, text=True, cwd=ROOT)
        try:
            plans[f] = json.loads(r.stdout)
        except ValueError:
            plans[f] = {"status": f"uwmp-plan exit {r.returncode}", "waypoints": []}
        with open(os.path.join(d, os.path.basename(f)[:-len(".problem")] + ".json"), "w") as fh:
            fh.write(r.stdout)
    return d, plans


def arm_summary(runs, times_ms=None):
    """One planner on one family: runs = records (ok, time_ms, figures)."""
    ok = [r for r in runs if r["ok"]]
    times = times_ms if times_ms is not None else [r["time_ms"] for r in runs if r.get("time_ms") is not None]
    fig = lambda k: [r[k] for r in ok if r.get(k) is not None]  # noqa: E731
    clr, tilt, jp = fig("min_clearance_mm"), fig("max_tool_tilt_deg"), fig("joint_path_rad")
    return {"runs": len(runs), "ok": len(ok), "success": len(ok) / len(runs) if runs else None,
            "time_ms": stats(times), "time_ms_p90": pct(times, 0.90) if times else None,
            "time_ms_ok": stats(r["time_ms"] for r in ok if r.get("time_ms") is not None),
            "joint_path_rad": stats(jp), "min_clearance_mm": stats(clr), "max_tool_tilt_deg": stats(tilt),
            "ends_ik": sum(r.get("ends") == "ik" for r in runs),
            "reasons": {k: sum(r.get("reason") == k for r in runs) for k in {r.get("reason") for r in runs if not r["ok"]}}}


def arm_peers(out, B, name, files, records, seeds, time_limit):
    """uwmp and the whole-arm peers on one family: same scenes, same ends."""
    pdir, plans = uwmp_plans(out, B, name, files)
    arm = B("uwmp-ompl-arm")
    ev = jsonl(run([arm, "--mode", "eval", "--margin-mm", "10", "--plans", pdir] + files))
    raw = {"uwmp_plans": {f: {k: v for k, v in p.items() if k != "waypoints"} for f, p in plans.items()},
           "uwmp_sampled": ev, "peers": {}}
    # uwmp: success and figures from its JSON; time from `uwmp-bench record`
    # (every run of these scenes), as in the whole-plan table.
    rec = {r["file"]: r for r in records if "file" in r}
    med = {f: statistics.median(rec[f]["plan_ms"]) for f in files if f in rec and rec[f]["plan_ms"]}
    times = [t for f in files if f in rec for t in rec[f]["plan_ms"]]
    figs = []
    for f in files:
        g = uwmp_arm_figures(plans[f])
        figs.append(dict(g, ok=True, ends="uwmp", time_ms=med.get(f)) if g else
                    {"ok": False, "ends": "uwmp", "reason": plans[f].get("status"), "time_ms": med.get(f)})
    sampled = [dict(e, time_ms=med.get(e["scene"]), json_time_ms=e["time_ms"]) for e in ev]
    res = {"uwmp": arm_summary(figs, times), "uwmp, sampled every 0.5°": arm_summary(sampled, times)}
    for label, mode, margin in ARM_PEERS:
        recs = jsonl(run([arm, "--mode", mode, "--margin-mm", margin, "--seeds", str(seeds), "--time-limit",
                          str(time_limit), "--plans", pdir] + files))
        raw["peers"][label] = recs
        res[label] = arm_summary(recs)
    um = res["uwmp"]["time_ms"].get("median")
    for label, _, _ in ARM_PEERS:
        pm = res[label]["time_ms"].get("median")
        res[label]["uwmp_over_peer_median_time"] = um / pm if um and pm else None
    return {"scenes": len(files), "seeds": seeds, "time_limit_s": time_limit, "planners": res}, raw


def fit_exponent(xs, ys):
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x > 0 and y > 0]
    if len(pts) < 2:
        return None
    mx = statistics.mean(p[0] for p in pts)
    my = statistics.mean(p[1] for p in pts)
    den = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / den if den else None


def f(v, d=2):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    return f"{v:.{d}f}"


def markdown(res):
    o = []
    m = res["machine"]
    o.append(f"# uwmp benchmark results\n\n`{res['command']}` — {m['when']}, {m['cpu']}, {m['cores']} cores, "
             f"{m['system']}; {res['elapsed_s']:.0f} s. Machine shared: medians, ratios from the same run.\n")
    o.append("## Whole plans (uwmp), per scene set\n")
    o.append("| scenes | n × runs | plans ok | path ok | fallbacks | min clr mm | load med ms | path med ms | "
             "posture med ms | plan med ms | plan p99 ms | plan max ms | deadline | runs > deadline |")
    o.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, s in res["sets"].items():
        o.append(f"| {name} | {s['scenes']} × {s['runs_per_scene']} | {s['plans_ok']}/{s['scenes']} | "
                 f"{s['path_ok']}/{s['scenes']} | {s['fallbacks']} | {f(s['min_clearance_mm'], 1)} | "
                 f"{f(s['load_ms'].get('median'))} | {f(s['path_ms'].get('median'))} | "
                 f"{f(s['posture_ms_plan_minus_path'].get('median'))} | {f(s['plan_ms'].get('median'))} | "
                 f"{f(s['plan_ms_all_runs'].get('p99'))} | {f(s['plan_ms_all_runs'].get('max'))} | "
                 f"{s['deadline_ms']:.0f} | {s['runs_over_deadline']}/{s['runs']} |")
    o.append("\nplan med/path med: median over scenes of each scene's median; p99/max over every run. "
             "posture = plan − path (the trajectory's path_us/posture_us are not filled by the core).\n")
    o.append("## Peers, side by side\n")
    o.append("| scenes | GA/A* median | GA/A* max | within 10 % | GA/shortened A* | OMPL ok | OMPL med ms | "
             "OMPL p99 ms | uwmp plan / OMPL (med) | uwmp path / OMPL (med) | GA len / OMPL len | OMPL len / A* |")
    o.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, s in res["sets"].items():
        om = s.get("ompl", {})
        o.append(f"| {name} | {f(s['ratio_ga_astar'].get('median'), 4)} | {f(s['ratio_ga_astar'].get('max'), 4)} | "
                 f"{f(100 * s['ratio_ga_astar_within_10pct'] if s['ratio_ga_astar_within_10pct'] is not None else None, 1)} % | "
                 f"{f(s['ratio_ga_shortcut'].get('median'), 4)} | {om.get('ok', '—')}/{om.get('runs', '—')} | "
                 f"{f(om.get('ms', {}).get('median'), 3)} | {f(om.get('ms_all_runs', {}).get('p99'), 3)} | "
                 f"{f(om.get('ratio_plan_time', {}).get('median'), 1)} | {f(om.get('ratio_path_time', {}).get('median'), 1)} | "
                 f"{f(om.get('ratio_length_ga_over_ompl', {}).get('median'), 3)} | "
                 f"{f(om.get('ratio_length_ompl_over_astar', {}).get('median'), 3)} |")
    if res.get("arm"):
        o.append("\n## Whole-arm peers (issue 12), per scene set\n")
        a0 = next(iter(res["arm"].values()))
        o.append(f"Same scenes, same start and goal postures (uwmp's plan's first and last joints_rad; by IK when uwmp "
                 f"has no plan), {a0['seeds']} seeded runs a scene per peer, {a0['time_limit_s']:g} s limit. Times over "
                 "every run (a failed run counts its time); path figures over the successful runs. uwmp's time is "
                 "`uwmp-bench record`'s whole plan (every run), its success and figures those of `uwmp-plan --json` "
                 "(clearance_mm and rpy per waypoint); 'sampled every 0.5°' measures the same trajectory (linear in "
                 "joints between waypoints) with the peers' yardstick (FCL distances, FK tool axis).\n")
        o.append("| scenes | planner | ok | med ms | p90 ms | med ms (ok) | uwmp med / peer med | joint path rad (med) | "
                 "min clr mm (min / med) | max tilt ° (max / med) | ends by IK |")
        o.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for name, a in res["arm"].items():
            for label, p in a["planners"].items():
                ratio = p.get("uwmp_over_peer_median_time")
                o.append(f"| {name} ({a['scenes']}) | {label} | {p['ok']}/{p['runs']} | {f(p['time_ms'].get('median'))} | "
                         f"{f(p['time_ms_p90'])} | {f(p['time_ms_ok'].get('median'))} | {f(ratio, 3) if ratio else '—'} | "
                         f"{f(p['joint_path_rad'].get('median'))} | {f(p['min_clearance_mm'].get('min'), 1)} / "
                         f"{f(p['min_clearance_mm'].get('median'), 1)} | {f(p['max_tool_tilt_deg'].get('max'), 3)} / "
                         f"{f(p['max_tool_tilt_deg'].get('median'), 3)} | {p['ends_ik']} |")
        fails = []
        for name, a in res["arm"].items():
            for label, p in a["planners"].items():
                if p["reasons"] and not label.startswith("uwmp,"):
                    fails.append(f"{name}, {label}: " + ", ".join(f"{n} × {k}" for k, n in sorted(p["reasons"].items(), key=str)))
        if fails:
            o.append("\nFailures: " + "; ".join(fails) + ".")
        o.append("")
    ik = res.get("ik", {})
    if ik:
        o.append(f"\nIK (`uwmp-bench ik`): uwmp {f(ik.get('uwmp_ns_same_poses'), 0)} ns/call on the KDL poses, "
                 f"round trip {f(100 * ik.get('uwmp_recovered', float('nan')), 3)} %; KDL LMA median "
                 f"{f(ik.get('kdl_median_us'), 1)} µs, converged {f(100 * ik.get('kdl_converged', float('nan')), 1)} % "
                 f"({f(100 * ik.get('kdl_in_limits', float('nan')), 1)} % within limits); ratio KDL/uwmp "
                 f"{ik.get('ratio_median', '—')}× (median), {ik.get('ratio_mean', '—')}× (mean).\n")
    gp = res.get("ga_gap", {})
    if gp:
        o.append(f"GA optimality gap (`uwmp-bench path`, {gp['files']} files): ")
        for k in ("tuned (default)", "paper"):
            if k in gp["rows"]:
                r = gp["rows"][k]
                o.append(f"- {k}: planes within 2 % of the exhaustive optimum {r['planes_within_2pct']}, "
                         f"ΣF/ΣF_exact {r['cost_over_exact']}, worst plane {r['worst_gap']}, time {r['vs_exact']}× the exact scan")
        o.append("")
    for name, s in res["sets"].items():
        if "drag" in s:
            d = s["drag"]
            o.append(f"Drag ({name}, {d['scenes_both_ok']} scenes where both plan): mean A per waypoint "
                     f"{d['mean_area_m2_k3']:.4f} m² with k3, {d['mean_area_m2_k3_0']:.4f} m² with k3 = 0 "
                     f"({100 * d['area_reduction']:.1f} % lower); mean link clearance {d['mean_clearance_mm_k3']:.1f} "
                     f"vs {d['mean_clearance_mm_k3_0']:.1f} mm; k3 = 0 plans ok {d['k3_0_ok']}/{s['scenes']}.\n")
            if "duration_s_k3" in d:
                o.append(f"Timed motion ({name}, the same scenes; median [p99] over scenes, with k3 / with k3 = 0): "
                         + "; ".join(f"{label} {f(d[key + '_k3']['median'], 3)} [{f(d[key + '_k3']['p99'], 3)}] / "
                                     f"{f(d[key + '_k3_0']['median'], 3)} [{f(d[key + '_k3_0']['p99'], 3)}]"
                                     for key, label in (("duration_s", "duration s"),
                                                        ("peak_force_n", "peak |F| N"),
                                                        ("mean_force_n", "mean |F| N"),
                                                        ("peak_moment_nm", "peak |M| N m"),
                                                        ("mean_moment_nm", "mean |M| N m")))
                         + " (drag on the vehicle at the arm's base, include/uwmp/timing.h).\n")
    mem = res.get("memory", {})
    if mem:
        o.append(f"Memory: sizeof(uwmp_planner_t) {mem['sizeof_planner'] / 1e6:.1f} MB (workspace "
                 f"{mem['sizeof_workspace'] / 1e6:.1f} MB, path {mem['sizeof_path'] / 1e6:.1f} MB); "
                 f"`size build/bin/uwmpd`: {mem.get('size_uwmpd', '—')}; peak RSS of the family run "
                 f"{mem['peak_rss_kib'] / 1024:.0f} MiB.\n")
        if mem.get("footprint"):
            o.append("`uwmp-bench footprint`:\n\n```\n" + mem["footprint"].rstrip() + "\n```\n")
    for name, line in res.get("scene_update", {}).items():
        o.append(f"Scene update (`uwmp-bench scene --move-box 30`, {name}): {line}.\n")
    o.append("## Scaling\n")
    for key, sc in res.get("scaling", {}).items():
        o.append(f"### {key} (fitted log-log exponent: " + ", ".join(
            f"{k} {f(v)}" for k, v in sc["exponents"].items()) + ")\n")
        o.append("| " + " | ".join(sc["columns"]) + " |")
        o.append("|" + "---|" * len(sc["columns"]))
        for row in sc["rows"]:
            o.append("| " + " | ".join(str(x) for x in row) + " |")
        if sc.get("note"):
            o.append("\n" + sc["note"])
        o.append("")
    o.append("## Targets (issue 8)\n")
    for t in res["targets"]:
        o.append(f"- **{'met' if t['met'] else 'MISSED'}**: {t['target']} — {t['figure']}")
    return "\n".join(o) + "\n"


def plot(res, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    sc = res.get("scaling", {})
    keys = [k for k in sc if sc[k].get("plot")]
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.6), squeeze=False)
    for ax, k in zip(axes[0], keys):
        p = sc[k]["plot"]
        for label, ys in p["series"].items():
            xs = [x for x, y in zip(p["x"], ys) if y and y > 0]
            ys2 = [y for y in ys if y and y > 0]
            e = fit_exponent(xs, ys2)
            ax.loglog(xs, ys2, "o-", label=f"{label} (slope {e:.2f})" if e is not None else label)
        ax.set_xlabel(p["xlabel"])
        ax.set_ylabel(p.get("ylabel", "ms"))
        ax.set_title(k, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return True


# ---- main ---------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="20 scenes a family, fewer runs (CI)")
    ap.add_argument("--out", default="build/bench")
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--arm-scenes", type=int, help="scenes a family for the whole-arm peers (default 6 quick, all)")
    ap.add_argument("--arm-seeds", type=int, help="seeded runs a scene per whole-arm peer (default 2 quick, 3)")
    ap.add_argument("--arm-time-limit", type=float, default=1.0, help="OMPL solve() limit, s (default 1)")
    a = ap.parse_args()
    out = os.path.join(ROOT, a.out)
    os.makedirs(os.path.join(out, "scenes"), exist_ok=True)
    B = lambda name: os.path.join(ROOT, a.bin, name)  # noqa: E731
    count = 20 if a.quick else 200
    fam_runs = "1" if a.quick else "3"
    t1_runs = "10" if a.quick else "50"
    ompl_runs = "3" if a.quick else "10"
    arm_scenes = a.arm_scenes if a.arm_scenes is not None else (6 if a.quick else count)
    arm_seeds = a.arm_seeds if a.arm_seeds is not None else (2 if a.quick else 3)
    res = {"command": "make bench" + (" BENCH_QUICK=1" if a.quick else ""), "quick": a.quick, "sets": {}}
    cpu = "?"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(l.split(":", 1)[1].strip() for l in fh if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    res["machine"] = {"cpu": cpu, "cores": os.cpu_count(), "system": f"{platform.system()} {platform.release()}",
                      "when": time.strftime("%Y-%m-%d %H:%M")}
    raw = {}

    # Whole plans and peers on Table I and the families.
    sets = {"Table I": [os.path.join(ROOT, "tools/scenes/table1.problem")]}
    for kind in ("sparse", "clutter", "wall", "links"):
        log(f"scenes: solvable {kind} x {count}")
        sets[f"solvable {kind}"] = family_scenes(out, kind, count, B("uwmp-plan"))
    have_ompl = os.path.exists(B("uwmp-ompl-tip"))
    have_arm = os.path.exists(B("uwmp-ompl-arm"))
    memory = None
    res["arm"] = {}
    for name, files in sets.items():
        runs = t1_runs if name == "Table I" else fam_runs
        rec = jsonl(run([B("uwmp-bench"), "record", "--runs", runs, "--k3-zero"] + files))
        om = jsonl(run([B("uwmp-ompl-tip"), "--runs", ompl_runs if name != "Table I" else "50"] + files)) if have_ompl else []
        raw[name] = {"record": rec, "ompl": om}
        mems = [r for r in rec if r.get("memory")]
        if mems and (memory is None or mems[0]["peak_rss_kib"] > memory["peak_rss_kib"]):
            memory = mems[0]
        res["sets"][name] = summarise(rec, om)
        if have_arm:
            res["arm"][name], raw[name]["arm"] = arm_peers(out, B, name, files[:arm_scenes], rec, arm_seeds,
                                                           a.arm_time_limit)
    try:
        size = subprocess.run(["size", B("uwmpd")], capture_output=True, text=True).stdout.splitlines()[1].split()
        memory["size_uwmpd"] = f"text {size[0]}, data {size[1]}, bss {size[2]} bytes"
    except (OSError, IndexError):
        pass
    # Static memory member by member, and incremental scene updates (issue 13).
    if memory is not None:
        memory["footprint"] = subprocess.run([B("uwmp-bench"), "footprint"], capture_output=True, text=True,
                                             cwd=ROOT).stdout
    res["scene_update"] = {}
    for name in ("Table I", "solvable clutter"):
        moved = subprocess.run([B("uwmp-bench"), "scene", "--move-box", "30", "--runs",
                                "60" if name == "Table I" else "10"] + sets[name], capture_output=True, text=True,
                               cwd=ROOT)
        res["scene_update"][name] = (moved.stdout.strip() + " " + moved.stderr.strip()).strip()
    res["memory"] = memory

    # IK against KDL, GA against the exhaustive per-plane minimum.
    ik_args = ["--poses", "20000", "--peer-poses", "500"] if a.quick else ["--peer-poses", "2000"]
    ik = subprocess.run([B("uwmp-bench"), "ik"] + ik_args, capture_output=True, text=True, cwd=ROOT)
    res["ik"] = parse_ik(ik.stdout)
    gap_files = sets["Table I"] + [f for k in ("sparse", "clutter", "wall") for f in sets[f"solvable {k}"][:(5 if a.quick else 40)]]
    gap = run([B("uwmp-bench"), "path", "--runs", "1" if a.quick else "3", "--seeds", "1" if a.quick else "3"] + gap_files)
    res["ga_gap"] = {"files": len(gap_files), "rows": parse_path(gap), "text": gap}

    # Scaling.
    res["scaling"] = {}
    srun = "3" if a.quick else "10"
    blob_specs = [(48, 2), (1000, 10), (10000, 50), (100000, 100)]
    rows, xs, lo, pl, pa = [], [], [], [], []
    for cubes, dom in blob_specs:
        p = blob_scene(out, cubes, dom)
        r = [x for x in jsonl(run([B("uwmp-bench"), "record", "--runs", srun, "--load-runs", srun, p])) if "file" in x]
        raw[f"blobs {cubes}"] = r
        r = r[0]
        pm, pth = statistics.median(r["plan_ms"]), statistics.median(r["path_ms"])
        rows.append([r["cubes"], r["domains"], r["field_cells"], f(r["load_ms"]), f(pth), f(pm),
                     r["plan"]["status"], r["path_status"]])
        xs.append(r["cubes"]); lo.append(r["load_ms"]); pl.append(pm); pa.append(pth)
    res["scaling"]["obstacle cubes"] = {
        "columns": ["obstacle cubes", "domains", "field cells", "load ms", "path ms", "plan ms", "plan", "path"],
        "rows": rows, "exponents": {"load": fit_exponent(xs, lo), "path": fit_exponent(xs, pa), "plan": fit_exponent(xs, pl)},
        "note": "Blob scenes (`gen_scenes.py blobs --cubes N --domains D --seed 1`) with the cubes within 300 mm of "
                "the Table I start-goal line and of the base-start and base-goal lines removed (tools/bench/run.py), Table I's request. Cube counts after that cut.",
        "plot": {"x": xs, "xlabel": "obstacle cubes", "series": {"load": lo, "path": pa, "plan": pl}}}

    rows, xs, pl, pa, lo, ast = [], [], [], [], [], []
    for edge in (10, 5, 2.5):
        p = edge_scene(out, edge)
        r = [x for x in jsonl(run([B("uwmp-bench"), "record", "--runs", srun, "--load-runs", "3",
                                   "--deadline-ms", "10000", p])) if "file" in x]
        raw[f"edge {edge}"] = r
        r = r[0]
        pm, pth = statistics.median(r["plan_ms"]), statistics.median(r["path_ms"])
        rows.append([edge, "×".join(map(str, r["grid"])), r["path_planes"], r["field_cells"], f(r["load_ms"]),
                     f(pth), f(pm), f(r["astar"]["ms"]), r["plan"]["status"],
                     f(r["path_mm"] / r["astar"]["mm"], 4) if r["astar"]["ok"] and r["path_mm"] else "—"])
        xs.append(r["path_planes"]); pl.append(pm); pa.append(pth); lo.append(r["load_ms"]); ast.append(r["astar"]["ms"])
    res["scaling"]["cube edge"] = {
        "columns": ["cube mm", "grid", "planes", "field cells", "load ms", "path ms", "plan ms", "A* ms", "plan", "GA/A*"],
        "rows": rows, "exponents": {"load vs planes": fit_exponent(xs, lo), "path vs planes": fit_exponent(xs, pa),
                                    "plan vs planes": fit_exponent(xs, pl)},
        "note": f"Table I's boxes, start and goal over bounds_mm {EDGE_BOUNDS} (a smaller workspace: 2.5 mm cubes over "
                "Table I's whole bounds would need 358 M field cells, UWMP_MAX_FIELD_CELLS is 8.4 M); deadline "
                "raised to 10 s so that the time is measured, not cut.",
        "plot": {"x": xs, "xlabel": "planes", "series": {"load": lo, "path": pa, "plan": pl, "A*": ast}}}

    t1 = os.path.join(ROOT, "tools/scenes/table1.problem")
    rows, xs, pl = [], [], []
    for n in (8, 36, 360):
        r = [x for x in jsonl(run([B("uwmp-bench"), "record", "--runs", srun, "--no-astar", "--deadline-ms", "10000",
                                   "--theta3", str(n), t1])) if "file" in x][0]
        pm = statistics.median(r["plan_ms"])
        rows.append([n, f(pm), f(pm - statistics.median(r["path_ms"])), r["plan"]["status"], r["plan"]["fallbacks"],
                     r["plan"]["ik_calls"]])
        xs.append(n); pl.append(pm)
    res["scaling"]["theta3_samples"] = {
        "columns": ["theta3_samples", "plan ms", "posture ms", "plan", "fallbacks", "IK calls"], "rows": rows,
        "exponents": {"plan": fit_exponent(xs, pl)}, "note": "Table I, deadline 10 s.",
        "plot": {"x": xs, "xlabel": "theta3_samples", "series": {"plan": pl}}}

    rows, xs, pl, pa = [], [], [], []
    for pg in (20, 60, 200):
        r = [x for x in jsonl(run([B("uwmp-bench"), "record", "--runs", srun, "--no-astar", "--deadline-ms", "10000",
                                   "--population", str(pg), "--generations", str(pg), t1])) if "file" in x][0]
        pm, pth = statistics.median(r["plan_ms"]), statistics.median(r["path_ms"])
        rows.append([f"{pg}×{pg}", f(pth), f(pm), r["plan"]["status"], f(r["path_mm"], 1)])
        xs.append(pg * pg); pl.append(pm); pa.append(pth)
    res["scaling"]["population x generations"] = {
        "columns": ["P × G", "path ms", "plan ms", "plan", "GA path mm"], "rows": rows,
        "exponents": {"path vs P·G": fit_exponent(xs, pa), "plan vs P·G": fit_exponent(xs, pl)},
        "note": "Table I, tuned GA (the stall stop ends most planes early), deadline 10 s.",
        "plot": {"x": xs, "xlabel": "population × generations", "series": {"path": pa, "plan": pl}}}

    # Targets.
    T = []
    t1s = res["sets"]["Table I"]
    if "ompl" in t1s:
        r = t1s["ompl"]["ratio_plan_time"].get("median")
        T.append({"target": "Table I whole plan / OMPL tip path time ≤ 1", "met": r is not None and r <= 1,
                  "figure": f"{f(r, 1)} (uwmp {f(t1s['plan_ms']['median'])} ms, OMPL {f(t1s['ompl']['ms']['median'], 3)} ms)"})
    if "ratio_median" in res["ik"]:
        T.append({"target": "IK ≥ 100× faster than KDL, ≥ 99.9 % success",
                  "met": res["ik"]["ratio_median"] >= 100 and res["ik"].get("uwmp_recovered", 0) >= 0.999,
                  "figure": f"{res['ik']['ratio_median']}× (median), {100 * res['ik'].get('uwmp_recovered', 0):.3f} %"})
    allr = [r["path_mm"] / r["astar"]["mm"] for n in raw if n in res["sets"] for r in raw[n]["record"]
            if "file" in r and r["path_status"] == "ok" and r["astar"]["ok"]]
    med = statistics.median(allr) if allr else None
    T.append({"target": "median path length within 10 % of A*", "met": med is not None and med <= 1.10,
              "figure": f"median GA/A* {f(med, 4)} over {len(allr)} scenes"})
    tr = res["ga_gap"]["rows"].get("tuned (default)", {})
    w = tr.get("planes_within_2pct", "0%").rstrip("%")
    T.append({"target": "GA within 2 % of the exhaustive optimum in ≥ 95 % of planes",
              "met": w not in ("-", "") and float(w) >= 95, "figure": f"{tr.get('planes_within_2pct')} of planes"})
    ce = res["scaling"]["cube edge"]
    e, ep = ce["exponents"]["plan vs planes"], ce["exponents"]["path vs planes"]
    st = ", ".join(str(r[-2]) for r in ce["rows"])
    T.append({"target": "plan time no faster than linear in the number of planes",
              "met": e is not None and ep is not None and e <= 1.1 and ep <= 1.1 and all(r[-2] == "ok" for r in ce["rows"]),
              "figure": f"exponent: plan {f(e)}, tip path {f(ep)} (cube edge series; planes and plane size grow together; "
                        f"plan statuses {st})"})
    oc = res["scaling"]["obstacle cubes"]
    e, ep = oc["exponents"]["plan"], oc["exponents"]["path"]
    st = ", ".join(str(r[-2]) for r in oc["rows"])
    T.append({"target": "plan time close to flat in obstacle cubes once loaded",
              "met": e is not None and abs(e) <= 0.2 and all(r[-2] == "ok" for r in oc["rows"]),
              "figure": f"exponent: plan {f(e)}, tip path {f(ep)}, load {f(oc['exponents']['load'])} (plan statuses {st})"})
    worst = max(s["worst_ms"] for s in res["sets"].values())
    T.append({"target": "worst plan time ≤ deadline (50 ms)", "met": worst <= 50,
              "figure": f"max {worst:.1f} ms over {sum(s['runs'] for s in res['sets'].values())} runs"})
    res["targets"] = T
    res["elapsed_s"] = time.time() - T0

    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump({"results": res, "raw": raw}, fh, indent=1)
    md = markdown(res)
    if plot(res, os.path.join(out, "scaling.png")):
        md += "\n![scaling](scaling.png)\n"
    with open(os.path.join(out, "results.md"), "w") as fh:
        fh.write(md)
    print(md)
    log(f"wrote {a.out}/results.json, results.md" + (", scaling.png" if os.path.exists(os.path.join(out, "scaling.png")) else ""))
    BAR.close()
    met = sum(1 for t in T if t["met"])
    print(f"bench: {BAR.n} runs in {time.time() - T0:.0f} s, {met} of {len(T)} targets met; "
          f"{a.out}/results.md", file=sys.stderr)


if __name__ == "__main__":
    main()
