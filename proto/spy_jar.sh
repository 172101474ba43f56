#!/bin/sh
# Builds BUILD/java/tars_types.jar: the TARS LCM types for Java (lcm-gen -j
# + javac against the pinned LCM's lcm.jar), so lcm-spy decodes TARS channels
# (docs/lcm_tools.md). `make spy-jar`. With --check (and xvfb-run): starts
# lcm-spy for 10 s on a virtual display and requires that it found
# every TARS type.
set -eu
build=${1:-build}
check=${2:-}
here=$(cd "$(dirname "$0")" && pwd)
# The pinned LCM 1.5.3 that make deps unpacks (docs/build.md): its lcm-gen,
# lcm.jar, jchart2d and lcm-spy script. Only the JDK comes from Debian.
lcm=${TARS_LCM_ROOT:-$build/third_party/lcm-1.5.3}
jar_lcm=$lcm/share/java/lcm.jar
[ -x "$lcm/bin/lcm-gen" ] && [ -r "$jar_lcm" ] ||
    { echo "spy-jar: no LCM 1.5.3 in $lcm (make deps unpacks it)"; exit 2; }
for t in javac jar; do
    command -v $t >/dev/null || { echo "spy-jar: $t not found (apt-get install openjdk-17-jdk-headless)"; exit 2; }
done
out="$build/java"
rm -rf "$out/src" "$out/classes"
mkdir -p "$out/src" "$out/classes"
"$lcm/bin/lcm-gen" -j --jpath "$out/src" "$here"/*.lcm
javac -nowarn -source 8 -target 8 -cp $jar_lcm -d "$out/classes" $(find "$out/src" -name '*.java') 2>&1 |
    grep -v 'bootstrap class path\|^1 warning\|^warning: \[options\]' || true
jar cf "$out/tars_types.jar" -C "$out/classes" .
n=$(find "$out/classes" -name '*.class' | wc -l)
echo "spy-jar: $out/tars_types.jar ($n classes)"
jar_abs=$(cd "$out" && pwd)/tars_types.jar
spy=$(cd "$lcm/bin" && pwd)/lcm-spy
echo "spy-jar: run: CLASSPATH=$jar_abs $spy --lcm-url='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608'"
if [ "$check" = --check ]; then
    command -v xvfb-run >/dev/null || { echo "spy-jar: xvfb-run not found (apt-get install xvfb)"; exit 2; }
    want=$(ls "$here"/*.lcm | wc -l)
    log=$(mktemp)
    CLASSPATH=$jar_abs timeout 10 xvfb-run -a "$spy" --lcm-url='udpm://239.255.76.67:7775?ttl=0' \
        > "$log" 2>&1 || true
    if grep -q "Found $want LCM types" "$log"; then
        echo "spy-jar: lcm-spy started and found all $want TARS types"
        rm -f "$log"
    else
        echo "spy-jar: lcm-spy did not find $want TARS types:"; cat "$log"; rm -f "$log"; exit 1
    fi
fi
