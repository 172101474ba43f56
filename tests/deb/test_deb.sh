#!/usr/bin/env bash
# make test-deb: the Debian package as a lab PC gets it. Installs
# BUILD/deb/tars_*.deb with dpkg -i, checks what it put where (user, groups,
# conffiles, units that systemd-analyze accepts), smoke-runs the installed
# binaries (help, keygen, kin, the shipped config parsed; the installed
# tars-server on the build tree's emulated controller, watched by the
# installed tars-status over multicast in a private network namespace), then
# purges it and checks it is gone. Root only; it changes the machine, so it
# is not part of make test. Prints one line per check, exits 1 on the first
# failure.
set -u
build=$(cd "${1:-build}" && pwd)
deb=$(ls "$build"/deb/tars_*.deb 2>/dev/null | head -n 1)
[ "$(id -u)" = 0 ] || { echo "test-deb: needs root (dpkg -i)"; exit 2; }
[ -n "$deb" ] || { echo "test-deb: no package in $build/deb (make deb)"; exit 2; }
if dpkg-query -W tars >/dev/null 2>&1; then
    echo "test-deb: a tars package is already installed; refusing to replace it"; exit 2
fi
tmp=$(mktemp -d)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
    dpkg -P tars >/dev/null 2>&1
    rm -rf "$tmp"
}
trap cleanup EXIT
n=0
ok() { n=$((n + 1)); echo "ok $n - $*"; }
fail() { echo "FAIL - $*"; exit 1; }

dpkg -i "$deb" > "$tmp/dpkg.log" 2>&1 || { cat "$tmp/dpkg.log"; fail "dpkg -i $deb"; }
ok "dpkg -i $(basename "$deb")"
for t in tars-server tars-client tars-plan tars-keygen tars-kin tars-render tars-status \
         tars-capture-probe; do
    [ -x /usr/bin/$t ] || fail "/usr/bin/$t missing"
    out=$(/usr/bin/$t --help 2>&1) && [ "${out#usage: $t}" != "$out" ] || fail "$t --help: $out"
done
ok "8 tools in /usr/bin answer --help with their usage"
id tars >/dev/null 2>&1 || fail "no user tars"
for g in video dialout plugdev; do id -nG tars | tr ' ' '\n' | grep -qx $g || fail "tars not in $g"; done
ok "user tars in video, dialout, plugdev"
for f in /etc/tars/server.conf /etc/tars/master.conf /etc/udev/rules.d/70-tars.rules \
         /etc/sysctl.d/60-tars-net.conf; do
    dpkg-query --showformat='${Conffiles}\n' -W tars | grep -q " $f " || fail "$f is not a conffile"
done
ok "config, udev rules and sysctl file are conffiles"
[ "$(sysctl -n net.core.rmem_max)" -ge 8388608 ] || fail "rmem_max not raised by postinst"
ok "net.core.rmem_max >= 8388608"
if command -v systemd-analyze >/dev/null; then
    for u in tars-server tars-master; do
        systemd-analyze verify /usr/lib/systemd/system/$u.service > "$tmp/verify" 2>&1 ||
            { cat "$tmp/verify"; fail "systemd-analyze verify $u.service"; }
    done
    ok "systemd-analyze verify accepts both units"
fi
HOME=$tmp /usr/bin/tars-keygen --out "$tmp/.tars/key" >/dev/null || fail "installed tars-keygen"
[ "$(stat -c %a "$tmp/.tars")" = 700 ] || fail "~/.tars not 0700"
ok "installed tars-keygen creates ~/.tars 0700"
/usr/bin/tars-kin fk 0,0,0,0,0,0 | grep -q 'x 0.452100' || fail "installed tars-kin fk"
ok "installed tars-kin fk"
# The shipped config parses: the server stops at the first device (exit 1),
# not at the file (exit 2).
out=$(/usr/bin/tars-server --config /etc/tars/server.conf 2>&1); rc=$?
[ $rc = 1 ] && grep -q '/dev/tars/' <<<"$out" || fail "tars-server --config /etc/tars/server.conf: exit $rc: $out"
ok "installed server reads /etc/tars/server.conf (stops at the missing /dev/tars device)"
# The installed server on the emulated controller, seen by the installed tars-status.
cat > "$tmp/run.sh" <<RUN
set -e
ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
"$build/bin/tars-puma-emu" > "$tmp/emu.out" & emu=\$!
for i in \$(seq 50); do grep -q '^pty ' "$tmp/emu.out" && break; sleep 0.1; done
pty=\$(awk '/^pty /{print \$2}' "$tmp/emu.out")
/usr/bin/tars-server --robot serial:\$pty --lcm 'udpm://239.255.76.67:7769?ttl=0' 2> "$tmp/server.log" & srv=\$!
/usr/bin/tars-status --lcm 'udpm://239.255.76.67:7769?ttl=0' --once --json > "$tmp/status.json"
kill \$srv \$emu; wait \$srv || true
RUN
unshare -n bash "$tmp/run.sh" || { cat "$tmp/server.log"; fail "installed server + status run"; }
grep -q '"robot":{"link":"ok"' "$tmp/status.json" || { cat "$tmp/status.json" "$tmp/server.log"; fail "tars-status did not see robot link ok"; }
ok "installed tars-server drives the emulated controller; installed tars-status sees link ok"
dpkg -P tars > "$tmp/dpkg.log" 2>&1 || { cat "$tmp/dpkg.log"; fail "dpkg -P tars"; }
[ ! -e /usr/bin/tars-server ] && [ ! -e /etc/tars/server.conf ] || fail "files left after purge"
id tars >/dev/null 2>&1 && fail "user tars left after purge"
ok "dpkg -P removes files and the user"
echo "test-deb: $n checks passed"
