#!/usr/bin/env bash
# The same bytes from every build a vehicle team may use: gcc at -O0, -O2
# and -O2 -march=native, clang at -O2 and -O2 -march=native. Each build goes
# to build/xb/NAME (clang builds the whole tree, programs and tests, under
# -Werror); then Table I's `uwmp-plan --json --no-times` (two seeds, a
# deadline no build reaches) and `--write` must be byte-identical across
# all of them. ISO C keeps floating-point contraction off (-std=c11), so
# FMA under -march=native must not change a result. gcc-d2q32 is the
# build with 32-bit distance cells (-DUWMP_D2Q_BITS=32, for cubes below
# 1.614 mm): the same plans too. gcc-jcache1 is the build with a one-slot
# joints cache in the chain search (-DUWMP_CHAIN_JOINT_CACHE=1: nearly every
# node's joints re-derived by the IK, chain.h): the cache changes the speed,
# never the plan.
#   tests/test_builds.sh [NAME...]     (make test-builds; run by .ci/run)
set -u
cd "$(dirname "$0")/.."
MAKE=${MAKE:-make}
JOBS=${UWMP_JOBS:-2}
pass=0 fail=0
check() { # name, condition...
  local name=$1; shift
  if "$@"; then echo "[       OK ] $name"; pass=$((pass + 1)); else echo "[  FAILED  ] $name"; fail=$((fail + 1)); fi
}
declare -A how=(
  [gcc-O0]="DEBUG=1"
  [gcc-O2]=""
  [gcc-native]="OPT=-O2 -march=native"
  [clang-O2]="CC=clang CXX=clang++"
  [clang-native]="CC=clang CXX=clang++ OPT=-O2 -march=native"
  [gcc-d2q32]="CPPFLAGS=-DUWMP_D2Q_BITS=32"
  [gcc-jcache1]="CPPFLAGS=-DUWMP_CHAIN_JOINT_CACHE=1"
)
names=("$@")
((${#names[@]})) || names=(gcc-O0 gcc-O2 gcc-native clang-O2 clang-native gcc-d2q32 gcc-jcache1)
command -v clang > /dev/null || UWMP_EXTRA_PKGS=clang tools/install-deps.sh
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
problem=tools/scenes/table1.problem
for n in "${names[@]}"; do
  b=build/xb/$n
  target=$b/bin/uwmp-plan
  [[ $n == clang-O2 ]] && target=all
  args=()
  read -r -a words <<< "${how[$n]}"
  # OPT takes the rest of the words (its value has a space).
  for ((i = 0; i < ${#words[@]}; i++)); do
    if [[ ${words[i]} == OPT=* ]]; then args+=("${words[*]:i}"); break; fi
    args+=("${words[i]}")
  done
  $MAKE --no-print-directory -s -j"$JOBS" BUILD="$b" "${args[@]}" "$target" > "$tmp/$n.log" 2>&1; rc=$?
  check "build $n (${how[$n]:-defaults}) of $target: exit 0" test $rc -eq 0
  [ $rc -eq 0 ] || { tail -20 "$tmp/$n.log"; continue; }
  for seed in 1 2; do
    "$b/bin/uwmp-plan" --json --no-times --deadline-ms 60000 --seed $seed "$problem" > "$tmp/$n.seed$seed.json"
  done
  "$b/bin/uwmp-plan" --write "$problem" > "$tmp/$n.problem"
done
ref=${names[0]}
for n in "${names[@]:1}"; do
  for seed in 1 2; do
    check "Table I seed $seed: $n gives the bytes of $ref" cmp -s "$tmp/$ref.seed$seed.json" "$tmp/$n.seed$seed.json"
  done
  check "--write: $n gives the bytes of $ref" cmp -s "$tmp/$ref.problem" "$tmp/$n.problem"
done
check "the plans are OK plans (not equal failures)" grep -q '"status": "ok"' "$tmp/$ref.seed1.json"
echo "[==========] test_builds: $pass passed, $fail failed"
test "$fail" -eq 0
