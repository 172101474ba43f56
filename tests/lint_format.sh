#!/usr/bin/env bash
# .clang-format holds for every C and C++ file of server/, client/ and proto/
# (clang-format --dry-run -Werror). Prints a Check-style summary line so
# tests/run_all.sh counts it like a suite. Without clang-format installed
# (make deps installs it) this check fails and says so: never a silent skip.
set -u
src=$(cd "$(dirname "$0")/.." && pwd)
cd "$src" || exit 2
if ! command -v clang-format >/dev/null; then
    echo "lint_format: clang-format not found (make deps installs it)"
    echo "0%: Checks: 1, Failures: 1, Errors: 0"
    exit 1
fi
files=$(git ls-files 'server/*.c' 'server/*.h' 'client/*.cpp' 'client/*.hpp' 'proto/*.c' 'proto/*.h' 2>/dev/null)
[ -n "$files" ] || files=$(find server client proto -name '*.[ch]' -o -name '*.[ch]pp')
out=$(echo "$files" | xargs clang-format --dry-run -Werror 2>&1 | grep -E '^[^ ]+:[0-9]+:[0-9]+: error' | cut -d: -f1 | sort -u)
if [ -n "$out" ]; then
    echo "lint_format: not formatted as .clang-format says (run: clang-format -i FILE):"
    echo "$out" | sed 's/^/  /'
    echo "0%: Checks: 1, Failures: 1, Errors: 0"
    exit 1
fi
echo "100%: Checks: 1, Failures: 0, Errors: 0"
