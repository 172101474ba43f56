#!/usr/bin/env bash
# The floors of docs/architecture.md, checked on the build's own compile
# commands: no client file is compiled with a server/ include path, no
# server file with a client/ one, and proto/ with neither (nor
# firmware_shims/); tars-plan links no tty code (tars_robot). Prints a
# Check-style summary line so tests/run_all.sh counts it like a suite.
set -u
build=${1:?usage: lint_floors.sh BUILD_DIR}
src=$(cd "$(dirname "$0")/.." && pwd)
python3 - "$build" "$src" <<'PY'
import json, sys, re
build, src = sys.argv[1], sys.argv[2]
cc = json.load(open(f"{build}/compile_commands.json"))
forbidden = {"client": {"server"}, "server": {"client"}, "proto": {"server", "client", "firmware_shims"}}
bad = []
for e in cc:
    f = e["file"]
    if not f.startswith(src + "/"):
        continue
    room = f[len(src) + 1:].split("/")[0]
    for inc in re.findall(r"-I(\S+)", e.get("command", "")):
        if inc.startswith(src + "/") and inc[len(src) + 1:].split("/")[0] in forbidden.get(room, ()):
            bad.append(f"{f[len(src)+1:]} is compiled with -I{inc[len(src)+1:]}")
ninja = open(f"{build}/build.ninja").read()
m = re.search(r"^build bin/tars-plan: .*$", ninja, re.M)
if not m:
    bad.append("build.ninja has no bin/tars-plan link step")
elif "libtars_robot" in m.group(0):
    bad.append("tars-plan links libtars_robot (tty code)")
for b in bad:
    print("lint_floors: " + b)
checks = 2
print(f"{100 if not bad else 50}%: Checks: {checks}, Failures: {1 if bad else 0}, Errors: 0")
sys.exit(1 if bad else 0)
PY
