/* The serial variant of the DAQ board: the same 40-byte packet, COBS-encoded
 * (proto/wire's COBS) and terminated by 0x00, written to a pseudo-terminal
 * by a thread at the board's rate. Boards with a USB-CDC or UART bridge
 * speak this instead of the vendor interrupt endpoint. */
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "master_emu_internal.h"
#include "tars_time.h"
#include "wire.h"

typedef struct {
    int master_fd;
    int slave_fd; /* held open so the pty never enters the no-peer EIO/HUP state */
    pthread_t thread;
    bool started;
    atomic_bool stop;
} serial_dev_t;

static void sleep_until(int64_t t_us)
{
    struct timespec ts = {.tv_sec = t_us / 1000000, .tv_nsec = (t_us % 1000000) * 1000};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
        ;
}

static void *writer(void *arg)
{
    master_emu_t *e = arg;
    serial_dev_t *s = e->impl;
    while (!atomic_load(&s->stop)) {
        uint8_t pkt[MASTER_PKT_LEN], frame[MASTER_PKT_LEN + 4];
        size_t n = 0;
        int64_t now = tars_mono_us();
        if (!emu_board_next(e->board, now, pkt)) {
            int64_t due = emu_board_due_us(e->board);
            /* Stalled or unplugged boards have no due time worth waiting for:
             * look again in 1 ms so a RESUME takes effect promptly. */
            sleep_until(due > now && due - now < 1000 ? due : now + 1000);
            continue;
        }
        if (wire_cobs_encode(pkt, sizeof(pkt), frame, sizeof(frame) - 1, &n) != 0)
            continue;
        frame[n++] = 0x00;
        /* A full pty buffer means nobody reads: drop, as a UART would. */
        ssize_t w = write(s->master_fd, frame, n);
        (void)w;
    }
    return NULL;
}

static void serial_destroy(master_emu_t *e)
{
    serial_dev_t *s = e->impl;
    if (!s)
        return;
    if (s->started) {
        atomic_store(&s->stop, true);
        pthread_join(s->thread, NULL);
    }
    if (s->slave_fd >= 0)
        close(s->slave_fd);
    if (s->master_fd >= 0)
        close(s->master_fd);
    free(s);
    e->impl = NULL;
}

master_emu_t *master_emu_serial_create(const emu_board_config_t *bc, char *err, size_t errlen)
{
    master_emu_t *e = master_emu_alloc(bc, err, errlen);
    if (!e)
        return NULL;
    serial_dev_t *s = calloc(1, sizeof(*s));
    if (!s) {
        snprintf(err, errlen, "master-emu: serial: out of memory");
        goto fail;
    }
    s->master_fd = s->slave_fd = -1;
    e->impl = s;
    e->destroy_impl = serial_destroy;
    const char *what = "posix_openpt";
    s->master_fd = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (s->master_fd < 0 || (what = "grantpt", grantpt(s->master_fd)) != 0 ||
        (what = "unlockpt", unlockpt(s->master_fd)) != 0 ||
        (what = "ptsname_r", ptsname_r(s->master_fd, e->path, sizeof(e->path))) != 0)
        goto fail_errno;
    what = "open slave";
    s->slave_fd = open(e->path, O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (s->slave_fd < 0)
        goto fail_errno;
    struct termios t;
    what = "tcgetattr";
    if (tcgetattr(s->slave_fd, &t) != 0)
        goto fail_errno;
    cfmakeraw(&t);
    cfsetspeed(&t, B115200);
    what = "tcsetattr";
    if (tcsetattr(s->slave_fd, TCSANOW, &t) != 0)
        goto fail_errno;
    if (pthread_create(&s->thread, NULL, writer, e) != 0) {
        snprintf(err, errlen, "master-emu: serial: pthread_create failed");
        goto fail;
    }
    s->started = true;
    return e;
fail_errno:
    snprintf(err, errlen, "master-emu: serial: %s: %s", what, strerror(errno));
fail:
    master_emu_destroy(e);
    return NULL;
}
