#!/usr/bin/env bash
# Run every test binary given, from the repository root; print cmocka's own
# summary lines and a total; fail if any test failed.
set -u
failed=()
for t in "$@"; do
  echo "== $(basename "$t")"
  if ! "$t"; then failed+=("$(basename "$t")"); fi
done
echo "== $(($# - ${#failed[@]})) of $# test programs passed"
if ((${#failed[@]})); then echo "FAILED: ${failed[*]}" >&2; exit 1; fi
