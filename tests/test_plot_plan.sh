#!/usr/bin/env bash
# tools/plot_plan.py: plan a small problem, draw it, and check what comes out
# (files exist, sizes in range, the GIF has a frame per waypoint), that its
# obstacle domains are uwmp-plan's, that link points from uwmp-arm fk match
# the plan's, and that bad inputs are named. Run from the repository root by
# `make test` (tools/run-tests.sh); needs build/venv (`make venv`) and
# build/bin/{uwmp-plan,uwmp-arm}. A missing venv is a failure, not a skip.
set -u
BIN=${BIN:-build/bin}
PY=${UWMP_VENV:-build/venv}/bin/python
PLOT=tools/plot_plan.py
pass=0
fail=0
ok() { echo "[       OK ] $1"; pass=$((pass + 1)); }
bad() { echo "[  FAILED  ] $1" >&2; fail=$((fail + 1)); }
finish() {
  echo "[==========] test_plot_plan: $pass passed, $fail failed"
  ((fail == 0))
  exit
}

if [[ ! -x $PY ]]; then
  bad "venv: $PY is missing: \`make venv\` could not build it (it needs python3-venv and PyPI access through pip for tools/requirements.txt)"
  finish
fi
if ! err=$("$PY" -c 'import matplotlib, numpy, PIL' 2>&1); then
  bad "venv: $PY cannot import matplotlib, numpy and pillow: ${err##*$'\n'} (run \`make venv\` again)"
  finish
fi
for b in uwmp-plan uwmp-arm; do
  [[ -x $BIN/$b ]] || { bad "$BIN/$b is not built"; finish; }
done

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# A small problem: 15 planes along Y, one box across the straight line.
cat > "$tmp/small.problem" <<'EOF'
uwmp-problem 1
cube_mm 10
bounds_mm -1000 -1000 -200  1000 1000 1200
box_mm 330 -380 440  370 -350 460
cube 20 -40 40
start_cube 40 -30 50
goal_cube 34 -44 40
start_rpy 0 3.14159265358979 0
goal_rpy 0 3.14159265358979 0
seed 1
deadline_ms 2000
EOF
if "$BIN/uwmp-plan" --json "$tmp/small.problem" > "$tmp/small.json" 2> "$tmp/plan.err" &&
   grep -q '"status": "ok"' "$tmp/small.json"; then
  ok "uwmp-plan plans the small problem"
else
  bad "uwmp-plan did not plan $tmp/small.problem: $(head -c 300 "$tmp/small.json" "$tmp/plan.err")"
  finish
fi
nwp=$("$PY" -c 'import json, sys; print(len(json.load(open(sys.argv[1]))["waypoints"]))' "$tmp/small.json")

# size_in FILE MIN MAX (bytes)
size_in() {
  local s
  s=$(stat -c %s "$1" 2>/dev/null) || { bad "$1: not written"; return; }
  if ((s >= $2 && s <= $3)); then ok "$(basename "$1"): $s bytes (expected $2..$3)"
  else bad "$(basename "$1"): $s bytes, expected $2..$3"; fi
}

# 1. The figures and the GIF, from a file.
out="$tmp/out"
if "$PY" $PLOT "$tmp/small.problem" "$tmp/small.json" --out "$out" --gif > "$tmp/paths" 2> "$tmp/err"; then
  ok "plot_plan.py draws the plan"
else
  bad "plot_plan.py failed: $(cat "$tmp/err")"
  finish
fi
expected="$out/small-fig11.png $out/small-fig11.svg $out/small-fig12.png $out/small-fig12.svg $out/small-timing.png $out/small-timing.svg $out/small-motion.gif"
if [[ $(tr '\n' ' ' < "$tmp/paths") == "$expected " ]]; then ok "it prints the paths it wrote"
else bad "printed paths: $(cat "$tmp/paths") (expected $expected)"; fi
size_in "$out/small-fig11.png" 40000 1500000
size_in "$out/small-fig12.png" 100000 3000000
size_in "$out/small-fig11.svg" 30000 3000000
size_in "$out/small-fig12.svg" 80000 6000000
size_in "$out/small-timing.png" 40000 1500000
size_in "$out/small-timing.svg" 30000 3000000
size_in "$out/small-motion.gif" 20000 3000000
if "$PY" - "$out" "$nwp" <<'EOF'
import sys
from PIL import Image
out, n = sys.argv[1], int(sys.argv[2])
for stem in ("fig11", "fig12", "timing"):
    im = Image.open(f"{out}/small-{stem}.png")
    assert im.format == "PNG" and im.width >= 800 and im.height >= 500, (stem, im.size)
    assert b"<svg" in open(f"{out}/small-{stem}.svg", "rb").read(2000), stem
gif = Image.open(f"{out}/small-motion.gif")
assert gif.format == "GIF" and gif.n_frames == n, (gif.n_frames, n)
EOF
then ok "PNGs, SVGs and the GIF ($nwp frames) are what they claim"
else bad "image formats or GIF frame count wrong"; fi

# 2. From stdin, PNG only.
if "$BIN/uwmp-plan" --json "$tmp/small.problem" | "$PY" $PLOT "$tmp/small.problem" - --out "$tmp/stdin" --types png > /dev/null 2>&1 &&
   [[ -s $tmp/stdin/small-fig11.png && -s $tmp/stdin/small-fig12.png && ! -e $tmp/stdin/small-fig11.svg ]]; then
  ok "reads the plan from stdin"
else bad "reading the plan from stdin"; fi

# 3. Obstacle domains as uwmp-plan counts them (Table I and a random scene).
tools/gen_scenes.py blobs --cubes 3000 --domains 12 --seed 7 > "$tmp/blobs.problem"
for p in tools/scenes/table1.problem "$tmp/blobs.problem"; do
  want=$("$BIN/uwmp-plan" --summary "$p" | grep -E '^(obstacles|  domain )' | sed 's/ (.*//; s/, from .*//')
  got=$("$PY" $PLOT --domains "$p")
  if [[ "$got" == "$want" ]]; then ok "domains of $(basename "$p") match uwmp-plan --summary"
  else bad "domains of $p: plot_plan says"$'\n'"$got"$'\n'"uwmp-plan says"$'\n'"$want"; fi
done

# 4. A plan without link points (a recorded trajectory carries joints only):
#    they come from uwmp-arm fk and must be the planner's.
if "$PY" - "$tmp/small.problem" "$tmp/small.json" "$BIN/uwmp-arm" <<'EOF'
import json, sys
sys.path.insert(0, "tools")
import numpy as np
import plot_plan as pp
prob, plan_path, arm = sys.argv[1:4]
d = json.load(open(plan_path))
for w in d["waypoints"]:
    del w["link_points_mm"]
    w["joints"] = w.pop("joints_rad")
d["status"] = 0
p = pp.load_problem(prob)
full = pp.load_plan(plan_path, "auto", p, arm)
bare = pp.load_plan_json("bare", json.dumps(d), p, arm)
assert bare.status == "ok", bare.status
err = np.abs(bare.links - full.links).max()
assert err < 1e-6, err
EOF
then ok "link points from uwmp-arm fk match the plan's (joints-only input)"
else bad "link points from uwmp-arm fk differ from the plan's"; fi

# 4b. The timing panel's trapezoids, rebuilt in Python from the joints,
#     time_s and the limits the plan carries: every segment is feasible, and
#     sampled densely no joint exceeds its speed limit, the cruise reaching it
#     only where it binds.
if "$PY" - "$tmp/small.problem" "$tmp/small.json" "$BIN/uwmp-arm" <<'EOF'
import json, sys
sys.path.insert(0, "tools")
import numpy as np
import plot_plan as pp
prob, plan_path, arm = sys.argv[1:4]
def d_ratio(path):
    return json.load(open(path))["peak_velocity_ratio"]
p = pp.load_problem(prob)
pl = pp.load_plan(plan_path, "auto", p, arm)
t, qd, feasible = pp.timed_motion(pl, per_segment=200)
assert len(feasible) == pl.n - 1 and feasible.all(), feasible
ratio = np.abs(qd) / np.asarray(pl.vmax)[None, :]
assert ratio.max() <= 1 + 1e-9, ratio.max()
assert abs(ratio.max() - d_ratio(plan_path)) < 1e-6, (ratio.max(), d_ratio(plan_path))
# tools/uwmp_timing.py's playback (mock_controller --execute) passes every
# waypoint at its time_s and stays on the straight joint segment
import uwmp_timing as ut
J = [list(map(float, q)) for q in pl.joints]
T = [float(x) for x in pl.time_s]
for i in range(pl.n):
    assert np.allclose(ut.joints_at(J, T, T[i]), J[i], atol=1e-12), i
for i in range(pl.n - 1):
    for u in (0.1, 0.37, 0.5, 0.9):
        q = np.array(ut.joints_at(J, T, T[i] + u * (T[i + 1] - T[i])))
        d = np.array(J[i + 1]) - np.array(J[i])
        k = int(np.argmax(np.abs(d)))
        s_ = (q[k] - J[i][k]) / d[k] if d[k] else 0.0
        assert 0 <= s_ <= 1 and np.allclose(q, np.array(J[i]) + s_ * d, atol=1e-9), (i, u)
# a plan made faster than the limits is caught
fast = pp.load_plan(plan_path, "auto", p, arm)
fast.time_s = fast.time_s / 3.0
assert not pp.timed_motion(fast)[2].all()
assert pl.time_s[0] == 0 and np.all(np.diff(pl.time_s) >= 0)
d = json.load(open(plan_path))
assert d["duration_s"] == pl.time_s[-1]
assert abs(d["peak_base_force_n"] - max(np.linalg.norm(pl.force, axis=1))) < 1e-12
EOF
then ok "the timing panel's trapezoids, rebuilt from time_s, are feasible, within the limits, at the planner's peak"
else bad "the timing panel's trapezoids rebuilt from time_s are infeasible or exceed a limit"; fi

# 5. Errors name the file, the line or field, and exit 2.
# expect_error DESCRIPTION PATTERN COMMAND...
expect_error() {
  local what=$1 pattern=$2 rc msg
  shift 2
  msg=$("$@" 2>&1 >/dev/null); rc=$?
  if ((rc == 2)) && grep -qF -- "$pattern" <<< "$msg"; then ok "$what: $msg"
  else bad "$what: exit $rc, message '$msg' (expected exit 2 and '$pattern')"; fi
}
sed 's/^box_mm .*/box_mm 330 -380 440  370 -350/' "$tmp/small.problem" > "$tmp/badbox.problem"
expect_error "bad box" "badbox.problem:4: box_mm: expected 6 numbers, got 5" \
  "$PY" $PLOT "$tmp/badbox.problem" "$tmp/small.json" --out "$tmp/x"
"$PY" -c 'import json, sys; d = json.load(open(sys.argv[1])); del d["waypoints"][2]["tip_mm"]; print(json.dumps(d))' \
  "$tmp/small.json" > "$tmp/notip.json"
expect_error "plan without a tip" "notip.json: waypoints[2].tip_mm: missing" \
  "$PY" $PLOT "$tmp/small.problem" "$tmp/notip.json" --out "$tmp/x"
echo '{"status": "ok", "waypoints": [' > "$tmp/trunc.json"
expect_error "truncated JSON" "trunc.json:2: json: not JSON" \
  "$PY" $PLOT "$tmp/small.problem" "$tmp/trunc.json" --out "$tmp/x"
expect_error "missing plan file" "nosuch.json: plan: cannot read" \
  "$PY" $PLOT "$tmp/small.problem" "$tmp/nosuch.json" --out "$tmp/x"

finish
