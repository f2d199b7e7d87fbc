#!/usr/bin/env bash
# make test's runner: every test program given (cmocka binaries and shell
# scripts), from the repository root. One line per program with its case
# count and time; the program's whole output (its stdout and stderr, in
# order) in build/tests/logs/NAME.log, shown when it fails, a failed cmocka
# program run once more with cmocka's messages on stdout into that log;
# JUnit XML per program in build/tests/junit/NAME.xml (cmocka's own
# CMOCKA_MESSAGE_OUTPUT=xml for the C tests; the scripts' [ OK ] / [ FAILED ]
# lines for the others); a last line "N cases in M programs passed".
set -u
out=${UWMP_BUILD:-build}/tests
logs=$out/logs junit=$out/junit
mkdir -p "$logs" "$junit"
rm -f "$junit"/*.xml
failed=() cases_total=0 failed_cases=0
# Line-buffered stdout, so that a program's stdout and stderr keep their order
# in its log. Not under a sanitizer: stdbuf works by LD_PRELOAD, which ASan
# refuses ("ASan runtime does not come first").
linebuf=
[[ -z ${UWMP_SANITIZE:-} ]] && command -v stdbuf > /dev/null && linebuf="stdbuf -oL -eL"

# Cases of a script's log: lines "[       OK ] name" and "[  FAILED  ] name".
script_junit() { # name log xml seconds
  awk -v name="$1" -v t="$4" '
    function esc(s) { gsub(/&/, "\\&amp;", s); gsub(/</, "\\&lt;", s); gsub(/>/, "\\&gt;", s); gsub(/"/, "\\&quot;", s); return s }
    /^\[       OK \] / { n++; c[n] = esc(substr($0, 14)); f[n] = 0 }
    /^\[  FAILED  \] / { n++; c[n] = esc(substr($0, 14)); f[n] = 1; nf++ }
    END {
      printf "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<testsuites>\n"
      printf "  <testsuite name=\"%s\" time=\"%s\" tests=\"%d\" failures=\"%d\" errors=\"0\" skipped=\"0\" >\n", name, t, n, nf
      for (i = 1; i <= n; i++) {
        printf "    <testcase name=\"%s\" >\n", c[i]
        if (f[i]) printf "      <failure message=\"%s\" />\n", c[i]
        printf "    </testcase>\n"
      }
      printf "  </testsuite>\n</testsuites>\n"
    }' "$2" > "$3"
}

# "tests failures+errors" of a JUnit file (the first testsuite of each program).
junit_counts() {
  awk '/<testsuite / { for (i = 1; i <= NF; i++) { split($i, kv, "="); gsub(/"/, "", kv[2]);
         if (kv[1] == "tests") t += kv[2]; if (kv[1] == "failures" || kv[1] == "errors") f += kv[2] } }
       END { print t + 0, f + 0 }' "$1"
}

for t in "$@"; do
  name=$(basename "$t" .sh)
  log=$logs/$name.log xml=$junit/$name.xml
  start=$(date +%s.%N)
  case $t in
    *.sh) "$t" > "$log" 2>&1; rc=$? ;;
    *) CMOCKA_MESSAGE_OUTPUT=xml CMOCKA_XML_FILE=$xml $linebuf "$t" > "$log" 2>&1; rc=$? ;;
  esac
  secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  [[ $t == *.sh || ! -s $xml ]] && script_junit "$name" "$log" "$xml" "$secs"
  read -r n nf < <(junit_counts "$xml")
  cases_total=$((cases_total + n))
  if ((rc != 0 || nf != 0 || n == 0)); then
    failed+=("$name") failed_cases=$((failed_cases + (nf > 0 ? nf : 1)))
    printf 'FAIL  %-26s %4d cases, %d failed  %6.1f s  (exit %d)\n' "$name" "$n" "$nf" "$secs" "$rc"
    if [[ $t != *.sh ]]; then # once more, cmocka's own messages on stdout (the tests are deterministic)
      { echo "---- again, CMOCKA_MESSAGE_OUTPUT=stdout:"; CMOCKA_MESSAGE_OUTPUT=stdout $linebuf "$t" 2>&1; } >> "$log"
    fi
    echo "---- $log"; tail -n 80 "$log"; echo "----"
    [[ -s $xml ]] && grep -B1 -A2 '<failure' "$xml" | head -40
  else
    printf 'ok    %-26s %4d cases  %6.1f s\n' "$name" "$n" "$secs"
  fi
done
if ((${#failed[@]})); then
  echo "FAILED: ${failed[*]} ($failed_cases of $cases_total cases in ${#failed[@]} of $# programs; logs in $logs)"
  echo "tests: $((cases_total - failed_cases)) passed, $failed_cases failed"
  exit 1
fi
echo "$cases_total cases in $# programs passed (JUnit XML: $junit/)"
echo "tests: $cases_total passed, 0 failed"
