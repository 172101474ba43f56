#!/usr/bin/env bash
# Re-takes docs/img/window_*.png: tars-lab --key and tars-client's window on
# an Xvfb of its own, driven by screenshots.script; ImageMagick's import
# grabs the screen at the moments the script comments name.
# Usage (as root, from the repository): docs/img/take_screenshots.sh [build]
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
img="$src/docs/img"
if [ -z "${TARS_IN_NETNS:-}" ] && [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
    exec unshare -n env TARS_IN_NETNS=1 bash -c '
        ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo &&
        exec "$0" "$@"' "$0" "$@"
fi
tmp=$(mktemp -d)
url="udpm://239.255.76.69:7713?ttl=0&recv_buf_size=4194304"
disp=:$((150 + $$ % 40))
Xvfb "$disp" -screen 0 1280x800x24 -nolisten tcp & xv=$!
trap 'kill $xv $lab $cl 2>/dev/null || true; rm -rf "$tmp"' EXIT
lab=0 cl=0
for _ in $(seq 50); do xdpyinfo -display "$disp" >/dev/null 2>&1 && break; sleep 0.1; done
"$build/bin/tars-keygen" --out "$tmp/key" >/dev/null
"$build/bin/tars-lab" --lcm "$url" --video scene --key "$tmp/key" > "$tmp/lab.log" 2>&1 & lab=$!
for _ in $(seq 200); do grep -q ready "$tmp/lab.log" && break; sleep 0.1; done
DISPLAY=$disp "$build/bin/tars-client" --lcm "$url" --calib "$src/firmware_shims/lab" \
    --key "$tmp/key" --plan "$tmp/plan.yaml" --script "$img/screenshots.script" \
    > "$tmp/client.log" 2>&1 & cl=$!
for _ in $(seq 300); do grep -q "first pair shown" "$tmp/client.log" && break; sleep 0.1; done
t0=$(( $(date +%s%N) / 1000000 ))
shot() { # shot MS NAME: at MS milliseconds after the first pair, 960 px wide
    while [ $(( $(date +%s%N) / 1000000 - t0 )) -lt "$1" ]; do sleep 0.05; done
    import -display "$disp" -window root "$tmp/$2.png"
    convert "$tmp/$2.png" -resize 960x -colors 200 "$img/$2.png"
}
shot 8000 window_main
shot 16000 window_preview
shot 23000 window_confirm
shot 32000 window_anaglyph
wait $cl || true
echo "take_screenshots: $(ls "$img"/window_*.png | wc -l) screenshots in $img"
