#!/usr/bin/env bash
# Run every fuzz target for a fixed time: fuzz/run.sh BUILD_FUZZ_DIR SECONDS [libFuzzer args...]
# From the repository root. Each target keeps its corpus in DIR/corpus/TARGET
# (grown across runs, never committed) and reads the seeds of DIR/corpus/seed.
# A crash, leak, timeout or sanitizer report stops that target, leaves the
# input in DIR/crash-TARGET-*, and makes this script fail after the others ran.
set -u
dir=$1 secs=$2
shift 2
failed=()
seed_of() { case $1 in fuzz_bridge) echo "$dir/corpus/seed/bridge" ;; *) echo "$dir/corpus/seed/problem" ;; esac; }
for t in fuzz_problem fuzz_bridge fuzz_plan; do
  log=$dir/$t.log
  mkdir -p "$dir/corpus/$t"
  echo "== $t: ${secs} s (log $log)"
  if "$dir/$t" "$dir/corpus/$t" "$(seed_of $t)" -max_total_time="$secs" -timeout=20 -rss_limit_mb=4096 \
       -max_len=8192 -print_final_stats=1 -artifact_prefix="$dir/crash-$t-" "$@" >"$log" 2>&1; then
    # The last status line (execs, coverage, features, corpus) and the totals.
    grep -E '^#[0-9]+' "$log" | tail -1
    grep -E 'stat::number_of_executed_units|stat::peak_rss_mb' "$log" | tr '\n' ' '; echo
  else
    failed+=("$t")
    grep -E 'ERROR|SUMMARY|fuzz check failed|Test unit written' "$log" | head -20 >&2
    echo "$t: FAILED (log $log); to keep the input as a regression test:" >&2
    echo "  cp $dir/crash-$t-<hash> tests/fuzz-regressions/$t-<name>" >&2
  fi
done
if ((${#failed[@]})); then echo "fuzz: FAILED: ${failed[*]}" >&2; exit 1; fi
echo "fuzz: every target ran ${secs} s without a finding"
