#!/usr/bin/env bash
# uwmp-plan as a program: exit statuses, help, errors naming file:line: key,
# and the same bytes for the same problem and seed.
set -u
PLAN=${UWMP_PLAN:-build/bin/uwmp-plan}
pass=0 fail=0
check() { # name, condition...
  local name=$1; shift
  if "$@"; then echo "[       OK ] $name"; pass=$((pass + 1)); else echo "[  FAILED  ] $name"; fail=$((fail + 1)); fi
}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

"$PLAN" --help > "$tmp/help" 2>&1; rc=$?
check "--help exits 0 and names --json" test $rc -eq 0 -a -n "$(grep -- --json "$tmp/help")"

# A generous deadline, so that no GA is cut short (planes_cut stays 0).
"$PLAN" --json --no-times --deadline-ms 5000 tools/scenes/table1.problem > "$tmp/a.json"; rc=$?
check "Table I plans: exit 0, status ok" test $rc -eq 0 -a -n "$(grep '"status": "ok"' "$tmp/a.json")"
"$PLAN" --json --no-times --deadline-ms 5000 tools/scenes/table1.problem > "$tmp/b.json"
check "same problem and seed: the same bytes" cmp -s "$tmp/a.json" "$tmp/b.json"
check "no GA was cut by the deadline" grep -q "\"planes_cut\": 0" "$tmp/a.json"
"$PLAN" --json --no-times --seed 2 tools/scenes/table1.problem > "$tmp/c.json"
check "another seed: still a valid plan" grep -q '"status": "ok"' "$tmp/c.json"

printf 'uwmp-problem 1\nbounds_mm 0 0 0 100 100 100\nbox_mm 1 2 3 4 5\n' > "$tmp/bad.problem"
"$PLAN" "$tmp/bad.problem" > /dev/null 2> "$tmp/err"; rc=$?
check "bad file: exit 2, the error names file:line: key" \
  test $rc -eq 2 -a -n "$(grep -F "$tmp/bad.problem:3: box_mm: expected 6 numbers" "$tmp/err")"

printf 'uwmp-problem 1\nbounds_mm -1000 -1000 -200 1000 1000 1200\nstart_cube 40 -30 60\ngoal_cube 25 -80 15\ncube 25 -80 15\n' > "$tmp/blocked.problem"
"$PLAN" --json "$tmp/blocked.problem" > "$tmp/blocked.json"; rc=$?
check "goal in an obstacle: exit 3, JSON still printed, goal_blocked" \
  test $rc -eq 3 -a -n "$(grep '"status": "goal_blocked"' "$tmp/blocked.json")"

"$PLAN" --seed -4 tools/scenes/table1.problem > /dev/null 2>&1; rc=$?
check "bad option value: exit 2" test $rc -eq 2

# ---- issue 15: the items a new user met ----
T1=tools/scenes/table1.problem
ok_head='uwmp-problem 1\nbounds_mm -1000 -1000 -200 1000 1000 1200\nstart_cube 40 -30 60\ngoal_cube 25 -80 15\n'

# --write: plain numbers where they are shorter, and a bit-exact round trip.
"$PLAN" --write "$T1" > "$tmp/w1.problem"; rc=$?
check "--write: exit 0, 'cube_mm 10', not 1e+01" test $rc -eq 0 -a -n "$(grep -x 'cube_mm 10' "$tmp/w1.problem")"
check "--write: bounds_mm -1000 -1000 -200 1000 1000 1200" grep -qx 'bounds_mm -1000 -1000 -200 1000 1000 1200' "$tmp/w1.problem"
check "--write: deadline_ms 50" grep -qx 'deadline_ms 50' "$tmp/w1.problem"
check "--write: no number in exponent form where a plain one is shorter" \
  test -z "$(grep -E '(^| )-?[0-9](\.[0-9]+)?e[+-]0?[0-9]( |$)' "$tmp/w1.problem")"
"$PLAN" --write "$tmp/w1.problem" > "$tmp/w2.problem"
check "--write of what --write wrote: the same bytes" cmp -s "$tmp/w1.problem" "$tmp/w2.problem"
printf "${ok_head}alpha 0.1 0.30000000000000004 1e-300\n" > "$tmp/odd.problem"
"$PLAN" --write "$tmp/odd.problem" > "$tmp/odd1.problem"
check "--write keeps 0.30000000000000004 and 1e-300 exactly" \
  grep -qx 'alpha 0.1 0.30000000000000004 1e-300' "$tmp/odd1.problem"

# Range errors print the range as written: [0.1, 100000], not 0.10000000000000001.
printf "${ok_head}cube_mm 0.01\n" > "$tmp/cube.problem"
"$PLAN" "$tmp/cube.problem" > /dev/null 2> "$tmp/err"; rc=$?
check "cube_mm 0.01: exit 2, 'value 0.01 is outside [0.1, 100000]' at file:line" \
  test $rc -eq 2 -a -n "$(grep -F "$tmp/cube.problem:5: cube_mm: value 0.01 is outside [0.1, 100000]" "$tmp/err")"

# Cubes too small for the 16-bit distance field: exit 2 at cube_mm's line,
# naming the build option that lifts it (an obstacle makes the field).
printf "${ok_head}cube_mm 1\nbox_mm 0 0 0 10 10 10\n" > "$tmp/cube1.problem"
"$PLAN" "$tmp/cube1.problem" > /dev/null 2> "$tmp/err"; rc=$?
check "cube_mm 1: exit 2, file:5: cube_mm: ... UWMP_D2Q_BITS=32" \
  test $rc -eq 2 -a -n "$(grep -F "$tmp/cube1.problem:5: cube_mm: " "$tmp/err" | grep -F UWMP_D2Q_BITS=32)"

# A bad start_joints: exit 2 and file:line: key: on stderr, as every input error.
printf "${ok_head}start_joints 9 0 0 0 0 0 0\n" > "$tmp/joints.problem"
"$PLAN" "$tmp/joints.problem" > /dev/null 2> "$tmp/err"; rc=$?
check "start_joints outside the limits: exit 2, file:5: start_joints: joint 1" \
  test $rc -eq 2 -a -n "$(grep -F "$tmp/joints.problem:5: start_joints: joint 1" "$tmp/err")"
"$PLAN" --json "$tmp/joints.problem" > "$tmp/joints.json" 2> "$tmp/err"; rc=$?
check "start_joints with --json: bad_request JSON and the file:line error" \
  test $rc -eq 2 -a -n "$(grep '"status": "bad_request"' "$tmp/joints.json")" -a -n "$(grep -F "joints.problem:5: start_joints:" "$tmp/err")"

# Control characters of a bad line are shown escaped, never sent raw.
printf 'uwmp-problem 1\n\033[31mred 1\n' > "$tmp/esc.problem"
"$PLAN" "$tmp/esc.problem" > /dev/null 2> "$tmp/err"; rc=$?
check "garbage key with ESC: exit 2, shown as \\x1b, no raw ESC on stderr" \
  test $rc -eq 2 -a -n "$(grep -F 'esc.problem:2: \x1b[31mred: unknown key' "$tmp/err")" -a -z "$(tr -d -c '\033' < "$tmp/err")"

# A UTF-8 byte order mark before the version line is accepted.
printf '\357\273\277' > "$tmp/bom.problem"; cat "$T1" >> "$tmp/bom.problem"
"$PLAN" --check "$tmp/bom.problem" 2> "$tmp/err"; rc=$?
check "UTF-8 BOM: the file is read (--check exits 0)" test $rc -eq 0 -a ! -s "$tmp/err"
"$PLAN" --write "$tmp/bom.problem" | cmp -s - "$tmp/w1.problem"
check "UTF-8 BOM: the same problem as without it" test $? -eq 0

# '-' reads standard input; errors then name "stdin".
"$PLAN" --write - < "$T1" | cmp -s - "$tmp/w1.problem"
check "'-' reads the problem from standard input" test $? -eq 0
"$PLAN" - < "$tmp/bad.problem" > /dev/null 2> "$tmp/err"; rc=$?
check "'-' with a bad problem: exit 2, stdin:3: box_mm:" test $rc -eq 2 -a -n "$(grep -F 'stdin:3: box_mm:' "$tmp/err")"

# A directory is named as one.
"$PLAN" "$tmp" > /dev/null 2> "$tmp/err"; rc=$?
check "a directory: exit 2, 'Is a directory'" test $rc -eq 2 -a -n "$(grep -F "$tmp: file: cannot read: Is a directory" "$tmp/err")"

# --json --summary is JSON; --json with a mode that prints no plan is refused.
"$PLAN" --json --summary "$T1" > "$tmp/summary.json"; rc=$?
check "--json --summary: exit 0 and a JSON object with domains and the field box" \
  test $rc -eq 0 -a -n "$(grep '"domains": 2,' "$tmp/summary.json")" -a "$(head -c1 "$tmp/summary.json")" = "{"
if command -v python3 > /dev/null; then
  python3 -c 'import json, sys; json.load(open(sys.argv[1]))' "$tmp/summary.json" 2> /dev/null
  check "--json --summary parses as JSON" test $? -eq 0
fi
"$PLAN" --json --path-only "$T1" > /dev/null 2> "$tmp/err"; rc=$?
check "--json --path-only: refused, exit 2, saying why" test $rc -eq 2 -a -n "$(grep -F -- '--json' "$tmp/err")"

# A failed plan has no waypoints: no "smallest link clearance" of 0.0 mm.
"$PLAN" "$tmp/blocked.problem" > "$tmp/blocked.txt"; rc=$?
check "goal_blocked in text: exit 3, 'waypoints    none', no clearance line" \
  test $rc -eq 3 -a -n "$(grep '^waypoints    none' "$tmp/blocked.txt")" -a -z "$(grep 'smallest link clearance' "$tmp/blocked.txt")"

# --version: the library's version, the same for every program (VERSION).
want="$(cat VERSION)"
for prog in uwmp-plan uwmp-arm uwmp-bench uwmpd; do
  got=$("$(dirname "$PLAN")/$prog" --version 2>&1); rc=$?
  check "$prog --version: '$prog $want'" test $rc -eq 0 -a "$got" = "$prog $want"
done
"$PLAN" --help > "$tmp/help"
check "--help names no ../shared path" test -z "$(grep -F '../shared' "$tmp/help")"

# uwmp-bench: one option parser; a bad number is refused by name.
BENCH="$(dirname "$PLAN")/uwmp-bench"
for sub in scene path plan astar record; do
  "$BENCH" $sub --runs abc "$T1" > /dev/null 2> "$tmp/err"; rc=$?
  check "uwmp-bench $sub --runs abc: exit 2, names --runs" test $rc -eq 2 -a -n "$(grep -F -- "--runs: 'abc'" "$tmp/err")"
done
"$BENCH" ik --poses 0 > /dev/null 2> "$tmp/err"; rc=$?
check "uwmp-bench ik --poses 0: exit 2, names --poses" test $rc -eq 2 -a -n "$(grep -F -- "--poses: '0'" "$tmp/err")"
"$BENCH" scene --help > /dev/null; rc=$?
check "uwmp-bench scene --help: exit 0" test $rc -eq 0
"$BENCH" scene --runs 2 "$T1" > "$tmp/bench.txt"; rc=$?
check "uwmp-bench scene --runs 2: exit 0, one row for Table I" test $rc -eq 0 -a -n "$(grep -F 'table1.problem' "$tmp/bench.txt")"

echo "[==========] test_cli: $pass passed, $fail failed"
test "$fail" -eq 0
