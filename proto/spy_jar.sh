#!/bin/sh
# Builds BUILD/java/tars_types.jar: the TARS LCM types for Java (lcm-gen -j
# + javac against Debian's lcm.jar), so lcm-spy decodes TARS channels
# (docs/lcm_tools.md). `make spy-jar`. With --check (and xvfb-run): starts
# lcm-spy's class for 8 s on a virtual display and requires that it found
# every TARS type.
set -eu
build=${1:-build}
check=${2:-}
here=$(cd "$(dirname "$0")" && pwd)
jar_lcm=/usr/share/java/lcm.jar
for t in lcm-gen javac jar; do
    command -v $t >/dev/null || { echo "spy-jar: $t not found (apt-get install liblcm-bin openjdk-17-jdk-headless)"; exit 2; }
done
[ -r $jar_lcm ] || { echo "spy-jar: $jar_lcm not found (apt-get install liblcm-java)"; exit 2; }
out="$build/java"
rm -rf "$out/src" "$out/classes"
mkdir -p "$out/src" "$out/classes"
lcm-gen -j --jpath "$out/src" "$here"/*.lcm
javac -nowarn -source 8 -target 8 -cp $jar_lcm -d "$out/classes" $(find "$out/src" -name '*.java') 2>&1 |
    grep -v 'bootstrap class path\|^1 warning\|^warning: \[options\]' || true
jar cf "$out/tars_types.jar" -C "$out/classes" .
n=$(find "$out/classes" -name '*.class' | wc -l)
echo "spy-jar: $out/tars_types.jar ($n classes)"
jar_abs=$(cd "$out" && pwd)/tars_types.jar
# Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 9+ refuses: start the
# class directly (lcm-spy scans $CLASSPATH for types).
echo "spy-jar: run: CLASSPATH=$jar_abs java -Djava.net.preferIPv4Stack=true -cp /usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$jar_abs lcm.spy.Spy --lcm-url='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608'"
if [ "$check" = --check ]; then
    [ -r /usr/share/java/jchart2d.jar ] || { echo "spy-jar: /usr/share/java/jchart2d.jar not found (apt-get install libjchart2d-java)"; exit 2; }
    want=$(ls "$here"/*.lcm | wc -l)
    log=$(mktemp)
    CLASSPATH=$jar_abs timeout 8 xvfb-run -a java -Djava.net.preferIPv4Stack=true \
        -cp /usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$jar_abs lcm.spy.Spy \
        --lcm-url='udpm://239.255.76.67:7775?ttl=0' > "$log" 2>&1 || true
    if grep -q "Found $want LCM types" "$log"; then
        echo "spy-jar: lcm-spy started and found all $want TARS types"
        rm -f "$log"
    else
        echo "spy-jar: lcm-spy did not find $want TARS types:"; cat "$log"; rm -f "$log"; exit 1
    fi
fi
