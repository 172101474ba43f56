/* tars-master-emu: the emulated master-arm DAQ board as a program, for the
 * demo and for trying tars-server by hand. See --help. */
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "master_emu.h"
#include "tars_time.h"

#define MAX_FAULTS 32

static void usage(FILE *f)
{
    fprintf(f,
            "usage: tars-master-emu [options] [-- COMMAND [ARGS...]]\n"
            "       tars-master-emu --serial [options]\n"
            "\n"
            "Emulates the TARS master-arm DAQ board (docs/master_arm.md).\n"
            "USB (default): an emulated usbfs device 001/002 through umockdev; the real\n"
            "  libusb of COMMAND (started with UMOCKDEV_DIR and libumockdev-preload) sees\n"
            "  it, e.g. -- tars-server --master usb:1209:0001. Without COMMAND, prints\n"
            "  'usb VVVV:PPPP UMOCKDEV_DIR=...' and serves until SIGINT/SIGTERM.\n"
            "--serial: the serial variant on a pty; prints 'pty /dev/pts/N'.\n"
            "\n"
            "  --rate HZ            samples per second (default 250)\n"
            "  --vid HEX --pid HEX  USB ids (default 1209:0001, pid.codes test range)\n"
            "  --serial-number S    USB serial string (default EMU0001)\n"
            "  --press              start with the enable (dead-man) held\n"
            "  --sway COUNTS        sine motion amplitude on every joint (default 200)\n"
            "  --fault MS:KIND      inject KIND MS milliseconds after start; KIND is one of\n"
            "                       stall resume crc range jump gap encoder release press\n"
            "                       unplug replug (repeatable)\n"
            "  -h, --help           this text\n");
}

typedef struct {
    long at_ms;
    emu_fault_t f;
} sched_t;

int main(int argc, char **argv)
{
    emu_board_config_t bc;
    emu_board_config_default(&bc);
    bc.sway_counts = 200;
    unsigned vid = 0x1209, pid = 0x0001;
    const char *serial_number = "EMU0001";
    int serial = 0;
    sched_t sched[MAX_FAULTS];
    int nsched = 0;
    static const struct option opts[] = {
        {"rate", required_argument, 0, 'r'},  {"vid", required_argument, 0, 'V'},
        {"pid", required_argument, 0, 'P'},   {"serial-number", required_argument, 0, 'n'},
        {"press", no_argument, 0, 'p'},       {"sway", required_argument, 0, 's'},
        {"fault", required_argument, 0, 'f'}, {"serial", no_argument, 0, 'S'},
        {"help", no_argument, 0, 'h'},        {0, 0, 0, 0}};
    int c;
    argv[0] = (char *)"tars-master-emu"; /* getopt's messages name the tool, not its path */
    while ((c = getopt_long(argc, argv, "+h", opts, NULL)) != -1) {
        char word[32];
        switch (c) {
        case 'r': bc.rate_hz = (unsigned)strtoul(optarg, NULL, 10); break;
        case 'V': vid = (unsigned)strtoul(optarg, NULL, 16); break;
        case 'P': pid = (unsigned)strtoul(optarg, NULL, 16); break;
        case 'n': serial_number = optarg; break;
        case 'p': bc.buttons |= MASTER_BTN_ENABLE; break;
        case 's': bc.sway_counts = (int32_t)strtol(optarg, NULL, 10); break;
        case 'S': serial = 1; break;
        case 'f':
            if (nsched == MAX_FAULTS || sscanf(optarg, "%ld:%31s", &sched[nsched].at_ms, word) != 2 ||
                emu_fault_parse(word, &sched[nsched].f) != 0) {
                fprintf(stderr, "tars-master-emu: --fault %s: expected MS:KIND (see --help)\n", optarg);
                return 2;
            }
            nsched++;
            break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    char **cmd = optind < argc ? argv + optind : NULL;

    /* umockdev serves ioctls to preloaded processes only, this one included
     * (its testbed thread answers them): re-execute under the preload. */
    const char *pre = getenv("LD_PRELOAD");
    if (!serial && (!pre || !strstr(pre, "umockdev-preload"))) {
        char buf[1024];
        snprintf(buf, sizeof(buf), "libumockdev-preload.so.0%s%s", pre ? ":" : "", pre ? pre : "");
        setenv("LD_PRELOAD", buf, 1);
        execv("/proc/self/exe", argv);
        fprintf(stderr, "tars-master-emu: re-exec under libumockdev-preload: %s\n", strerror(errno));
        return 1;
    }

    /* Block the signals before the emulator starts its threads (umockdev's
     * testbed, libusb's): a thread created with them unblocked would take
     * SIGTERM with its default action and kill us before we stop the child. */
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGCHLD);
    sigprocmask(SIG_BLOCK, &set, NULL);

    char err[256];
    master_emu_t *e = serial ? master_emu_serial_create(&bc, err, sizeof(err))
                             : master_emu_usb_create(&bc, (uint16_t)vid, (uint16_t)pid, serial_number, err,
                                                     sizeof(err));
    if (!e) {
        fprintf(stderr, "tars-master-emu: %s\n", err);
        return 1;
    }
    if (serial)
        printf("pty %s\n", master_emu_path(e));
    else
        printf("usb %04x:%04x UMOCKDEV_DIR=%s\n", vid, pid, getenv("UMOCKDEV_DIR"));
    fflush(stdout);

    pid_t child = -1;
    if (cmd && !serial) {
        child = fork();
        if (child == 0) {
            sigprocmask(SIG_UNBLOCK, &set, NULL);
            execvp(cmd[0], cmd);
            fprintf(stderr, "tars-master-emu: %s: %s\n", cmd[0], strerror(errno));
            _exit(127);
        }
    }
    int64_t t0 = tars_mono_us();
    int done = 0, rc = 0;
    while (!done) {
        int64_t now_ms = (tars_mono_us() - t0) / 1000;
        for (int i = 0; i < nsched; i++)
            if (sched[i].at_ms >= 0 && now_ms >= sched[i].at_ms) {
                emu_board_inject(master_emu_board(e), sched[i].f);
                sched[i].at_ms = -1;
            }
        struct timespec ts = {0, 5 * 1000000};
        int sig = sigtimedwait(&set, NULL, &ts);
        if (sig == SIGINT || sig == SIGTERM) {
            if (child > 0)
                kill(child, SIGTERM);
            done = 1;
        }
        int status;
        if (child > 0 && waitpid(child, &status, WNOHANG) == child) {
            rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            child = -1;
            done = 1;
        }
    }
    if (child > 0)
        waitpid(child, NULL, 0);
    master_emu_destroy(e);
    return rc;
}
