#!/usr/bin/env bash
# Install, from Debian's packages, whatever uwmp needs that is missing.
# Idempotent; quiet when nothing is missing; works as root or through sudo.
#   tools/install-deps.sh            runtime + build + test dependencies
#   tools/install-deps.sh --check    only list what is missing (exit 1 if any)
#   UWMP_EXTRA_PKGS="a b" tools/install-deps.sh   also install these (bench/fuzz targets use it)
set -euo pipefail

PKGS=(
  build-essential     # gcc, g++, make
  pkg-config          # the Makefile finds every library through it
  libeigen3-dev       # eigen3: the linalg shim
  libccd-dev          # ccd: exact contact checks
  libcmocka-dev       # cmocka: host-side tests
  liblcm-dev          # lcm: the daemon's transport
  libglib2.0-dev      # lcm.pc requires glib-2.0 and gthread-2.0
  liblcm-bin          # lcm-gen, lcm-logger
  default-jdk-headless # lcm-spy (Java) and lcm-gen --java
  python3-venv        # build/venv for the Python tools
  help2man            # make install: man pages from --help
  python3-tqdm        # progress bars of the long Python tools run by the system python3
)
# shellcheck disable=SC2206
PKGS+=( ${UWMP_EXTRA_PKGS:-} )

missing=()
for p in "${PKGS[@]}"; do
  # dpkg-query prints "install ok installed" only for a package that is fully installed.
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  if [[ "$status" != "install ok installed" ]]; then
    # A virtual/alternative package may be satisfied by another (e.g. a JDK already present).
    case "$p" in
      default-jdk-headless) command -v javac >/dev/null 2>&1 && continue ;;
      python3-venv) python3 -c 'import venv, ensurepip' >/dev/null 2>&1 && continue ;;
    esac
    missing+=("$p")
  fi
done

if [[ ${1:-} == --check ]]; then
  if ((${#missing[@]})); then echo "missing: ${missing[*]}"; exit 1; fi
  exit 0
fi

((${#missing[@]})) || exit 0

if [[ $(id -u) -eq 0 ]]; then SUDO=(); else SUDO=(sudo -n); fi
echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
# Refresh the package lists only when a plain install cannot find a package.
if ! "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" </dev/null >/dev/null; then
  "${SUDO[@]}" apt-get update -qq </dev/null >/dev/null
  "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" </dev/null >/dev/null
fi
