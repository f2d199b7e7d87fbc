#!/usr/bin/env bash
# Replay every saved fuzz input of tests/fuzz-regressions/ through its
# target (the file name starts with the target: fuzz_plan-NAME, ...), built
# without libFuzzer as $UWMP_BUILD/tests/replay_TARGET. A crash, a sanitizer
# report (SANITIZE= builds) or a failed check fails the test.
set -u
bindir=${1:-${UWMP_BUILD:-build}/tests}
cd "$(dirname "$0")/.."
n=0 bad=0
for f in tests/fuzz-regressions/*; do
  [ -f "$f" ] || continue
  name=$(basename "$f")
  case $name in README*|*.md) continue ;; esac
  target=${name%%-*}
  bin=$bindir/replay_$target
  if [ ! -x "$bin" ]; then echo "[  FAILED  ] $name: no $bin"; bad=$((bad + 1)); continue; fi
  n=$((n + 1))
  if ! "$bin" "$f" >/dev/null 2>"${TMPDIR:-/tmp}/uwmp-replay.$$"; then
    echo "[  FAILED  ] $name"
    head -20 "${TMPDIR:-/tmp}/uwmp-replay.$$"
    bad=$((bad + 1))
  else
    echo "[       OK ] $name"
  fi
done
rm -f "${TMPDIR:-/tmp}/uwmp-replay.$$"
echo "test_fuzz_regressions: $((n - bad)) of $n saved fuzz inputs replay cleanly"
((bad == 0))
