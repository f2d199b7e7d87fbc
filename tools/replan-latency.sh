#!/usr/bin/env bash
# The moving-obstacle replan over LCM, N times (issue 13): a fresh uwmpd
# on its own channel prefix, then N runs of the mock vehicle controller,
# each sending the scene, a plan request, box 0 moved by SHIFT mm and the
# replan from the current joints; prints each scene-publish-to-reply time
# and the median. Run it inside a private network namespace:
#   tools/netns.sh tools/replan-latency.sh [N=15] [PROBLEM] [SHIFT="0 0 -30"]
# UWMPD=path/to/uwmpd measures another build (default build/bin/uwmpd).
set -u
cd "$(dirname "$0")/.."
N=${1:-15}
PROBLEM=${2:-tools/scenes/table1.problem}
read -r -a SHIFT <<< "${3:-0 0 -30}"
PY=build/venv/bin/python
PREFIX="UWMPRPL$$_"
log=$(mktemp)
"${UWMPD:-build/bin/uwmpd}" --channel-prefix "$PREFIX" 2> "$log" &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null; wait $daemon 2>/dev/null; rm -f "$log"' EXIT
times=()
for ((i = 1; i <= N; i++)); do
  out=$($PY tools/mock_controller.py --channel-prefix "$PREFIX" --rate-hz 0 --moving-obstacle \
          --shift-mm "${SHIFT[@]}" "$PROBLEM" 2>&1)
  line=$(printf '%s\n' "$out" | grep -o 'joints: [0-9.]* ms' | grep -o '[0-9.]*')
  if [ -z "$line" ]; then
    echo "replan-latency: run $i gave no replan time; the mock controller said:" >&2
    printf '%s\n' "$out" | tail -5 | sed 's/^/  /' >&2
    exit 1
  fi
  times+=("$line")
  echo "run $i: $line ms"
done
printf '%s\n' "${times[@]}" | sort -n | awk '{a[NR] = $1} END {
  m = NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2
  printf "replan over LCM: median %.3f ms, min %.3f, max %.3f over %d runs\n", m, a[1], a[NR], NR }'
# Each run sends two requests, the plan and the replan: uwmpd's plan_us of every second one.
grep ': request ' "$log" | awk 'NR % 2 == 0' | grep -o 'plan_us [0-9]*' | awk '{print $2}' | sort -n |
  awk '{a[NR] = $1} END { if (NR) printf "uwmpd plan_us of the replans: median %d us over %d\n", a[int((NR + 1) / 2)], NR }'
