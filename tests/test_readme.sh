#!/usr/bin/env bash
# The README is true: every command of its ```sh blocks runs, in the order
# written, from the repository root, and exits 0 (tests/readme_commands.py
# extracts them, concrete twins in place of placeholders). Blocks that talk
# LCM run in a private network namespace (unshare -rn; loopback with
# multicast and a 239.0.0.0/8 route), with uwmpd started in it where the
# block needs a running daemon: no traffic leaves this machine.
set -u
cd "$(dirname "$0")/.."
# As a person types them: not with the settings of the make that runs this
# test (make test SANITIZE=... would pass SANITIZE on to every README make).
unset MAKEFLAGS MFLAGS MAKELEVEL MAKEOVERRIDES
pass=0 fail=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
python3 tests/readme_commands.py README.md > "$tmp/cmds.jsonl" || {
  echo "[  FAILED  ] README.md: its code blocks could not be read as commands (above)"
  echo "[==========] test_readme: 0 passed, 1 failed"; exit 1; }
NETNS_SETUP='ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo'
n=0
while IFS= read -r obj; do
  line=$(python3 -c 'import json,sys; print(json.loads(sys.argv[1])["line"])' "$obj")
  if [[ $obj == *'"not_run"'* ]]; then
    python3 -c 'import json,sys; o=json.loads(sys.argv[1]); print("[ NOT RUN  ] README.md:%d: %s (%s)" % (o["line"], o["not_run"], o["why"]))' "$obj"
    continue
  fi
  cmd=$(python3 -c 'import json,sys; print(json.loads(sys.argv[1])["cmd"])' "$obj")
  netns=$(python3 -c 'import json,sys; print(int(json.loads(sys.argv[1])["netns"]))' "$obj")
  daemon=$(python3 -c 'import json,sys; print(int(json.loads(sys.argv[1])["daemon"]))' "$obj")
  n=$((n + 1))
  log=$tmp/cmd$n.log
  start=$SECONDS
  if ((daemon)); then
    printf -v inner '%s && { build/bin/uwmpd --quiet & d=$!; sleep 0.5; bash -o pipefail -c %q; rc=$?; kill $d; wait $d; exit $rc; }' \
      "$NETNS_SETUP" "$cmd"
    timeout 900 unshare -rn bash -c "$inner" > "$log" 2>&1 < /dev/null; rc=$?
  elif ((netns)); then
    printf -v inner '%s && bash -o pipefail -c %q' "$NETNS_SETUP" "$cmd"
    timeout 900 unshare -rn bash -c "$inner" > "$log" 2>&1 < /dev/null; rc=$?
  else
    timeout 900 bash -o pipefail -c "$cmd" > "$log" 2>&1 < /dev/null; rc=$?
  fi
  where="README.md:$line: $cmd$( ((daemon)) && echo ' (netns, uwmpd running)' || { ((netns)) && echo ' (netns)'; })"
  if ((rc == 0)); then
    echo "[       OK ] $where ($((SECONDS - start)) s)"; pass=$((pass + 1))
  else
    echo "[  FAILED  ] $where: exit $rc"; tail -n 15 "$log" | sed 's/^/    /'; fail=$((fail + 1))
  fi
done < "$tmp/cmds.jsonl"
echo "[==========] test_readme: $pass passed, $fail failed"
test "$fail" -eq 0 -a "$pass" -gt 0
