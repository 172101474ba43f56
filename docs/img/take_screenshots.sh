#!/usr/bin/env bash
# Re-takes docs/img/window_*.png: tars-lab --key and tars-client's window on
# an Xvfb of its own, driven by screenshots.script; ImageMagick's import
# grabs the screen whenever the client logs "note ...: shot NAME". Then two
# more: the phantom with J5 beyond its limit (--phantom), and --fullscreen
# --display 1 on a second X screen (an HMD's), next to the first.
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
xv=0 lab=0 cl=0
trap 'kill $cl $lab $xv 2>/dev/null || true; rm -rf "$tmp"' EXIT
xstart() { # xstart SCREEN_ARGS...: a fresh Xvfb on $disp
    [ "$xv" = 0 ] || { kill $xv; wait $xv 2>/dev/null || true; }
    Xvfb "$disp" "$@" -nolisten tcp & xv=$!
    for _ in $(seq 50); do xdpyinfo -display "$disp" >/dev/null 2>&1 && break; sleep 0.1; done
}
client() { # client LOG ARGS...: the window in the background, waits for video
    local log=$1; shift
    (cd "$src" && DISPLAY=$disp exec "$build/bin/tars-client" --lcm "$url" \
        --calib "$src/firmware_shims/lab" "$@") > "$log" 2>&1 & cl=$!
    for _ in $(seq 600); do grep -q "first pair shown" "$log" && return 0; sleep 0.1; done
    echo "take_screenshots: no video in the window:"; cat "$log"; exit 1
}
shot() { # shot NAME: the whole X screen (scaled down at the end: on a loaded
    # machine convert is slow, and the next moment must not be missed)
    import -display "$disp" -window root "$tmp/$1.png"
    echo "take_screenshots: $1.png"
}
scale_all() { # every shot taken, 960 px wide, into docs/img
    for f in "$tmp"/window_*.png; do
        convert "$f" -resize 960x -colors 220 "$img/$(basename "$f")"
    done
}
xstart -screen 0 1280x800x24
"$build/bin/tars-keygen" --out "$tmp/key" >/dev/null
"$build/bin/tars-lab" --lcm "$url" --video scene --key "$tmp/key" > "$tmp/lab.log" 2>&1 & lab=$!
for _ in $(seq 300); do grep -q ready "$tmp/lab.log" && break; sleep 0.1; done
client "$tmp/client.log" --key "$tmp/key" --plan "$tmp/plan.yaml" \
    --script "$img/screenshots.script"
# Each "note shot NAME" line: grab the screen once the next frames are up.
taken=0
while kill -0 $cl 2>/dev/null; do
    mapfile -t names < <(sed -n 's/.*note at [0-9]* us: shot \([a-z_]*\).*/\1/p' "$tmp/client.log")
    while [ $taken -lt ${#names[@]} ]; do
        sleep 0.3
        shot "${names[$taken]}"
        taken=$((taken + 1))
    done
    sleep 0.1
done
wait $cl || true
cp "$tmp/client.log" "${TMPDIR:-/tmp}/take_screenshots_client.log"
grep -E "plan check|waited|gave up" "$tmp/client.log" || true
# J5 beyond its +100 deg limit: the red ring at the wrist.
client "$tmp/j5.log" --phantom 0.4,-0.2,-0.4,0.3,1.9,0
sleep 2
shot window_limit_j5
kill $cl; wait $cl || true
# --fullscreen on a 1600x900 screen: the window fills it (its own size is
# 1280x800).
xstart -screen 0 1600x900x24
client "$tmp/fs.log" --fullscreen --display 0
sleep 2
shot window_fullscreen
kill $cl; wait $cl || true
cl=0
scale_all
echo "take_screenshots: $(ls "$img"/window_*.png | wc -l) screenshots in $img"
