#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build tree for a set time each
# (make fuzz; .ci/run with FUZZ_SECONDS=30). Seeds: tests/fuzz/corpus/<t>/
# (read-only), with the keys and tokens of its format in tests/fuzz/dict/<t>.dict
# when there is one; new inputs go to FUZZ_DIR/corpus/<t>/, crash/leak/timeout
# files to FUZZ_DIR/crashes/<t>/ (kept: reproduce with `FUZZ_DIR/tests/<t>
# FILE`). Prints one line per target (execs, execs/s, coverage) and writes
# FUZZ_DIR/results.json; exits 1 if any target found a crash.
set -u
dir=$(cd "${1:?usage: run_fuzz.sh FUZZ_DIR [SECONDS]}" && pwd) || exit 2
secs=${2:-60}
src=$(cd "$(dirname "$0")" && pwd)
list="$dir/tests/fuzzers.txt"
[ -s "$list" ] || { echo "run_fuzz: $list lists no fuzz targets"; exit 2; }
# Targets run FUZZ_JOBS at a time (default: one per core), each for the
# full SECONDS: on CI's 2 cores this halves the wall time for the same fuzzing.
jobs=${FUZZ_JOBS:-$(nproc)}
run_one() {
    local t=$1 seeds="$src/corpus/$1" work="$dir/corpus/$1" crashes="$dir/crashes/$1"
    mkdir -p "$work" "$crashes" "$seeds"
    local dict=()
    [ -f "$src/dict/$t.dict" ] && dict=(-dict="$src/dict/$t.dict")
    # -rss_limit_mb: a decoder that allocates what a message claims (2.2 GB
    # for size 0x7fffffff) fails; ASan and OpenCV alone stay near 500 MB.
    "$dir/tests/$t" -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 \
        -print_final_stats=1 -artifact_prefix="$crashes/" "${dict[@]}" "$work" "$seeds" >"$dir/$t.log" 2>&1
    echo $? > "$dir/$t.rc"
}
targets=()
while read -r t; do [ -n "$t" ] && targets+=("$t"); done < "$list"
for t in "${targets[@]}"; do
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
    rm -f "$dir/$t.rc"
    run_one "$t" &
done
wait
bad=0 n=0 json="{"
for t in "${targets[@]}"; do
    n=$((n + 1))
    log="$dir/$t.log" crashes="$dir/crashes/$t"
    rc=$(cat "$dir/$t.rc" 2>/dev/null || echo 99)
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
    cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -n 1 | cut -d' ' -f2)
    found=$(find "$crashes" -type f | wc -l)
    echo "fuzz: $t: ${execs:-0} execs in ${secs} s (${rate:-0}/s), cov ${cov:-0}, crash files $found (exit $rc)"
    if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
        bad=$((bad + 1))
        echo "fuzz: $t: FAILED, see $log and $crashes/"
        tail -n 30 "$log"
    fi
    json="$json\"${t}_execs\": ${execs:-0}, \"${t}_execs_per_s\": ${rate:-0}, \"${t}_cov\": ${cov:-0}, "
done
echo "${json%, }}" > "$dir/results.json"
# Not "N passed, N failed": .ci/run's closing test line stays make test's.
if [ "$bad" -eq 0 ]; then echo "fuzz: all $n targets ran clean"; else echo "fuzz: $bad of $n targets failed"; fi
[ "$bad" -eq 0 ]
