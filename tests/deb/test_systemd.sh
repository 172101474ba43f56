#!/usr/bin/env bash
# make test-systemd: the installed tars-server.service started by a real
# systemd, on a machine whose PID 1 is not systemd (CI containers, this
# one). systemd 252 runs as PID 1 of new PID, mount, network, UTS and IPC
# namespaces, on an overlay of / whose writes go to a tmpfs, so nothing
# on the machine changes: the package is installed (dpkg -i) inside the
# overlay only. /sys and /proc/sys are read-only in there (as under
# systemd-nspawn), so no unit touches the host's devices or kernel settings.
#
# Inside, a driver unit (after the emulated controller on a pty, as user
# tars) checks, one line each:
#   - systemctl start returns once the server said READY=1 (Type=notify);
#     it runs as user tars with video, dialout, plugdev; the installed
#     tars-status sees its robot link ok;
#   - a hung server (SIGSTOP) is killed by the watchdog (WatchdogSec=5s)
#     and restarted (Restart=on-failure);
#   - a crashed one (SIGKILL) is restarted;
#   - a configuration error (exit 2) is not restarted
#     (RestartPreventExitStatus=2), and the journal names the field;
#   - tars-master.service is refused while tars-server runs (Conflicts=).
# Root only (namespaces, overlayfs). Prints one line per check, exits 1 on
# the first failure. BUILD defaults to build; the emulator comes from
# BUILD/bin. What is installed: the package BUILD/deb/tars_*.deb (make deb)
# with dpkg -i; or, with --make-install, `cmake --install BUILD` (make
# install at the prefix BUILD was configured with) plus the package's
# postinst (the tars user and groups).
set -u
build=$(cd "${1:-build}" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
mode=deb
[ "${2:-}" = --make-install ] && mode=install
deb=$(ls "$build"/deb/tars_*.deb 2>/dev/null | head -n 1)
[ "$(id -u)" = 0 ] || { echo "test-systemd: needs root (namespaces, overlayfs)"; exit 2; }
[ $mode = install ] || [ -n "$deb" ] || { echo "test-systemd: no package in $build/deb (make deb; or --make-install)"; exit 2; }
[ -x /lib/systemd/systemd ] || { echo "test-systemd: /lib/systemd/systemd missing (apt-get install systemd)"; exit 2; }
tmp=$(mktemp -d /tmp/tars-systemd-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/result"
: > "$tmp/result/log"

# The driver: runs inside, as a unit, after systemd is up. Writes "ok ..."
# / "FAIL ..." lines and "done" to the result directory, then powers off.
cat > "$tmp/driver.sh" <<'DRIVER'
#!/bin/bash
set -u
out=/srv/tars-result/log
. /srv/tars-result/env # CONF, BINDIR: where the install put them
n=0
ok() { n=$((n + 1)); echo "ok $n - $*" >> $out; }
fail() { echo "FAIL - $*" >> $out; journalctl --no-pager -n 60 >> $out 2>&1;
         echo done >> $out; systemctl --no-block poweroff; exit 1; }
show() { systemctl show -p "$1" --value tars-server; }
wait_for() { # wait_for SECONDS CMD...: until CMD succeeds
    local end=$((SECONDS + $1)); shift
    until "$@"; do [ $SECONDS -lt $end ] || return 1; sleep 0.2; done
}
url='udpm://239.255.76.67:7769?ttl=0'

systemctl start tars-server || fail "systemctl start tars-server: $(systemctl status tars-server 2>&1 | tail -5)"
[ "$(systemctl is-active tars-server)" = active ] || fail "tars-server not active after start"
ok "systemctl start tars-server returned after READY=1 (Type=notify): active"
pid=$(show MainPID)
[ "$(ps -o user= -p "$pid")" = tars ] || fail "MainPID $pid runs as $(ps -o user= -p "$pid"), not tars"
groups=$(ps -o supgrp= -p "$pid")
for g in video dialout plugdev; do
    grep -qw $g <<<"$groups" || fail "MainPID $pid lacks group $g ($groups)"
done
ok "runs as user tars with groups video, dialout, plugdev"
"$BINDIR/tars-status" --lcm "$url" --once --json > /tmp/status.json 2>&1 || fail "tars-status: $(cat /tmp/status.json)"
grep -q '"robot":{"link":"ok"' /tmp/status.json || fail "tars-status: $(cat /tmp/status.json)"
ok "the installed tars-status sees the service's robot link ok"

# Hung: no WATCHDOG=1 for 5 s -> SIGABRT, then a restart.
kill -STOP "$pid"
wait_for 30 bash -c '[ "$(systemctl show -p NRestarts --value tars-server)" -ge 1 ] &&
    [ "$(systemctl is-active tars-server)" = active ]' ||
    fail "a SIGSTOPped server was not restarted by the watchdog ($(show NRestarts) restarts, $(show ActiveState))"
pid2=$(show MainPID)
[ "$pid2" != "$pid" ] || fail "same MainPID after the watchdog"
journalctl --no-pager -u tars-server | grep -qi 'watchdog' ||
    fail "the journal does not mention the watchdog"
ok "hung server (SIGSTOP): watchdog timeout after WatchdogSec=5s, restarted (pid $pid -> $pid2)"

kill -KILL "$pid2"
wait_for 20 bash -c '[ "$(systemctl show -p NRestarts --value tars-server)" -ge 2 ] &&
    [ "$(systemctl is-active tars-server)" = active ]' ||
    fail "a killed server was not restarted ($(show NRestarts) restarts, $(show ActiveState))"
ok "crashed server (SIGKILL): restarted (Restart=on-failure, RestartSec=2s)"

# tars-master.service (a master-arm-only site) conflicts with it. There is
# no DAQ board here, so tars-master itself fails at its device; what is
# checked is that starting it stopped tars-server.
systemctl start tars-master 2>/dev/null
[ "$(systemctl is-active tars-server)" = inactive ] ||
    fail "tars-server is $(systemctl is-active tars-server) after starting tars-master (Conflicts=)"
ok "starting tars-master stops tars-server (Conflicts=); tars-master without a DAQ: $(systemctl is-active tars-master), journal: $(journalctl --no-pager -u tars-master -o cat | grep -m1 'tars-server:')"
systemctl stop tars-master
systemctl reset-failed tars-master 2>/dev/null
systemctl start tars-server || fail "tars-server did not start again after tars-master"

# A configuration error: exit 2, not restarted.
echo 'width = wide' >> "$CONF"
systemctl restart tars-server 2>/dev/null
wait_for 20 bash -c '[ "$(systemctl show -p ActiveState --value tars-server)" = failed ]' ||
    fail "a bad config did not leave the unit failed ($(show ActiveState))"
[ "$(show ExecMainStatus)" = 2 ] || fail "exit status $(show ExecMainStatus), want 2"
restarts=$(show NRestarts)
sleep 4 # RestartSec=2s: a restart would have come by now
[ "$(show ActiveState)" = failed ] && [ "$(show NRestarts)" = "$restarts" ] ||
    fail "restarted after exit 2 ($(show ActiveState), $(show NRestarts) restarts)"
journalctl --no-pager -u tars-server | grep -q 'width' ||
    fail "the journal does not name the bad field: $(journalctl --no-pager -u tars-server | tail -3)"
ok "config error: exit 2, not restarted (RestartPreventExitStatus=2); the journal names the field: $(journalctl --no-pager -u tars-server -o cat | grep width | tail -1)"
echo done >> $out
systemctl --no-block poweroff
DRIVER

# PID 1's world: an overlay root, the package installed in it, the test units.
cat > "$tmp/inner.sh" <<INNER
#!/bin/bash
set -eu
mount --make-rprivate /
mount -t tmpfs tmpfs "$tmp/ov"
mkdir -p "$tmp/ov/upper" "$tmp/ov/work" "$tmp/root"
mount -t overlay overlay -o lowerdir=/,upperdir=$tmp/ov/upper,workdir=$tmp/ov/work "$tmp/root"
r=$tmp/root
mount --rbind /dev \$r/dev
mount --rbind /sys \$r/sys
mount -o remount,bind,ro \$r/sys
mount -t proc proc \$r/proc
mount --bind \$r/proc/sys \$r/proc/sys
mount -o remount,bind,ro \$r/proc/sys
mount -t tmpfs tmpfs \$r/run
mount -t tmpfs tmpfs \$r/tmp
mkdir -p \$r/srv/tars-result
mount --bind "$tmp/result" \$r/srv/tars-result
if [ $mode = deb ]; then
    cp "$deb" \$r/tmp/tars.deb
    chroot \$r dpkg -i /tmp/tars.deb > "$tmp/result/dpkg.log" 2>&1
else
    chroot \$r cmake --install "$build" > "$tmp/result/dpkg.log" 2>&1
    chroot \$r sh "$src/server/dist/postinst" configure >> "$tmp/result/dpkg.log" 2>&1
fi
unit=\$(ls \$r/usr/lib/systemd/system/tars-server.service \$r/usr/local/lib/systemd/system/tars-server.service 2>/dev/null | head -n 1)
conf=\$(sed -n 's/^ExecStart=.*--config \([^ ]*\).*/\1/p' "\$unit")
bindir=\$(dirname "\$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "\$unit")")
echo "CONF=\$conf" > "$tmp/result/env"
echo "BINDIR=\$bindir" >> "$tmp/result/env"
# The site: the emulated controller on a pty behind a stable name (as udev
# gives /dev/tars/robot), owned by the tars user, and multicast on lo.
cat > \$r/\$conf <<CONF
robot = serial:/run/tars-emu/robot
lcm = udpm://239.255.76.67:7769?ttl=0
CONF
# Units that could reach outside the namespaces (the kernel's modules,
# binfmt, the clock) or that have no business here: masked in the overlay.
for u in timers.target systemd-timesyncd.service systemd-modules-load.service \
         systemd-binfmt.service proc-sys-fs-binfmt_misc.automount systemd-pstore.service \
         e2scrub_reap.service systemd-udevd.service systemd-udev-trigger.service \
         systemd-sysctl.service systemd-hwdb-update.service getty.target; do
    ln -sf /dev/null \$r/etc/systemd/system/\$u
done
cat > \$r/etc/systemd/system/tars-test-net.service <<UNIT
[Unit]
Description=test: multicast route on lo
DefaultDependencies=no
[Service]
Type=oneshot
RemainAfterExit=yes
ExecStart=/bin/sh -c 'ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo'
UNIT
cat > \$r/etc/systemd/system/tars-test-emu.service <<UNIT
[Unit]
Description=test: the emulated PUMA controller on a pty
[Service]
User=tars
RuntimeDirectory=tars-emu
ExecStart=$build/bin/tars-puma-emu --link /run/tars-emu/robot
ExecStartPost=/bin/sh -c 'until [ -e /run/tars-emu/robot ]; do sleep 0.1; done'
UNIT
cat > \$r/etc/systemd/system/tars-test.target <<UNIT
[Unit]
Description=test: systemd for tars-server.service
Requires=tars-test-driver.service
UNIT
cat > \$r/etc/systemd/system/tars-test-driver.service <<UNIT
[Unit]
Description=test: drives tars-server.service
Requires=tars-test-net.service tars-test-emu.service
After=tars-test-net.service tars-test-emu.service
[Service]
Type=oneshot
ExecStart=/bin/bash /srv/tars-result/driver.sh
ExecStopPost=/bin/systemctl --no-block poweroff
StandardOutput=journal+console
UNIT
export container=tars-test
exec chroot \$r /lib/systemd/systemd --system --unit=tars-test.target --log-level=notice
INNER
mkdir -p "$tmp/ov"
cp "$tmp/driver.sh" "$tmp/result/driver.sh"
chmod +x "$tmp/inner.sh"
timeout 240 unshare --kill-child=SIGKILL --pid --fork --mount --net --uts --ipc bash "$tmp/inner.sh" \
    > "$tmp/systemd.log" 2>&1
rc=$?
cat "$tmp/result/log"
grep -q '^done' "$tmp/result/log" || {
    echo "test-systemd: the driver did not finish (systemd exit $rc); systemd said:"
    tail -40 "$tmp/systemd.log"; cat "$tmp/result/dpkg.log" 2>/dev/null | tail -5; exit 1; }
grep -q '^FAIL' "$tmp/result/log" && exit 1
echo "test-systemd: all checks passed"
