#!/usr/bin/env bash
# make demo: the emulated robot site (tars-lab, arm moving) and a headless
# client for a few seconds; composited PNG pairs land in build/demo/.
# As root it runs inside a private network namespace, so no multicast packet
# can leave the machine; otherwise on this host's loopback with ttl=0.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
out="$build/demo"
url="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"

if [ -z "${TARS_IN_NETNS:-}" ] && [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
    exec unshare -n env TARS_IN_NETNS=1 bash -c '
        ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo &&
        exec "$0" "$@"' "$0" "$@"
fi

rm -rf "$out" && mkdir -p "$out"
echo "demo: starting tars-lab (PUMA emulator, two emulated cameras filming it, tars-server)"
"$build/bin/tars-lab" --lcm "$url" --motion demo --video scene > "$out/lab.log" 2>&1 &
lab=$!
trap 'kill $lab 2>/dev/null; wait $lab 2>/dev/null || true' EXIT
for _ in $(seq 100); do
    grep -q ready "$out/lab.log" && break
    kill -0 $lab 2>/dev/null || { cat "$out/lab.log"; echo "demo: tars-lab failed"; exit 1; }
    sleep 0.1
done
echo "demo: tars-client --headless: 12 pairs, one every 10 (about 4 s at 30 fps)"
"$build/bin/tars-client" --headless --lcm "$url" --calib "$src/firmware_shims/lab" \
    --out "$out" --count 12 --every 10 --save-raw
kill $lab; wait $lab || true
trap - EXIT
n=$(ls "$out"/pair_*_left.png | wc -l)
echo
echo "demo: $n composited stereo pairs in $out/"
echo "      pair_NNNNNN_left.png / _right.png (phantom arm over the emulated video),"
echo "      *_raw.png (the video as received), pairs.csv (timestamps, joint states),"
echo "      lab.log (tars-lab and tars-server output)"
