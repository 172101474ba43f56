#!/usr/bin/env bash
# make demo: the operator's job on the filmed emulated lab, scripted. The
# robot site (tars-lab --key: PUMA emulator, two emulated cameras filming
# it, tars-server) and tars-client --headless --script demo_pick_place.script:
# the phantom rehearses a pick-and-place over the live video while the real
# arm holds still, the plan is previewed, validated, signed and sent, and the
# real arm follows. Leaves in build/demo/: frames/ (composited PNG pairs),
# contact_sheet.png (12 labelled moments), pick_place.yaml (the plan),
# client.log and lab.log.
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

rm -rf "$out" && mkdir -p "$out/frames"
"$build/bin/tars-keygen" --out "$out/demo.key" > /dev/null
echo "demo: starting tars-lab --key (PUMA emulator, two emulated cameras filming it, tars-server)"
"$build/bin/tars-lab" --lcm "$url" --video scene --key "$out/demo.key" > "$out/lab.log" 2>&1 &
lab=$!
trap 'kill $lab 2>/dev/null; wait $lab 2>/dev/null || true' EXIT
for _ in $(seq 200); do
    grep -q ready "$out/lab.log" && break
    kill -0 $lab 2>/dev/null || { cat "$out/lab.log"; echo "demo: tars-lab failed"; exit 1; }
    sleep 0.1
done
echo "demo: tars-client --headless --script: rehearse, preview, validate, sign, send, follow (~35 s)"
"$build/bin/tars-client" --headless --lcm "$url" --calib "$src/firmware_shims/lab" \
    --key "$out/demo.key" --plan "$out/pick_place.yaml" \
    --script "$src/firmware_shims/lab/demo_pick_place.script" \
    --out "$out/frames" --every 2 --timeout 20 2>&1 | tee "$out/client.log" | grep -v "wrote " || true
kill $lab; wait $lab || true
trap - EXIT

# The contact sheet: 12 moments spread over the run, each labelled with its
# time and the script's latest note (client.log "note at T us: ...").
mapfile -t frames < <(ls "$out"/frames/pair_*_left.png)
n=${#frames[@]}
[ "$n" -ge 1 ] || { echo "demo: no frames written"; exit 1; }
# Fewer than 12 frames only when the machine is starved (tars-lab's filmed
# video then runs at a few fps): the sheet shows every one of them.
moments=$(( n < 12 ? n : 12 ))
[ "$n" -ge 12 ] || echo "demo: only $n frames written (a loaded machine); the sheet shows all"
t0=$(awk -F, 'NR==2{print $9}' "$out/frames/pairs.csv")
args=()
for i in $(seq 0 $(( moments - 1 ))); do
    f=${frames[$(( moments > 1 ? i * (n - 1) / (moments - 1) : 0 ))]}
    id=$(basename "$f" | sed -E 's/pair_0*([0-9]+)_left.png/\1/')
    [ -n "$id" ] || id=0
    t=$(awk -F, -v id="$id" '$1==id{print $9}' "$out/frames/pairs.csv")
    note=$(awk -v t="$t" '/note at [0-9]+ us:/{ for (i=1;i<=NF;i++) if ($i=="at") { if ($(i+1) <= t) { sub(/.*us: /, ""); last=$0 } } } END{print last}' "$out/client.log")
    label=$(awk -v t="$t" -v t0="$t0" -v note="$note" 'BEGIN{printf "t=%.1fs  %s", (t-t0)/1e6, note}')
    args+=(-label "$label" "$f")
done
montage "${args[@]}" -tile 4x3 -geometry 400x300+4+4 -font DejaVu-Sans -pointsize 14 -background '#202020' \
    -fill white "$out/contact_sheet.png"

echo
grep -E "saved|sent as|plan [0-9]+ (ACCEPTED|EXECUTING|COMPLETED|REJECTED|STOPPED|ABORTED)" \
    "$out/client.log" | sed 's/^/demo: /' || true
echo "demo: $n composited stereo pairs in $out/frames/ (phantom and actual arm over the video)"
echo "      contact_sheet.png (12 labelled moments), pick_place.yaml (the plan, tars-plan format),"
echo "      client.log, lab.log"
grep -q "COMPLETED" "$out/client.log" || { echo "demo: the plan did not complete"; exit 1; }
