#!/usr/bin/env bash
# Run a command inside a private network namespace, so that LCM's udpm
# multicast cannot leave it: unshare -rn (a user and a network namespace,
# no privileges needed where the kernel allows them), then loopback up,
# multicast on, and the multicast group routed to it. Where the machine
# does not allow that, the command runs on the host as it is (every uwmp
# URL has ttl=0: the traffic stays on this host) and this script says so.
# UWMP_IN_NETNS is 1 inside, 0 after the fallback; set, nothing is re-done.
#   tools/netns.sh build/tests/test_lcm_e2e
set -u
if [ $# -eq 0 ]; then echo "usage: tools/netns.sh COMMAND [ARGS...]" >&2; exit 2; fi
if [ -n "${UWMP_IN_NETNS:-}" ]; then exec "$@"; fi
setup='ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo'
if unshare -rn sh -c "$setup" >/dev/null 2>&1; then
  export UWMP_IN_NETNS=1
  exec unshare -rn sh -c "$setup && exec \"\$@\"" sh "$@"
fi
echo "netns.sh: no private network namespace on this machine (unshare -rn or ip failed):" \
     "running '$1' on the host, LCM with ttl=0 (this host only)" >&2
export UWMP_IN_NETNS=0
exec "$@"
