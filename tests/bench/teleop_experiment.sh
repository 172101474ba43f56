#!/usr/bin/env bash
# The delay experiment of docs/latency.md: direct master-arm teleoperation
# against plan-then-execute at 0, 0.5, 1, 2 and 4 s one-way delay, in the
# emulated lab. Per run: tars-puma-emu on a pty + tars-server --key on the
# robot bus (port A), tars-netem --delay-ms between A and the operator bus
# (port B), tars-teleop on B (teleop runs), and build/bench/teleop_task as the
# scripted operator. Writes BUILD/teleop/results.jsonl, results.csv,
# results.md (the table) and teleop_delay.png (the plot).
#   tests/bench/teleop_experiment.sh [BUILD] [SEEDS]     (make teleop-experiment)
#   DELAYS="0 1" limits the sweep (a quick look).
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
seeds=${2:-"1 2"}
if [ -z "${TARS_IN_NETNS:-}" ] && [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
    exec unshare -n env TARS_IN_NETNS=1 bash -c '
        ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo &&
        exec "$0" "$@"' "$0" "$@"
fi
bin=$build/bin
out=$build/teleop
mkdir -p "$out"
work=$(mktemp -d /tmp/tars-teleop-exp-XXXXXX)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT
"$bin/tars-keygen" --out "$work/key" >/dev/null
A="udpm://239.255.76.67:7791?ttl=0"
B="udpm://239.255.76.67:7792?ttl=0"
: > "$out/results.jsonl"

# A run the machine spoiled (the emulator starved into a link fault under
# load) is kept in results.jsonl as not completed and tried again, up to 3
# times; results.md counts the runs that did not complete.
one_run() { # mode delay_s seed
    local attempt
    for attempt in 1 2 3; do
        one_attempt "$@" && return 0
    done
    return 0
}

one_attempt() { # mode delay_s seed
    local mode=$1 d=$2 seed=$3 ms rc
    ms=$(python3 -c "print(int(round($d*1000)))")
    pids=()
    "$bin/tars-puma-emu" > "$work/emu.out" 2>&1 &
    pids+=($!)
    for _ in $(seq 50); do grep -q '^pty ' "$work/emu.out" && break; sleep 0.1; done
    local pty
    pty=$(awk '/^pty /{print $2; exit}' "$work/emu.out")
    # The server refuses teleop targets older than 250 ms by default (a safe
    # lab runs direct teleoperation only over a short link); the experiment
    # measures what a lab would see if it accepted the delay, so it opens the
    # window to the largest value (5 s, above the 4 s the sweep reaches).
    TARS_TELEOP_MAX_AGE_MS=5000 \
        "$bin/tars-server" --robot "serial:$pty" --lcm "$A" --key "$work/key" > "$work/srv.log" 2>&1 &
    pids+=($!)
    "$bin/tars-netem" --in "$A" --out "$B" --delay-ms "$ms" > "$work/netem.log" 2>&1 &
    pids+=($!)
    if [ "$mode" = teleop ]; then
        "$bin/tars-teleop" --key "$work/key" --lcm "$B" > "$work/teleop.log" 2>&1 &
        pids+=($!)
    fi
    sleep 1
    if "$build/bench/teleop_task" run --mode "$mode" --robot-lcm "$A" --operator-lcm "$B" \
        --key "$work/key" --delay-s "$d" --seed "$seed" >> "$out/results.jsonl" 2> "$work/task.err"; then
        echo "teleop-experiment: $mode at $d s (seed $seed): $(tail -1 "$out/results.jsonl")" >&2
        rc=0
    else
        rc=1
        echo "teleop-experiment: $mode at $d s (seed $seed) FAILED: $(cat "$work/task.err")" >&2
        tail -5 "$work/srv.log" >&2
    fi
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    pids=()
    return $rc
}

for seed in $seeds; do
    for d in ${DELAYS:-0 0.5 1 2 4}; do
        for mode in teleop plan; do
            one_run "$mode" "$d" "$seed"
        done
    done
done

python3 - "$out" <<'PY'
import json, sys, collections
out = sys.argv[1]
runs = [json.loads(l) for l in open(out + "/results.jsonl") if l.strip()]
agg = collections.defaultdict(list)
for r in runs:
    if r["completed"]:
        agg[(r["mode"], r["delay_s"])].append(r)
mean = lambda xs: sum(xs) / len(xs)
with open(out + "/results.csv", "w") as f:
    for (mode, d), rs in sorted(agg.items()):
        f.write("%s,%g,%.3f,%.3f\n" % (mode, d, mean([r["completion_s"] for r in rs]),
                                      mean([r["path_error_mean_mm"] for r in rs])))
lines = ["| one-way delay (s) | teleop time (s) | plan time (s) | plan / teleop | "
         "teleop path error mean / max (mm) | plan path error mean / max (mm) | runs |",
         "|---|---|---|---|---|---|---|"]
for d in sorted({d for (_, d) in agg}):
    t, p = agg.get(("teleop", d), []), agg.get(("plan", d), [])
    def cell(rs, k):
        return "%.1f" % mean([r[k] for r in rs]) if rs else "—"
    ratio = ("%.0f %%" % (100 * mean([r["completion_s"] for r in p]) /
                          mean([r["completion_s"] for r in t]))) if t and p else "—"
    lines.append("| %g | %s | %s | %s | %s / %s | %s / %s | %d + %d |" % (
        d, cell(t, "completion_s"), cell(p, "completion_s"), ratio,
        cell(t, "path_error_mean_mm"), cell(t, "path_error_max_mm"),
        cell(p, "path_error_mean_mm"), cell(p, "path_error_max_mm"), len(t), len(p)))
failed = [r for r in runs if not r["completed"]]
open(out + "/results.md", "w").write("\n".join(lines) + "\n" +
    ("\n%d run(s) did not complete.\n" % len(failed) if failed else ""))
print("\n".join(lines))
PY
"$build/bench/teleop_task" plot --csv "$out/results.csv" --png "$out/teleop_delay.png"
echo "teleop-experiment: $out/results.md, $out/teleop_delay.png" >&2
