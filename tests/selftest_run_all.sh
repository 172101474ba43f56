#!/usr/bin/env bash
# The runner's own summary (tests/run_all.sh), on a fake build tree: a
# failing suite's Check failure lines, printed 40 lines above its end, are
# repeated at the end, where CI's tail shows them; checks, failures and SKIP lines are counted; a failure
# makes the exit status non-zero. Prints a Check-style summary line.
set -u
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/tests"
cat > "$tmp/tests/fake_fail" <<'SH'
#!/bin/sh
echo "diagnostic: the value the failure needs"
echo "tests/fake.c:12:F:core:the_thing_works:0: expected 3, got 4"
i=0; while [ $i -lt 40 ]; do echo "a long suite's later output, line $i"; i=$((i + 1)); done
echo "50%: Checks: 2, Failures: 1, Errors: 0"
exit 1
SH
cat > "$tmp/tests/fake_pass" <<'SH'
#!/bin/sh
echo "SKIP no EGL driver here"
echo "100%: Checks: 1, Failures: 0, Errors: 0"
SH
chmod +x "$tmp/tests/fake_fail" "$tmp/tests/fake_pass"
printf 'fake_fail\nfake_pass\n' > "$tmp/tests/suites.txt"
out=$(TARS_SUITES="fake_fail fake_pass" "$here/run_all.sh" "$tmp" 2>&1)
rc=$?
bad=()
[ "$rc" -ne 0 ] || bad+=("run_all exited 0 with a failing suite")
tail_out=$(tail -n 5 <<<"$out")
grep -qxF "failed: fake_fail: tests/fake.c:12:F:core:the_thing_works:0: expected 3, got 4" <<<"$tail_out" ||
    bad+=("the failure line is not repeated at the end")
grep -qxF "failed suites: fake_fail" <<<"$tail_out" || bad+=("no 'failed suites: fake_fail'")
[ "$(tail -n 1 <<<"$out")" = "Checks: 1 passed, 1 failed, 1 skipped" ] ||
    bad+=("last line is '$(tail -n 1 <<<"$out")'")
for b in "${bad[@]}"; do echo "selftest_run_all: $b"; done
[ ${#bad[@]} -eq 0 ] || { echo "--- run_all printed:"; sed 's/^/  | /' <<<"$out"; }
echo "$(( ${#bad[@]} ? 0 : 100 ))%: Checks: 1, Failures: $(( ${#bad[@]} ? 1 : 0 )), Errors: 0"
[ ${#bad[@]} -eq 0 ]
