#!/usr/bin/env bash
# lcm-spy with the uwmp types on its CLASSPATH, so that every uwmp channel
# decodes. Needs a display (it is a Swing program).
#
#   tools/lcm-spy.sh [lcm-spy options, e.g. --lcm-url=URL]   (or: make spy)
#   tools/lcm-spy.sh --lcm-jar        print the lcm.jar that javac and lcm-spy use
#
# Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 17 rejects, so this
# uses the wrapper and jars of the venv's pip `lcm` (make venv), which take
# the user's CLASSPATH. The uwmp types come from `make lcm-java`
# (build/lcmgen/uwmp_types.jar).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/build/venv"
site=$(ls -d "$venv"/lib/python3*/site-packages 2>/dev/null | head -n 1 || true)

lcm_jar() {
  for j in "${site:+$site/share/java/lcm.jar}" /usr/share/java/lcm.jar; do
    [[ -n "$j" && -f "$j" ]] && { echo "$j"; return 0; }
  done
  echo "lcm-spy.sh: no lcm.jar: run 'make venv' (the pip lcm package ships it)" >&2
  return 1
}

if [[ ${1:-} == --lcm-jar ]]; then lcm_jar; exit; fi

types="$root/build/lcmgen/uwmp_types.jar"
if [[ ! -f "$types" ]]; then
  echo "lcm-spy.sh: $types is missing: run 'make lcm-java'" >&2
  exit 1
fi
wrapper="${site:+$site/bin/lcm-spy}"
if [[ -z "$wrapper" || ! -x "$wrapper" ]]; then
  echo "lcm-spy.sh: the venv's lcm-spy is missing: run 'make venv'" >&2
  exit 1
fi
if [[ -z "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]]; then
  echo "lcm-spy.sh: no display (DISPLAY is unset); lcm-spy is a GUI. Over ssh: ssh -X." >&2
  exit 1
fi
export CLASSPATH="$types${CLASSPATH:+:$CLASSPATH}"
exec "$wrapper" "$@"
