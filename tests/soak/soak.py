#!/usr/bin/env python3
"""make soak: the robot site under faults for SOAK_S seconds (docs/safety.md, "Soak").

Starts tars-puma-emu on a pty (behind a --link symlink, with its control
socket), tars-server on two emulated V4L2 cameras (LD_PRELOAD) with a key,
and then, until the time is up, in a loop:
  * sends a plan from the arm's current pose to the other of two poses with
    `tars-plan send` and records how it ended;
  * changes the serial line's noise between plans (bit errors and lost bytes
    through the emulator's control socket) and every few plans unplugs the
    robot's USB-serial adapter for a moment;
while the cameras drop frames, jitter, return error buffers, and the right
one is unplugged and plugged back once (the emulator's faults).

It watches, over the whole run:
  * what is lost, counted as make bench's transport_raw_vga30_lost counts it:
    camera frames skipped beyond the injected drops (sequence gaps), pairs
    the server formed but replaced before publishing (latest-pair policy:
    stereo_frame_t.dropped_pairs), and pairs published but never received
    (gaps in pair_id that dropped_pairs does not explain);
  * every plan that got no final status;
  * RSS, open fds and threads of every process, every few seconds
    (rss.csv), and fits the growth after the warm-up;
  * the processes themselves: one that exits is a failure.

Writes BUILD/soak/report.json and report.txt and prints the report. Exit 0
when nothing was lost or leaked and every process lived; 1 otherwise; 2 for
a usage or setup error. Not part of make test: a soak has no fixed length.
"""
import json
import math
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time

PROG = "soak"
QN = [0.0, math.radians(45), math.radians(-180), 0.0, math.radians(45), 0.0]  # emulator start
QA = [0.5, math.radians(55), math.radians(-170), 0.2, math.radians(35), 0.4]
URL = "udpm://239.255.76.70:7790?ttl=0&recv_buf_size=8388608"
WARMUP_S = 60.0  # RSS growth is fitted after this (allocators and caches settle)
SAMPLE_S = 5.0

# Thresholds for "leaked": over the run after the warm-up, RSS may grow by at
# most this much (whichever is larger), and fds/threads must come back.
RSS_SLACK_KB = 4096
RSS_SLACK_FRAC = 0.10


def die(msg, code=2):
    print(f"{PROG}: {msg}", file=sys.stderr)
    sys.exit(code)


def proc_stats(pid):
    """(rss_kb, fds, threads) of a live process, or None."""
    try:
        with open(f"/proc/{pid}/status") as f:
            st = f.read()
        rss = int(re.search(r"^VmRSS:\s+(\d+)", st, re.M).group(1))
        thr = int(re.search(r"^Threads:\s+(\d+)", st, re.M).group(1))
        fds = len(os.listdir(f"/proc/{pid}/fd"))
        return rss, fds, thr
    except (OSError, AttributeError):
        return None


class Emu:
    """tars-puma-emu's control socket: one command per line, one answer."""

    def __init__(self, path):
        self.path = path

    def cmd(self, line):
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.settimeout(5)
            s.connect(self.path)
            s.sendall((line + "\n").encode())
            buf = b""
            while not buf.endswith(b"\n"):
                chunk = s.recv(4096)
                if not chunk:
                    break
                buf += chunk
        ans = buf.decode().strip()
        if not ans.startswith("ok"):
            raise RuntimeError(f"tars-puma-emu control '{line}': {ans}")
        return ans

    def stats(self):
        out = {}
        for k, v in re.findall(r"(\w+)[=:](-?\d+)", self.cmd("stats")):
            out[k] = int(v)
        return out


class PairWatch(threading.Thread):
    """Subscribes to TARS_STEREO with LCM 1.5.3's Python binding and follows
    pair_id (stereo_frame_t: fingerprint, utime, pair_id, paired_us,
    publish_us, skew_us, dropped_pairs; big-endian, docs/protocol.md)."""

    def __init__(self, lcm_mod):
        super().__init__(daemon=True)
        self.lc = lcm_mod.LCM(URL)
        self.lc.subscribe("TARS_STEREO", self.on_frame)
        self.first = self.last = None
        self.received = 0
        self.gaps = 0  # pairs missing between received ones
        self.backwards = 0
        self.restarts = 0
        self.dropped_first = self.dropped_last = 0
        self.running = True

    def on_frame(self, _chan, data):
        if len(data) < 8 + 8 * 4 + 4 * 2:
            return
        _utime, pid, _p, _pub, _skew, dropped = struct.unpack_from(">qqqqii", data, 8)
        self.received += 1
        if self.last is None:
            self.first, self.dropped_first = pid, dropped
        elif pid > self.last:
            self.gaps += pid - self.last - 1
        else:
            self.backwards += 1
        self.last = pid
        self.dropped_last = dropped

    def run(self):
        while self.running:
            self.lc.handle_timeout(200)


def run(cmd, timeout, env=None):
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=timeout, env=env)
        return p.returncode, p.stdout
    except subprocess.TimeoutExpired as e:
        return -1, (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) else ""


def plan_text(start, goal):
    """Two waypoints, slow enough for every joint (PCHIP through two points
    peaks at 1.5 dq/T in speed and 6 dq/T^2 in acceleration)."""
    d = max(abs(a - b) for a, b in zip(start, goal))
    t = max(3.0, 1.5 * d / 0.5, math.sqrt(6 * d / 1.0))
    row = lambda q: ", ".join(f"{v:.9f}" for v in q)
    return ("robot: puma560\nplan_id: %d\nwaypoints:\n"
            "  - {q: [%s], t: 0.0, gripper: 1.0}\n  - {q: [%s], t: %.3f, gripper: 0.0}\n"
            % (int(time.time() * 1000) % (1 << 40), row(start), row(goal), t))


def main():
    if len(sys.argv) != 3 or sys.argv[1] in ("-h", "--help"):
        print("usage: soak.py BUILD SECONDS   (make soak SOAK_S=SECONDS)")
        sys.exit(0 if len(sys.argv) == 2 and sys.argv[1] in ("-h", "--help") else 2)
    build = os.path.abspath(sys.argv[1])
    try:
        secs = float(sys.argv[2])
        assert secs >= 30
    except (ValueError, AssertionError):
        die(f"SECONDS: '{sys.argv[2]}' is not a number of seconds >= 30")
    bindir, libdir = f"{build}/bin", f"{build}/lib"
    lcm_root = f"{build}/third_party/lcm-1.5.3"
    for f in (f"{bindir}/tars-server", f"{bindir}/tars-puma-emu", f"{bindir}/tars-plan",
              f"{bindir}/tars-keygen", f"{bindir}/tars-status", f"{libdir}/libtars_v4l2emu.so",
              f"{lcm_root}/lcm/__init__.py"):
        if not os.path.exists(f):
            die(f"{f}: missing (run make first)")
    sys.path.insert(0, lcm_root)
    import lcm  # noqa: E402  (LCM 1.5.3's own binding, from the pinned wheel)

    out = os.environ.get("SOAK_OUT") or f"{build}/soak"
    os.makedirs(out, exist_ok=True)  # its files are overwritten, nothing else is touched
    tmp = tempfile.mkdtemp(prefix="tars-soak-")
    key, link, ctl = f"{tmp}/key", f"{tmp}/robot", f"{tmp}/emu.sock"
    if run([f"{bindir}/tars-keygen", "--out", key], 10)[0] != 0:
        die("tars-keygen failed")

    procs = {}
    logs = {}

    def start(name, argv, env=None):
        logs[name] = open(f"{out}/{name}.log", "w")
        procs[name] = subprocess.Popen(argv, stdout=subprocess.PIPE if name == "emu" else logs[name],
                                       stderr=logs[name], env=env, text=True)
        return procs[name]

    fps = 30
    # Camera faults (docs/v4l2emu.md, "Faults"): the right camera is unplugged
    # a third of the way in and comes back 2 s later.
    unplug_at = int(fps * secs / 3)
    drop_p, drop_every = 0.002, 600  # left: random drops; right: every 600th frame
    cams = (f"/dev/video0?name=left&width=320&height=240&fps={fps}&drop={drop_p}&jitter_us=3000"
            f"&seed=11;/dev/video1?name=right&width=320&height=240&fps={fps}&phase_us=4000"
            f"&drop_every={drop_every}"
            f"&error_every=900&unplug_after={unplug_at}&replug_after_ms=2000")
    emu = start("emu", [f"{bindir}/tars-puma-emu", "--link", link, "--control", ctl,
                        "--ber", "1e-6", "--drop-bytes", "1e-6", "--seed", "5"])
    line = emu.stdout.readline()
    if not line.startswith("pty "):
        die(f"tars-puma-emu did not print its pty line: '{line.strip()}'")
    threading.Thread(target=lambda: [logs["emu"].write(l) for l in emu.stdout], daemon=True).start()
    env = dict(os.environ, LD_PRELOAD=f"{libdir}/libtars_v4l2emu.so", TARS_V4L2EMU=cams,
               ASAN_OPTIONS="verify_asan_link_order=0")
    start("server", [f"{bindir}/tars-server", "--left", "v4l2:/dev/video0", "--right",
                     "v4l2:/dev/video1", "--width", "320", "--height", "240", "--fps", str(fps),
                     "--robot", f"serial:{link}", "--key", key, "--lcm", URL], env)
    watch = PairWatch(lcm)
    watch.start()
    control = Emu(ctl)

    t0 = time.monotonic()
    samples = []  # (t, name, rss, fds, threads)
    plans = {}
    plan_log = []
    died = []
    pose_err = 0
    noise = [("1e-6", "1e-6"), ("1e-5", "1e-6"), ("1e-4", "1e-5"), ("0", "0")]
    cycle = 0
    next_sample = 0.0

    def sample():
        t = time.monotonic() - t0
        for name, p in procs.items():
            if p.poll() is not None:
                continue
            s = proc_stats(p.pid)
            if s:
                samples.append((t, name) + s)

    def alive():
        for name, p in procs.items():
            if p.poll() is not None and name not in [d[0] for d in died]:
                died.append((name, p.returncode, round(time.monotonic() - t0, 1)))
        return not died

    time.sleep(3)
    goal = QA
    while time.monotonic() - t0 < secs and alive():
        if time.monotonic() - t0 >= next_sample:
            sample()
            next_sample += SAMPLE_S
        ber, drop = noise[cycle % len(noise)]
        try:
            control.cmd(f"ber {ber}")
            control.cmd(f"drop {drop}")
            if cycle % 5 == 4:  # the adapter pulled out and put back
                control.cmd("unplug on")
                time.sleep(1.5)
                control.cmd("unplug off")
                time.sleep(2.0)
        except (OSError, RuntimeError) as e:
            plan_log.append(f"{time.monotonic() - t0:8.1f} s  control: {e}")
        rc, txt = run([f"{bindir}/tars-plan", "here", "--lcm", URL, "--timeout", "3"], 10)
        m = re.search(r"q:\s*\[([^\]]+)\]", txt)
        if rc != 0 or not m:
            pose_err += 1
            plan_log.append(f"{time.monotonic() - t0:8.1f} s  here: rc {rc}: {txt.strip()[-200:]}")
            time.sleep(1)
            cycle += 1
            continue
        here = [float(v) for v in m.group(1).split(",")]
        goal = QA if max(abs(a - b) for a, b in zip(here, QA)) > 0.1 else QN
        pf = f"{tmp}/plan.yaml"
        with open(pf, "w") as f:
            f.write(plan_text(here, goal))
        rc, txt = run([f"{bindir}/tars-plan", "send", "--key", key, "--lcm", URL, "--timeout",
                       "30", pf], 60)
        last = txt.strip().splitlines()[-1] if txt.strip() else ""
        # The final status line: "plan N STATE (code C REASON): ..." or "plan N STATE: ..."
        ends = re.findall(r"^plan \d+ ([A-Z_]+)(?: \(code \d+ ([A-Z_]+)\))?", txt, re.M)
        ends = [e for e in ends if e[0] not in ("ACCEPTED", "EXECUTING", "PAUSED")]
        if rc == 0:
            key_ = "COMPLETED"
        elif ends:
            key_ = " ".join(x for x in ends[-1] if x)
        else:
            key_ = f"NO_STATUS (exit {rc})"
        plans[key_] = plans.get(key_, 0) + 1
        plan_log.append(f"{time.monotonic() - t0:8.1f} s  ber {ber} drop {drop}"
                        f"{' +unplug' if cycle % 5 == 4 else ''}: rc {rc}: {last[-160:]}")
        cycle += 1
    sample()
    alive()
    elapsed = time.monotonic() - t0

    # The camera and link counters as the server reports them.
    rc, st = run([f"{bindir}/tars-status", "--lcm", URL, "--once", "--json", "--interval", "1"], 15)
    try:
        status = json.loads(st.strip().splitlines()[-1])
    except (ValueError, IndexError):
        status = {}
    try:
        emu_stats = control.stats()
    except (OSError, RuntimeError):
        emu_stats = {}
    time.sleep(0.5)
    watch.running = False
    for name in ("server", "emu"):
        p = procs[name]
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for name, p in procs.items():
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            died.append((name, "did not stop on SIGTERM", round(elapsed, 1)))
    shutil.rmtree(tmp, ignore_errors=True)

    with open(f"{out}/rss.csv", "w") as f:
        f.write("t_s,process,rss_kb,fds,threads\n")
        for s in samples:
            f.write("%.1f,%s,%d,%d,%d\n" % s)

    leaks = {}
    leaked = []
    for name in procs:
        ss = [s for s in samples if s[1] == name]
        warm = [s for s in ss if s[0] >= min(WARMUP_S, elapsed / 3)]
        if len(warm) < 2:
            continue
        t = [s[0] for s in warm]
        r = [s[2] for s in warm]
        n, mt, mr = len(t), sum(t) / len(t), sum(r) / len(r)
        var = sum((x - mt) ** 2 for x in t)
        slope = sum((x - mt) * (y - mr) for x, y in zip(t, r)) / var if var else 0.0
        # A leak grows to the end; a cache or the allocator settles. So the
        # verdict is on the second half of the run after the warm-up.
        half = [x for x in warm if x[0] >= (warm[0][0] + warm[-1][0]) / 2]
        growth = half[-1][2] - half[0][2]
        leaks[name] = {"rss_kb_start": ss[0][2], "rss_kb_warm": r[0], "rss_kb_half": half[0][2],
                       "rss_kb_end": r[-1], "rss_kb_max": max(x[2] for x in ss),
                       "rss_kb_per_hour_fit": round(slope * 3600, 1),
                       "fds_warm": warm[0][3], "fds_end": warm[-1][3],
                       "fds_max": max(x[3] for x in ss), "threads_warm": warm[0][4],
                       "threads_end": warm[-1][4], "samples": n}
        if growth > max(RSS_SLACK_KB, RSS_SLACK_FRAC * half[0][2]):
            leaked.append(f"{name}: RSS grew {growth} kB over the second half "
                          f"({half[0][2]} -> {half[-1][2]} kB)")
        if warm[-1][3] > warm[0][3] + 2:
            leaked.append(f"{name}: open fds {warm[0][3]} -> {warm[-1][3]}")
        if warm[-1][4] > warm[0][4] + 1:
            leaked.append(f"{name}: threads {warm[0][4]} -> {warm[-1][4]}")

    # What counts as lost is what make bench's transport_raw_vga30_lost counts
    # (docs/performance.md): frames the cameras skipped, pairs the server
    # formed but replaced before publishing (dropped_pairs; pair_id counts
    # pairs formed), and pairs published but not received. Camera skips are
    # counted beyond the ones injected (4 sigma of the random draws + 2).
    superseded = watch.dropped_last - watch.dropped_first
    transport = watch.gaps - superseded + watch.backwards
    camera_lost = 0
    cam_rows = []
    for c in status.get("cameras", []):
        seen = (c.get("frames") or 0) + (c.get("drops") or 0)
        inj = drop_p * seen if c.get("name") == "left" else seen / drop_every
        beyond = max(0, (c.get("drops") or 0) - int(inj + 4 * math.sqrt(inj) + 2))
        camera_lost += beyond
        cam_rows.append((c, round(inj), beyond))
    lost = transport + superseded + camera_lost
    unanswered = sum(v for k, v in plans.items() if k.startswith("NO_STATUS"))
    ok = (not died and not leaked and lost == 0 and unanswered == 0 and watch.received > 0 and
          sum(plans.values()) > 0 and len(cam_rows) == 2)  # no camera status: cannot judge
    report = {
        "seconds": round(elapsed, 1),
        "plans": plans,
        "plans_sent": sum(plans.values()),
        "plans_without_final_status": unanswered,
        "pose_read_failures": pose_err,
        "pairs_received": watch.received,
        "lost_total": lost,
        "pairs_lost_in_transport": transport,
        "pairs_superseded_at_server": superseded,
        "camera_frames_skipped_beyond_injected": camera_lost,
        "server": status.get("server") or {},
        "cameras": status.get("cameras", []),
        "robot_reconnects": status.get("robot_reconnects"),
        "faults_at_end": status.get("faults"),
        "emulator": {k: emu_stats[k] for k in sorted(emu_stats)},
        "processes": leaks,
        "died": died,
        "leaked": leaked,
        "verdict": "clean" if ok else "FAILED",
    }
    with open(f"{out}/report.json", "w") as f:
        json.dump(report, f, indent=1)
    lines = [f"soak: {elapsed:.0f} s; plans {sum(plans.values())}: " +
             ", ".join(f"{k} {v}" for k, v in sorted(plans.items())),
             f"soak: pairs received {watch.received}; lost {lost}: {transport} in transport, "
             f"{superseded} superseded at the server, {camera_lost} camera frames skipped beyond "
             f"the injected drops"]
    for c, inj, beyond in cam_rows:
        lines.append(f"soak: camera {c.get('name')}: {c.get('state')}, frames {c.get('frames')}, "
                     f"driver drops {c.get('drops')} (injected ~{inj}, beyond {beyond}), "
                     f"error frames {c.get('error_frames')}")
    lines.append(f"soak: robot reconnects {status.get('robot_reconnects')}, emulator "
                 f"rx_crc_errors {emu_stats.get('rx_crc_errors')}, setpoints_applied "
                 f"{emu_stats.get('setpoints_applied')}")
    for name, l in leaks.items():
        lines.append(f"soak: {name}: RSS {l['rss_kb_start']} kB at start, {l['rss_kb_warm']} after "
                     f"warm-up, {l['rss_kb_half']} at half-time, {l['rss_kb_end']} at end (max "
                     f"{l['rss_kb_max']}, fit {l['rss_kb_per_hour_fit']:+.0f} kB/h); fds "
                     f"{l['fds_warm']} -> {l['fds_end']}; threads {l['threads_warm']} -> "
                     f"{l['threads_end']}")
    for d in died:
        lines.append(f"soak: {d[0]} exited ({d[1]}) at {d[2]} s")
    lines += [f"soak: leak: {x}" for x in leaked]
    lines.append(f"soak: {report['verdict']} (report: {out}/report.json, plans: {out}/plans.log, "
                 f"RSS: {out}/rss.csv)")
    with open(f"{out}/plans.log", "w") as f:
        f.write("\n".join(plan_log) + "\n")
    with open(f"{out}/report.txt", "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
