#!/usr/bin/env bash
# make install as a vehicle team uses it: stage an install into a temporary
# DESTDIR (PREFIX=/usr), check what it holds, then build and run a program
# outside the tree that plans Table I with pkg-config's flags alone, and run
# the installed programs (help, version, the KDL peer looked up in
# libexec/uwmp/).
set -u
BUILD=${UWMP_BUILD:-build}
MAKE=${MAKE:-make}
pass=0 fail=0
check() { # name, condition...
  local name=$1; shift
  if "$@"; then echo "[       OK ] $name"; pass=$((pass + 1)); else echo "[  FAILED  ] $name"; fail=$((fail + 1)); fi
}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
stage=$tmp/stage
version=$(cat VERSION)

SAN=${UWMP_SANITIZE:-}
$MAKE --no-print-directory -s install PREFIX=/usr DESTDIR="$stage" BUILD="$BUILD" SANITIZE="$SAN" > "$tmp/install.log" 2>&1; rc=$?
check "make install PREFIX=/usr DESTDIR=stage: exit 0" test $rc -eq 0
[ $rc -eq 0 ] || cat "$tmp/install.log"
u=$stage/usr
for f in bin/uwmpd bin/uwmp-plan bin/uwmp-arm bin/uwmp-bench lib/libuwmp.a lib/libuwmp_io.a lib/libuwmp_lcm.a \
         include/uwmp/uwmp.h include/uwmp/version.h include/uwmp/lcm/bridge.h lib/pkgconfig/uwmp.pc \
         share/uwmp/lcm_types/plan_request_t.lcm share/doc/uwmp/protocol.md share/doc/uwmp/problem-format.md \
         share/doc/uwmp/README.md share/man/man1/uwmpd.1 share/man/man1/uwmp-plan.1 \
         lib/systemd/system/uwmpd.service; do
  check "installed: $f" test -s "$u/$f"
done
check "every public header is installed" \
  test "$(ls include/uwmp/*.h | wc -l)" -eq "$(ls "$u"/include/uwmp/*.h | wc -l)"
check "every .lcm type is installed" \
  test "$(ls lcm_types/uwmp/*.lcm | wc -l)" -eq "$(ls "$u"/share/uwmp/lcm_types/*.lcm | wc -l)"
check "man pages name their program" grep -q '^\.TH UWMPD ' "$u/share/man/man1/uwmpd.1"
svc=$u/lib/systemd/system/uwmpd.service
check "uwmpd.service: Restart=on-failure, LimitMEMLOCK, an unprivileged user, ExecStart /usr/bin/uwmpd" \
  test -n "$(grep -x 'Restart=on-failure' "$svc")" -a -n "$(grep '^LimitMEMLOCK=' "$svc")" \
       -a -n "$(grep -E '^(DynamicUser=yes|User=)' "$svc")" -a -n "$(grep '^ExecStart=/usr/bin/uwmpd' "$svc")"
check "uwmpd.service: the real-time settings of docs/daemon.md, commented" \
  test -n "$(grep -E '^#.*--rt-priority' "$svc")" -a -n "$(grep '^#CPUSchedulingPolicy=fifo' "$svc")"

export PKG_CONFIG_PATH=$u/lib/pkgconfig PKG_CONFIG_SYSROOT_DIR=$stage
pcv=$(pkg-config --modversion uwmp 2>&1)
check "pkg-config --modversion uwmp = VERSION ($version)" test "$pcv" = "$version"
for prog in uwmpd uwmp-plan uwmp-arm uwmp-bench; do
  check "installed $prog --version = 'pkg-config --modversion uwmp'" test "$("$u/bin/$prog" --version)" = "$prog $pcv"
done
# The libraries are static only, so --static brings in Requires.private and
# Libs.private (ccd, lcm, -lstdc++ -lm).
flags=$(pkg-config --cflags --libs --static uwmp); rc=$?
check "pkg-config --cflags --libs --static uwmp: exit 0, names the stage" test $rc -eq 0 -a -n "$(echo "$flags" | grep -F -- "-I$u/include")"
${CC:-cc} -std=c11 -Wall -Wextra -Werror ${SAN:+-fsanitize=$SAN} tests/install/plan_table1.c $flags -o "$tmp/plan_table1" 2> "$tmp/cc.log"; rc=$?
check "a program outside the tree builds with pkg-config's flags alone" test $rc -eq 0
[ $rc -eq 0 ] || cat "$tmp/cc.log"
out=$("$tmp/plan_table1" tools/scenes/table1.problem 2>&1); rc=$?
check "it plans Table I: status ok, 51 waypoints, version $version ($out)" \
  test $rc -eq 0 -a "$out" = "status ok waypoints 51 version $version"

"$u/bin/uwmp-plan" --help > "$tmp/help"
check "installed uwmp-plan --help: no ../shared path, names share/doc/uwmp" \
  test -z "$(grep -F '../shared' "$tmp/help")" -a -n "$(grep -F 'share/doc/uwmp' "$tmp/help")"
"$u/bin/uwmp-plan" --no-times --json tools/scenes/table1.problem --deadline-ms 5000 > "$tmp/installed.json"
"$BUILD/bin/uwmp-plan" --no-times --json tools/scenes/table1.problem --deadline-ms 5000 > "$tmp/built.json"
check "installed uwmp-plan: the same bytes as the built one" cmp -s "$tmp/installed.json" "$tmp/built.json"
"$u/bin/uwmp-bench" ik --poses 200 --reps 1 --peer-poses 10 > "$tmp/ik.txt" 2>&1; rc=$?
if [ -x "$u/libexec/uwmp/uwmp-kdl-ik" ]; then
  check "installed uwmp-bench ik runs the KDL peer from libexec/uwmp/" test $rc -eq 0 -a -n "$(grep -F 'KDL ChainIkSolverPos_LMA' "$tmp/ik.txt")"
else
  check "installed uwmp-bench ik looks for its peer in libexec/uwmp/, not bin/" \
    test $rc -eq 0 -a -n "$(grep -F "/usr/bin/../libexec/uwmp/uwmp-kdl-ik" "$tmp/ik.txt")"
fi

echo "[==========] test_install: $pass passed, $fail failed"
test "$fail" -eq 0
