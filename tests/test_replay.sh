#!/usr/bin/env bash
# `make replay` tested (issue 14): a session is recorded with lcm-logger
# (uwmpd + the mock controller on Table I: scene, request, execution, the
# moving obstacle and the replan), then tools/replay.py plays the
# controller's side into a fresh uwmpd and must find every reply identical
# (times aside); a copy of the log with one recorded joint angle changed
# must be reported as different (exit 1). Runs in a private network
# namespace when the machine allows it (tools/netns.sh).
set -u
cd "$(dirname "$0")/.."
if [ -z "${UWMP_IN_NETNS:-}" ]; then exec tools/netns.sh "$0" "$@"; fi
PY=build/venv/bin/python
dir=$(mktemp -d /tmp/uwmp-replay.XXXXXX)
daemon= logger=
cleanup() {
  [ -n "$logger" ] && kill -INT "$logger" 2>/dev/null
  [ -n "$daemon" ] && kill -TERM "$daemon" 2>/dev/null
  wait 2>/dev/null
  rm -rf "$dir"
}
trap cleanup EXIT
fail() { echo "[  FAILED  ] $*"; echo "test_replay: FAILED: $*" >&2; for f in "$dir"/*.log "$dir"/out/uwmpd.log; do [ -f "$f" ] && { echo "---- $f" >&2; tail -20 "$f" >&2; }; done; exit 1; }
for need in lcm-logger lcm-logplayer; do command -v $need >/dev/null || fail "$need is missing (Debian's liblcm-bin)"; done
[ -x $PY ] || fail "$PY is missing (make venv)"

prefix="RECT$$_"
build/bin/uwmpd --channel-prefix "$prefix" --quiet 2> "$dir/uwmpd.log" &
daemon=$!
lcm-logger -c "${prefix}.*" "$dir/session.lcmlog" > "$dir/logger.log" 2>&1 &
logger=$!
sleep 0.5
$PY tools/mock_controller.py --channel-prefix "$prefix" --execute --rate-hz 200 --moving-obstacle --shift-mm 0 0 -30 \
  tools/scenes/table1.problem > "$dir/mock.log" 2>&1 || fail "the mock controller failed"
sleep 0.3
kill -INT "$logger"; wait "$logger" 2>/dev/null; logger=
kill -TERM "$daemon"; wait "$daemon" 2>/dev/null; daemon=
echo "== recorded: $(grep -c 'request' "$dir/mock.log") reply lines from the mock controller"

out=$($PY tools/replay.py --out "$dir/out" "$dir/session.lcmlog" 2>&1); rc=$?
echo "$out"
[ $rc -eq 0 ] || fail "replay of an unchanged session: exit $rc"
echo "$out" | grep -Eq ' [1-9][0-9]* identical' || fail "nothing compared"
echo "[       OK ] an unchanged session replays identically (times aside)"

# One recorded joint angle changed by 1e-9 rad: a difference.
$PY - "$dir/session.lcmlog" "$dir/tampered.lcmlog" <<'PY' || fail "could not write the tampered log"
import sys
sys.path.insert(0, "build/lcmgen/python")
import lcm
from uwmp import trajectory_t
src, dst = sys.argv[1], sys.argv[2]
out = lcm.EventLog(dst, "w", overwrite=True)
done = False
for e in lcm.EventLog(src, "r"):
    data = e.data
    if not done and e.channel.endswith("TRAJECTORY"):
        t = trajectory_t.decode(data)
        if t.num_waypoints > 1:
            j = list(t.waypoints[1].joints)
            j[0] += 1e-9
            t.waypoints[1].joints = j
            data = t.encode()
            done = True
    out.write_event(e.timestamp, e.channel, data)
out.close()
sys.exit(0 if done else 1)
PY
out=$($PY tools/replay.py --out "$dir/out2" "$dir/tampered.lcmlog" 2>&1); rc=$?
echo "$out" | tail -3
[ $rc -eq 1 ] || fail "replay of a tampered log: exit $rc, expected 1"
echo "$out" | grep -q 'waypoint 1: joints' || fail "the changed joint was not named"
echo "[       OK ] a recorded joint changed by 1e-9 rad is found and named"
echo "test_replay: passed (an unchanged session replays identically; a changed joint is found)"
