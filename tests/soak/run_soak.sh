#!/usr/bin/env bash
# make soak: runs tests/soak/soak.py BUILD SOAK_S in a private network
# namespace with a loopback multicast route, as tests/run_all.sh does for the
# multicast tests, so a soak of hours neither sees nor floods the LAN.
set -u
build=${1:?usage: run_soak.sh BUILD SECONDS}
secs=${2:?usage: run_soak.sh BUILD SECONDS}
here=$(cd "$(dirname "$0")" && pwd)
if [ -z "${TARS_IN_NETNS:-}" ] && [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
    exec unshare -n env TARS_IN_NETNS=1 bash -c '
        ip link set lo up && ip link set lo multicast on &&
        ip route add 224.0.0.0/4 dev lo || { echo "soak: cannot set up loopback multicast"; exit 2; }
        exec python3 "$0" "$1" "$2"' "$here/soak.py" "$build" "$secs"
fi
ip route show 224.0.0.0/4 2>/dev/null | grep -q . ||
    echo "soak: warning: no multicast route in this namespace (as root: ip route add 224.0.0.0/4 dev lo)"
exec python3 "$here/soak.py" "$build" "$secs"
