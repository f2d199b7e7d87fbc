#!/usr/bin/env bash
# make demo: the whole loop over LCM on the paper's Table I problem.
# Starts uwmpd (its own channel prefix, so nothing else on the network is
# disturbed), runs the mock vehicle controller (scene, request, execution,
# a moving obstacle and the replan), draws the trajectory the daemon sent,
# and stops the daemon. Leaves nothing running.
set -u
cd "$(dirname "$0")/.."
PROBLEM=${1:-tools/scenes/table1.problem}
OUT=${DEMO:-build/demo}
PY=build/venv/bin/python
PREFIX="UWMPDEMO$$_"
mkdir -p "$OUT"

build/bin/uwmpd --channel-prefix "$PREFIX" 2> "$OUT/uwmpd.log" &   # one log line per request
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null; wait $daemon 2>/dev/null' EXIT

echo "== uwmpd (pid $daemon, channels ${PREFIX}*) and the mock vehicle controller"
rc=0
$PY tools/mock_controller.py --channel-prefix "$PREFIX" --execute --rate-hz 200 --moving-obstacle --shift-mm 0 0 -30 \
    --save-json "$OUT/table1.json" "$PROBLEM" || rc=$?
echo "== the trajectory uwmpd sent, drawn"
$PY tools/plot_plan.py "$PROBLEM" "$OUT/table1.json" --out "$OUT" --gif || rc=${rc:-$?}
kill -TERM $daemon 2>/dev/null
wait $daemon 2>/dev/null
status=$?
trap - EXIT
echo "== uwmpd stopped (exit $status); its log: $OUT/uwmpd.log"
# The log the demo points at must say what uwmpd did (one line per scene and request).
if [ ! -s "$OUT/uwmpd.log" ]; then echo "demo: $OUT/uwmpd.log is empty" >&2; rc=1; fi
exit $rc
