#!/usr/bin/env bash
# Re-takes docs/img/window_*.png, every view docs/operator.md shows:
# tars-lab --key and tars-client's window on an Xvfb of its own. One client
# session per picture: its script (screenshots.script, the part after
# "== NAME") sets the window up, then says "note ... shot NAME" and holds
# still; this shell sees that line in the client's log, lets the next
# frames come, grabs the X screen with ImageMagick's import and ends the
# session. So a slow import on a loaded machine can delay a picture but
# never catch the next state under the wrong name. The first session
# builds the plan the others load (--plan); the last ones take the phantom
# beyond J5's limit (--phantom) and --fullscreen --display 1 on a second X
# screen (an HMD's, 1600x900; the video letterboxed, centred).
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
base=$((150 + $$ % 40))
xv=0 lab=0 cl=0
trap 'kill $cl $lab $xv 2>/dev/null || true; rm -rf "$tmp"' EXIT
xstart() { # xstart :N SCREEN_ARGS...: a fresh Xvfb of ours on :N (it becomes $disp)
    [ "$xv" = 0 ] || { kill $xv; wait $xv 2>/dev/null || true; }
    disp=$1; shift
    Xvfb "$disp" "$@" -nolisten tcp & xv=$!
    for _ in $(seq 50); do xdpyinfo -display "$disp" >/dev/null 2>&1 && break; sleep 0.1; done
    kill -0 $xv 2>/dev/null || { echo "take_screenshots: Xvfb $disp did not start"; exit 1; }
}
client() { # client LOG ARGS...: the window in the background, waits for video
    local log=$1; shift
    (cd "$src" && DISPLAY=$disp exec "$build/bin/tars-client" --lcm "$url" \
        --calib "$src/firmware_shims/lab" "$@") > "$log" 2>&1 & cl=$!
    for _ in $(seq 600); do grep -q "first pair shown" "$log" && return 0; sleep 0.1; done
    echo "take_screenshots: no video in the window:"; cat "$log"; exit 1
}
stop_client() {
    kill $cl 2>/dev/null || true
    wait $cl 2>/dev/null || true
    cl=0
}
shot() { # shot NAME [SCREEN]: the whole X screen (scaled down at the end)
    import -display "$disp.${2:-0}" -window root "$tmp/$1.png"
    echo "take_screenshots: $1.png"
}
session() { # [screen=N] session NAME ARGS...: the script's "== NAME" part, then the shot
    local name=$1; shift
    awk -v n="$name" '/^== /{on = ($2 == n); next} on' "$img/screenshots.script" \
        > "$tmp/$name.script"
    [ -s "$tmp/$name.script" ] || { echo "take_screenshots: no '== $name' in screenshots.script"; exit 1; }
    client "$tmp/$name.log" --key "$tmp/key" --script "$tmp/$name.script" "$@"
    for _ in $(seq 900); do
        grep -q "note at [0-9]* us: shot $name\$" "$tmp/$name.log" && break
        kill -0 $cl 2>/dev/null || { echo "take_screenshots: $name: the client ended:"; cat "$tmp/$name.log"; exit 1; }
        sleep 0.1
    done
    grep -q "note at [0-9]* us: shot $name\$" "$tmp/$name.log" ||
        { echo "take_screenshots: $name: no shot note:"; cat "$tmp/$name.log"; exit 1; }
    sleep 1.5 # the frames after the note: the state it names
    shot "$name" "${screen:-0}"
    # A state the machine's load undid before the shot (a moment of stale
    # video closes the confirmation): said in the log; the caller retries.
    if [ -n "${undone:-}" ] && grep -qE "$undone" "$tmp/$name.log"; then
        echo "take_screenshots: $name: undone before the shot ($(grep -m1 -oE "$undone.*" "$tmp/$name.log")); again"
        stop_client
        return 1
    fi
    grep -E "plan check|waited|gave up|view |fullscreen" "$tmp/$name.log" | sed "s/^/  $name: /" || true
    stop_client
}
xstart :$base -screen 0 1280x800x24
"$build/bin/tars-keygen" --out "$tmp/key" >/dev/null
"$build/bin/tars-lab" --lcm "$url" --video scene --key "$tmp/key" > "$tmp/lab.log" 2>&1 & lab=$!
for _ in $(seq 300); do grep -q ready "$tmp/lab.log" && break; sleep 0.1; done
plan="$tmp/plan.yaml"
session window_main --plan "$plan"
[ -s "$plan" ] || { echo "take_screenshots: window_main saved no plan"; exit 1; }
for name in window_preview window_confirm window_right_eye window_side_by_side \
            window_above_below window_interlaced window_anaglyph window_plan_rejected; do
    for try in 1 2 3 4 5; do
        cp "$plan" "$tmp/plan_copy.yaml"
        undone="send cancelled|gave up" session $name --plan "$tmp/plan_copy.yaml" && break
        [ $try -lt 5 ] || { echo "take_screenshots: $name: undone five times"; exit 1; }
    done
done
# J5 beyond its +100 deg limit: the red ring at the wrist.
session window_limit_j5 --phantom 0.4,-0.2,-0.4,0.3,1.9,0
# --fullscreen --display 1: the second X screen (1600x900) shows the video
# alone, letterboxed to keep its aspect and centred; screen 0 stays empty.
kill $lab; wait $lab 2>/dev/null || true
xstart :$((base + 1)) -screen 0 1280x800x24 -screen 1 1600x900x24
"$build/bin/tars-lab" --lcm "$url" --video scene --key "$tmp/key" > "$tmp/lab.log" 2>&1 & lab=$!
for _ in $(seq 300); do grep -q ready "$tmp/lab.log" && break; sleep 0.1; done
screen=1 session window_fullscreen --plan "$plan" --fullscreen --display 1
for f in "$tmp"/window_*.png; do
    convert "$f" -resize 960x -colors 220 "$img/$(basename "$f")"
done
echo "take_screenshots: $(ls "$tmp"/window_*.png | wc -l) screenshots in $img"
