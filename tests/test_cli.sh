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

echo "[==========] test_cli: $pass passed, $fail failed"
test "$fail" -eq 0
