/* tars-lab: the whole robot site on one machine. Starts the PUMA controller
 * emulator on a pseudo-terminal and tars-server with the V4L2 camera emulator
 * preloaded, wired together, publishing on one LCM URL; runs until SIGINT or
 * SIGTERM (or until a child dies) and then stops everything it started.
 * Tests, `make demo` and the benchmarks use it. */
#include "tars_parse.h"

#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <libgen.h>
#include <limits.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static const char *prog = "tars-lab";

typedef struct lab_options {
    const char *lcm, *motion, *format, *encoding, *jpeg_quality, *bindir, *libdir, *emu_config;
    const char *video, *calib, *key, *objects, *robot_log;
    int width, height, fps;
    int no_marker;
} lab_options_t;

static void usage(FILE *out)
{
    fprintf(out,
            "usage: %s [--lcm URL] [--motion demo|hold] [--width W] [--height H] [--fps F]\n"
            "       [--format YUYV|RGB24|GREY|MJPEG] [--encoding raw|jpeg] [--jpeg-quality Q]\n"
            "       [--cameras SPECS] [--video scene|pattern] [--calib DIR] [--key FILE]\n"
            "       [--objects FILE|none] [--no-marker] [--robot-log PATH] [--bindir DIR] [--libdir DIR]\n"
            "\n"
            "Starts the emulated robot site: tars-puma-emu on a pseudo-terminal, two emulated\n"
            "V4L2 cameras (/dev/video0 left, /dev/video1 right, via LD_PRELOAD of\n"
            "libtars_v4l2emu.so) and tars-server wired to them, publishing on URL.\n"
            "Prints 'tars-lab: ready' on stdout once everything runs. SIGINT/SIGTERM stop\n"
            "it and everything it started; if a child dies, the rest is stopped too and\n"
            "the exit status is non-zero.\n"
            "  --motion demo    the emulated arm moves by itself (default: hold)\n"
            "  --format, --encoding, --jpeg-quality  passed to tars-server\n"
            "  --key FILE       passed to tars-server: plan execution with this shared key\n"
            "                   (tars-keygen; then tars-plan send --key FILE ...)\n"
            "  --cameras SPECS  TARS_V4L2EMU device specs instead of the default pair\n"
            "                   (docs/v4l2emu.md)\n"
            "  --video pattern  the cameras show the emulator's test pattern (default: cheap,\n"
            "                   for tests and benchmarks of the transport)\n"
            "  --video scene    the cameras film the emulated arm at its true joint state,\n"
            "                   with the lab around it (make demo; ~10 ms of rendering per\n"
            "                   frame per camera inside tars-server; docs/lab_scene.md)\n"
            "  --calib DIR      ground-truth left.yaml, left_pose.yaml, right.yaml and\n"
            "                   right_pose.yaml of the filmed cameras (default: the ones\n"
            "                   in the source tree, firmware_shims/lab)\n"
            "  --objects FILE   the real objects the scene cameras film besides the arm\n"
            "                   (scene file, docs/lab_scene.md; default: DIR/lab_objects.yaml\n"
            "                   of --calib when it exists: a table, a box on it and a post);\n"
            "                   none: only the arm and the room\n"
            "  --no-marker      film the gripper without its registration marker plate\n"
            "                   (a chessboard, tars-calib register; docs/calibration.md)\n"
            "  --robot-log PATH the emulated arm's ground-truth log (tars-puma-emu --log:\n"
            "                   its true joint angles at 50 Hz on CLOCK_MONOTONIC, every\n"
            "                   setpoint it applied), the oracle of tests and of a lab's\n"
            "                   own checks\n"
            "  --bindir/--libdir where tars-server, tars-puma-emu and libtars_v4l2emu.so\n"
            "                   are (default: beside this program, ../lib)\n",
            prog);
}

static int64_t mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* fork + exec with the lab's signals restored, dying with the lab (so a
 * `kill -9` of tars-lab leaves nothing behind), stdout optionally a pipe;
 * with `fifo_prio` > 0, SCHED_FIFO at that priority when this process may
 * (before exec, so every thread of the program has it). */
static pid_t spawn(char *const argv[], char *const envp[], int *stdout_pipe, int fifo_prio)
{
    int p[2] = {-1, -1};
    if (stdout_pipe && pipe2(p, O_CLOEXEC) < 0)
        return -1;
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        sigset_t none;
        sigemptyset(&none);
        sigprocmask(SIG_SETMASK, &none, NULL);
        prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (getppid() != parent)
            _exit(127);
        if (stdout_pipe)
            dup2(p[1], STDOUT_FILENO);
        if (fifo_prio > 0) {
            struct sched_param sp = {.sched_priority = fifo_prio};
            (void)sched_setscheduler(0, SCHED_FIFO, &sp); /* checked by the parent */
        }
        execve(argv[0], argv, envp);
        fprintf(stderr, "%s: exec %s: %s\n", prog, argv[0], strerror(errno));
        _exit(127);
    }
    if (stdout_pipe) {
        close(p[1]);
        *stdout_pipe = p[0];
    }
    return pid;
}

/* Reads the emulator's first line "pty /dev/pts/N" within timeout_ms. */
static int read_pty_line(int fd, char *path, size_t len, int timeout_ms)
{
    char buf[256];
    size_t n = 0;
    int64_t deadline = mono_ms() + timeout_ms;
    while (n < sizeof buf - 1) {
        int left = (int)(deadline - mono_ms());
        struct pollfd pfd = {.fd = fd, .events = POLLIN};
        if (left <= 0 || poll(&pfd, 1, left) <= 0)
            return -ETIMEDOUT;
        ssize_t r = read(fd, buf + n, 1);
        if (r <= 0)
            return -EPIPE;
        if (buf[n] == '\n') {
            buf[n] = '\0';
            if (strncmp(buf, "pty ", 4) != 0 || strlen(buf + 4) >= len)
                return -EPROTO;
            strcpy(path, buf + 4);
            return 0;
        }
        n++;
    }
    return -EPROTO;
}

static int check_exec(const char *path)
{
    if (access(path, X_OK) != 0) {
        fprintf(stderr, "%s: %s: %s (build it with `make`)\n", prog, path, strerror(errno));
        return -1;
    }
    return 0;
}

/* SIGTERM, then SIGKILL after grace_ms; reaps. */
static void stop_child(pid_t pid, const char *name, int grace_ms)
{
    if (pid <= 0)
        return;
    kill(pid, SIGTERM);
    int64_t deadline = mono_ms() + grace_ms;
    while (mono_ms() < deadline) {
        if (waitpid(pid, NULL, WNOHANG) == pid)
            return;
        struct timespec ts = {0, 10 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
    fprintf(stderr, "%s: %s did not stop within %d ms, killing it\n", prog, name, grace_ms);
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
}

static char *env_entry(const char *key, const char *value)
{
    size_t n = strlen(key) + strlen(value) + 2;
    char *s = malloc(n);
    if (s)
        snprintf(s, n, "%s=%s", key, value);
    return s;
}

int main(int argc, char **argv)
{
    static char self_dir[PATH_MAX], default_lib[PATH_MAX + 8];
    lab_options_t o = {.lcm = NULL, .motion = "hold", .format = NULL, .width = 640,
                       .height = 480, .fps = 30, .video = "pattern", .calib = TARS_LAB_CALIB_DIR};
    static const struct option opts[] = {
        {"lcm", required_argument, 0, 'l'},    {"motion", required_argument, 0, 'm'},
        {"width", required_argument, 0, 'w'},  {"height", required_argument, 0, 'y'},
        {"fps", required_argument, 0, 'f'},    {"format", required_argument, 0, 'F'},
        {"cameras", required_argument, 0, 'c'}, {"bindir", required_argument, 0, 'b'},
        {"encoding", required_argument, 0, 'e'}, {"jpeg-quality", required_argument, 0, 'q'},
        {"libdir", required_argument, 0, 'L'}, {"help", no_argument, 0, 'H'},
        {"video", required_argument, 0, 'V'},  {"calib", required_argument, 0, 'C'},
        {"key", required_argument, 0, 'k'},    {"objects", required_argument, 0, 'O'},
        {"no-marker", no_argument, 0, 'M'},
        {"robot-log", required_argument, 0, 'R'},
        {0, 0, 0, 0}};
    int c;
    argv[0] = (char *)prog; /* getopt's messages name the tool, not its path */
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'l': o.lcm = optarg; break;
        case 'm': o.motion = optarg; break;
        case 'w':
            if (tars_parse_int(optarg, 1, 100000, &o.width)) {
                fprintf(stderr, "%s: --width: '%s' is not a whole number\n", prog, optarg);
                return 2;
            }
            break;
        case 'y':
            if (tars_parse_int(optarg, 1, 100000, &o.height)) {
                fprintf(stderr, "%s: --height: '%s' is not a whole number\n", prog, optarg);
                return 2;
            }
            break;
        case 'f':
            if (tars_parse_int(optarg, 1, 100000, &o.fps)) {
                fprintf(stderr, "%s: --fps: '%s' is not a whole number\n", prog, optarg);
                return 2;
            }
            break;
        case 'F': o.format = optarg; break;
        case 'c': o.emu_config = optarg; break;
        case 'e': o.encoding = optarg; break;
        case 'q': o.jpeg_quality = optarg; break;
        case 'b': o.bindir = optarg; break;
        case 'L': o.libdir = optarg; break;
        case 'V': o.video = optarg; break;
        case 'C': o.calib = optarg; break;
        case 'k': o.key = optarg; break;
        case 'O': o.objects = optarg; break;
        case 'M': o.no_marker = 1; break;
        case 'R': o.robot_log = optarg; break;
        case 'h':
        case 'H': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return 2;
    }
    if (strcmp(o.motion, "demo") && strcmp(o.motion, "hold")) {
        fprintf(stderr, "%s: --motion: '%s' is not demo or hold\n", prog, o.motion);
        return 2;
    }
    if (strcmp(o.video, "scene") && strcmp(o.video, "pattern")) {
        fprintf(stderr, "%s: --video: '%s' is not scene or pattern\n", prog, o.video);
        return 2;
    }
    if (o.width < 16 || o.height < 16 || o.fps < 1 || o.fps > 1000) {
        fprintf(stderr, "%s: --width/--height/--fps: %dx%d at %d fps is not a camera mode\n",
                prog, o.width, o.height, o.fps);
        return 2;
    }
    ssize_t n = readlink("/proc/self/exe", self_dir, sizeof self_dir - 1);
    if (n <= 0) {
        fprintf(stderr, "%s: /proc/self/exe: %s\n", prog, strerror(errno));
        return 1;
    }
    self_dir[n] = '\0';
    dirname(self_dir);
    if (!o.bindir)
        o.bindir = self_dir;
    if (!o.libdir) {
        snprintf(default_lib, sizeof default_lib, "%s/../lib", self_dir);
        o.libdir = default_lib;
    }

    char server[PATH_MAX + 16], puma[PATH_MAX + 16], emu_lib[PATH_MAX + 32];
    snprintf(server, sizeof server, "%s/tars-server", o.bindir);
    snprintf(puma, sizeof puma, "%s/tars-puma-emu", o.bindir);
    snprintf(emu_lib, sizeof emu_lib, "%s/libtars_v4l2emu.so", o.libdir);
    if (check_exec(server) || check_exec(puma))
        return 1;
    if (access(emu_lib, R_OK) != 0) {
        fprintf(stderr, "%s: %s: %s (build it with `make`)\n", prog, emu_lib, strerror(errno));
        return 1;
    }

    /* Signals (and child deaths) arrive on one signalfd; nothing runs in a handler. */
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    sigaddset(&mask, SIGCHLD);
    sigprocmask(SIG_BLOCK, &mask, NULL);
    int sfd = signalfd(-1, &mask, SFD_CLOEXEC);
    if (sfd < 0) {
        fprintf(stderr, "%s: signalfd: %s\n", prog, strerror(errno));
        return 1;
    }

    extern char **environ;
    int rc = 1;
    pid_t puma_pid = -1, server_pid = -1;
    char **env = NULL;  /* the server's environment */
    size_t first_own = 0;
    int puma_out = -1;
    char pty[128];
    /* --video scene with the default cameras: the emulator writes its true
     * pose into a shared-memory ring that the filmed cameras read. */
    const int film = strcmp(o.video, "scene") == 0 && !o.emu_config;
    char truth_name[64];
    snprintf(truth_name, sizeof truth_name, "/tars-lab-truth-%d", (int)getpid());
    if (film) {
        static const char *const files[] = {"left.yaml", "left_pose.yaml", "right.yaml",
                                            "right_pose.yaml"};
        for (int i = 0; i < 4; i++) {
            char f[PATH_MAX + 32];
            snprintf(f, sizeof f, "%s/%s", o.calib, files[i]);
            if (access(f, R_OK) != 0) {
                fprintf(stderr, "%s: --calib %s: %s\n", prog, f, strerror(errno));
                goto out;
            }
        }
    }
    char *puma_argv[8] = {puma, "--motion", (char *)o.motion};
    int pa = 3;
    if (film) {
        puma_argv[pa++] = "--truth";
        puma_argv[pa++] = truth_name;
    }
    if (o.robot_log) {
        puma_argv[pa++] = "--log";
        puma_argv[pa++] = (char *)o.robot_log;
    }
    /* The emulator stands for a controller with a CPU of its own: on a
     * loaded PC its state replies must not wait behind the filmed video's
     * rendering (a state 144 ms late made the demo's plan ROBOT_NOT_READY). */
    puma_pid = spawn(puma_argv, environ, &puma_out, 50);
    if (puma_pid < 0) {
        fprintf(stderr, "%s: start %s: %s\n", prog, puma, strerror(errno));
        goto out;
    }
    int e = read_pty_line(puma_out, pty, sizeof pty, 5000);
    if (e) {
        fprintf(stderr, "%s: %s did not report its pseudo-terminal: %s\n", prog, puma,
                strerror(-e));
        goto out;
    }
    /* Its pty line came after the exec: the policy is settled. */
    if (sched_getscheduler(puma_pid) != SCHED_FIFO)
        fprintf(stderr,
                "%s: controller emulator at normal priority (SCHED_FIFO not allowed: run as "
                "root, or with CAP_SYS_NICE); on a loaded machine its state may be late\n",
                prog);

    /* Environment of the server: ours plus the camera emulator. */
    char cams[3 * PATH_MAX + 1024], scene[2][PATH_MAX + 300] = {"", ""};
    /* The filmed objects: --objects, else the calibration's lab_objects.yaml. */
    char objects[PATH_MAX + 64] = "";
    if (film && o.objects && strcmp(o.objects, "none") != 0) {
        if (o.objects[0] != '/' || access(o.objects, R_OK) != 0) {
            fprintf(stderr, "%s: --objects %s: %s\n", prog, o.objects,
                    o.objects[0] != '/' ? "must be an absolute path" : strerror(errno));
            goto out;
        }
        snprintf(objects, sizeof objects, "&scene=%s", o.objects);
    } else if (film && !o.objects) {
        char f[PATH_MAX];
        int len = snprintf(f, sizeof f, "%s/lab_objects.yaml", o.calib);
        if (len > 0 && len < (int)sizeof f && access(f, R_OK) == 0 && f[0] == '/')
            snprintf(objects, sizeof objects, "&scene=%s", f);
    }
    for (int i = 0; film && i < 2; i++) {
        const char *eye = i ? "right" : "left";
        snprintf(scene[i], sizeof scene[i],
                 "&source=scene&calib=%s/%s.yaml&pose=%s/%s_pose.yaml&truth=%s%s&marker=%d",
                 o.calib, eye, o.calib, eye, truth_name, objects, !o.no_marker);
    }
    if (o.emu_config)
        snprintf(cams, sizeof cams, "%s", o.emu_config);
    else
        snprintf(cams, sizeof cams,
                 "/dev/video0?width=%d&height=%d&fps=%d&name=tars-lab left&hue=0"
                 "&formats=YUYV,RGB24,GREY,MJPEG%s;"
                 "/dev/video1?width=%d&height=%d&fps=%d&name=tars-lab right&hue=120"
                 "&formats=YUYV,RGB24,GREY,MJPEG"
                 "&phase_us=%d%s",
                 o.width, o.height, o.fps, scene[0], o.width, o.height, o.fps,
                 1000000 / o.fps / 8, scene[1]);
    size_t nenv = 0;
    while (environ[nenv])
        nenv++;
    env = calloc(nenv + 4, sizeof *env);
    if (!env) {
        fprintf(stderr, "%s: out of memory\n", prog);
        goto out;
    }
    size_t k = 0;
    const char *asan = getenv("ASAN_OPTIONS");
    char asan_opts[512];
    snprintf(asan_opts, sizeof asan_opts, "%s%sverify_asan_link_order=0", asan ? asan : "",
             asan && *asan ? ":" : "");
    for (size_t i = 0; i < nenv; i++)
        if (strncmp(environ[i], "LD_PRELOAD=", 11) && strncmp(environ[i], "TARS_V4L2EMU", 12) &&
            strncmp(environ[i], "ASAN_OPTIONS=", 13))
            env[k++] = environ[i];
    first_own = k; /* entries from here on are ours to free */
    env[k++] = env_entry("LD_PRELOAD", emu_lib);
    env[k++] = env_entry("TARS_V4L2EMU", cams);
    /* In the asan build the preloaded emulator links libasan without coming
     * first; tell ASan that is intended. Ignored by non-sanitized builds. */
    env[k++] = env_entry("ASAN_OPTIONS", asan_opts);

    char robot[160];
    snprintf(robot, sizeof robot, "serial:%s", pty);
    char w[16], h[16], f[16];
    snprintf(w, sizeof w, "%d", o.width);
    snprintf(h, sizeof h, "%d", o.height);
    snprintf(f, sizeof f, "%d", o.fps);
    char *server_argv[24] = {server, "--left", "v4l2:/dev/video0", "--right", "v4l2:/dev/video1",
                             "--robot", robot, "--width", w, "--height", h, "--fps", f};
    int a = 13;
    if (o.lcm) {
        server_argv[a++] = "--lcm";
        server_argv[a++] = (char *)o.lcm;
    }
    if (o.format) {
        server_argv[a++] = "--format";
        server_argv[a++] = (char *)o.format;
    }
    if (o.encoding) {
        server_argv[a++] = "--encoding";
        server_argv[a++] = (char *)o.encoding;
    }
    if (o.jpeg_quality) {
        server_argv[a++] = "--jpeg-quality";
        server_argv[a++] = (char *)o.jpeg_quality;
    }
    if (o.key) {
        server_argv[a++] = "--key";
        server_argv[a++] = (char *)o.key;
    }
    server_argv[a] = NULL;
    server_pid = spawn(server_argv, env, NULL, 0);
    if (server_pid < 0) {
        fprintf(stderr, "%s: start %s: %s\n", prog, server, strerror(errno));
        goto out;
    }
    /* The server fails fast on bad devices or a bad URL; give it a moment
     * before saying ready, so a caller never waits on a dead lab. */
    struct pollfd pfd = {.fd = sfd, .events = POLLIN};
    int64_t settle = mono_ms() + 300;
    int stopping = 0;
    for (;;) {
        int left = settle > 0 ? (int)(settle - mono_ms()) : -1;
        if (settle > 0 && left <= 0) {
            printf("%s: ready: robot %s, cameras /dev/video0 /dev/video1, LCM %s\n", prog, pty,
                   o.lcm ? o.lcm : "(default)");
            fflush(stdout);
            settle = 0;
            continue;
        }
        if (poll(&pfd, 1, left) <= 0)
            continue;
        struct signalfd_siginfo si;
        if (read(sfd, &si, sizeof si) != sizeof si)
            continue;
        if (si.ssi_signo == SIGCHLD) {
            int status;
            pid_t p;
            while ((p = waitpid(-1, &status, WNOHANG)) > 0) {
                const char *name = p == server_pid ? "tars-server" : "tars-puma-emu";
                if (WIFEXITED(status))
                    fprintf(stderr, "%s: %s exited with status %d\n", prog, name,
                            WEXITSTATUS(status));
                else
                    fprintf(stderr, "%s: %s killed by %s\n", prog, name,
                            strsignal(WTERMSIG(status)));
                if (p == server_pid)
                    server_pid = -1;
                else if (p == puma_pid)
                    puma_pid = -1;
                stopping = 1;
            }
            if (stopping)
                break;
            continue;
        }
        rc = 0;
        break;
    }
out:
    stop_child(server_pid, "tars-server", 3000);
    stop_child(puma_pid, "tars-puma-emu", 3000);
    if (puma_out >= 0)
        close(puma_out);
    close(sfd);
    for (size_t i = first_own; env && env[i]; i++)
        free(env[i]);
    free(env);
    return rc;
}
