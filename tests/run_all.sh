#!/usr/bin/env bash
# Runs every Check suite listed in BUILD/tests/suites.txt and prints one
# closing line "N passed, N failed". Multicast tests need a loopback route:
# as root we run inside a private network namespace (nothing can leave the
# machine, parallel runs stay apart); otherwise in the host namespace, which
# must then have `ip route add 224.0.0.0/4 dev lo` already.
set -u
build=${1:-build}
build=$(cd "$build" && pwd) || { echo "run_all: no build tree at ${1:-build}"; exit 2; }
list="$build/tests/suites.txt"
[ -s "$list" ] || { echo "run_all: $list lists no test suites"; exit 2; }

if [ -z "${TARS_IN_NETNS:-}" ] && [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
    exec unshare -n env TARS_IN_NETNS=1 bash -c '
        ip link set lo up && ip link set lo multicast on &&
        ip route add 224.0.0.0/4 dev lo || { echo "run_all: cannot set up loopback multicast"; exit 2; }
        exec "$0" "$@"' "$0" "$@"
fi
if ! ip route show 224.0.0.0/4 2>/dev/null | grep -q .; then
    echo "run_all: warning: no multicast route on this namespace; multicast tests may fail" \
         "(as root: ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo)"
fi

# Big frames need big socket buffers (LCM's recv_buf_size is capped by rmem_max).
want=8388608
have=$(cat /proc/sys/net/core/rmem_max 2>/dev/null || echo 0)
if [ "$have" -lt "$want" ]; then
    if [ "$(id -u)" = 0 ]; then sysctl -q -w net.core.rmem_max=$want 2>/dev/null || true; fi
fi

export CK_FORK=yes
# Sanitizer builds: the camera emulator is preloaded without being first in
# the library list (intended), and third-party libraries keep some memory
# for the life of the process (tests/lsan.supp). Harmless for normal builds.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}verify_asan_link_order=0"
export LSAN_OPTIONS="${LSAN_OPTIONS:+$LSAN_OPTIONS:}suppressions=$(cd "$(dirname "$0")" && pwd)/lsan.supp:print_suppressions=0"
# UBSan only prints by default: a finding must fail its test (a misaligned
# cmsghdr in cmd_rx.c printed and passed before).
export UBSAN_OPTIONS="${UBSAN_OPTIONS:+$UBSAN_OPTIONS:}halt_on_error=1:print_stacktrace=1"
export TARS_BUILD="$build"
# Check prints "NN%: Checks: C, Failures: F, Errors: E" per suite; we add
# them up. A suite that dies without that line counts as one failed check.
# A check that could not run here (no EGL driver, ...) passes in Check's
# count but prints a line starting "SKIP " (docs/conventions.md): those are
# counted as skipped, not passed, and named in the summary.
checks=0 bad=0 skipped=0 failed_names=() skip_lines=() fail_lines=() times=()
log=$(mktemp)
trap 'rm -f "$log"' EXIT
# TARS_SUITES="a b" runs only those suites (make soak-transport, make test-asan).
# The suites, then the static checks (tests/lint_*.sh: the floors of
# docs/architecture.md, the formatting), which print Check's summary line too.
here=$(cd "$(dirname "$0")" && pwd)
while read -r suite; do
    [ -n "$suite" ] || continue
    name=${suite#lint:}; name=$(basename "$name" .sh)
    if [ -n "${TARS_SUITES:-}" ] && ! grep -qw -- "$name" <<<"$TARS_SUITES"; then continue; fi
    echo "=== $name"
    t0=$SECONDS
    if [ "${suite#lint:}" != "$suite" ]; then "${suite#lint:}" "$build" 2>&1 | tee "$log"
    else "$build/tests/$suite" 2>&1 | tee "$log"; fi
    rc=${PIPESTATUS[0]}
    times+=("$((SECONDS - t0)) $name")
    echo "=== $name took $((SECONDS - t0)) s"
    line=$(grep -E '^[0-9]+%: Checks: [0-9]+, Failures: [0-9]+, Errors: [0-9]+' "$log" | tail -n 1)
    if [ -n "$line" ]; then
        c=$(sed -E 's/.*Checks: ([0-9]+).*/\1/' <<<"$line")
        f=$(sed -E 's/.*Failures: ([0-9]+), Errors: ([0-9]+).*/\1+\2/' <<<"$line")
        checks=$((checks + c)); bad=$((bad + f))
    else
        checks=$((checks + 1)); bad=$((bad + 1))
    fi
    while IFS= read -r s; do
        skipped=$((skipped + 1)); skip_lines+=("$name: $s")
    done < <(grep -E '^SKIP ' "$log" || true)
    # Check's failure lines (file:line:F|E:tcase:test:iter: message), kept
    # for the recap: CI shows only the end of the output.
    while IFS= read -r s; do fail_lines+=("$name: $s"); done \
        < <(grep -E '^[^ :]+:[0-9]+:[FE]:' "$log" || true)
    if [ "$rc" -ne 0 ]; then
        failed_names+=("$name")
        [ -n "$line" ] && [ "$(sed -E 's/.*Failures: ([0-9]+), Errors: ([0-9]+).*/\1\2/' <<<"$line")" = 00 ] &&
            bad=$((bad + 1))   # exited non-zero although every check passed
    fi
done < <(cat "$list"; for l in "$here"/lint_*.sh "$here"/selftest_*.sh; do [ -x "$l" ] && echo "lint:$l"; done)
echo
# Where the run's time went (CI has 45 minutes for all of .ci/run).
[ ${#times[@]} -eq 0 ] || echo "slowest: $(printf '%s\n' "${times[@]}" | sort -rn | head -n 6 |
    awk '{printf "%s%s %d s", (NR > 1 ? ", " : ""), $2, $1}'); all $SECONDS s"
for s in "${fail_lines[@]}"; do echo "failed: $s"; done
[ ${#failed_names[@]} -eq 0 ] || echo "failed suites: ${failed_names[*]}"
for s in "${skip_lines[@]}"; do echo "skipped: $s"; done
echo "Checks: $((checks - bad - skipped)) passed, $bad failed, $skipped skipped"
[ ${#failed_names[@]} -eq 0 ]
