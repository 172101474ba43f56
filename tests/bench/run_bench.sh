#!/usr/bin/env bash
# make bench: runs every benchmark listed in BUILD/bench/benches.txt (each
# prints one flat JSON object of metrics) and merges them into
# BUILD/bench/results.json. Benchmarks that use multicast run in a private
# network namespace when we are root, as the tests do.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
if [ -z "${TARS_IN_NETNS:-}" ] && [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
    exec unshare -n env TARS_IN_NETNS=1 bash -c '
        ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo &&
        exec "$0" "$@"' "$0" "$@"
fi
# Raw 1080p stereo pairs are 8.3 MB: bench_transport asks for a 32 MB LCM
# receive buffer, which the kernel caps at net.core.rmem_max.
want=33554432
have=$(cat /proc/sys/net/core/rmem_max 2>/dev/null || echo 0)
if [ "$have" -lt "$want" ] && [ "$(id -u)" = 0 ]; then
    sysctl -q -w net.core.rmem_max=$want 2>/dev/null ||
        echo "bench: warning: cannot raise net.core.rmem_max to $want (1080p raw will lose pairs)" >&2
fi
dir="$build/bench"
parts=()
while read -r b; do
    [ -n "$b" ] || continue
    echo "bench: $b" >&2
    "$dir/$b" > "$dir/$b.json"
    parts+=("$dir/$b.json")
done < "$dir/benches.txt"
python3 - "$dir/results.json" "${parts[@]}" <<'PY'
import json, sys
out, merged = sys.argv[1], {}
for p in sys.argv[2:]:
    with open(p) as f:
        d = json.load(f)
    for k, v in d.items():
        if not isinstance(v, (int, float)):
            sys.exit(f"bench: {p}: metric {k} is not a number")
        if k in merged:
            sys.exit(f"bench: metric {k} reported twice ({p})")
        merged[k] = v
with open(out + ".tmp", "w") as f:
    json.dump(merged, f, indent=1, sort_keys=True)
import os; os.replace(out + ".tmp", out)
print(f"bench: {len(merged)} metrics in {out}")
for k in sorted(merged): print(f"  {k:40s} {merged[k]:.6g}")
PY
