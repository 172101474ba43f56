/* The master arm's serial transport, for boards with a UART or USB-CDC
 * bridge: the same 40-byte packet as the USB variant, COBS-encoded
 * (proto/wire's COBS) and terminated by one 0x00 byte. All tty I/O goes
 * through serial_io_read(). */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "master_internal.h"
#include "host_check.h"
#include "wire.h"

/* A frame larger than this is garbage: COBS of 40 bytes is 41. */
#define FRAME_MAX 64

typedef struct {
    master_transport_t t;
    char path[128];
    char spec[160];
    speed_t speed;
    int fd;
    bool synced; /* a delimiter was seen since open: frame starts are known */
    uint8_t acc[FRAME_MAX];
    size_t acc_len;
    bool acc_overflow;
    uint8_t rx[256];
    size_t rx_len, rx_pos;
} ser_t;

static int64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void ser_close(master_transport_t *t)
{
    ser_t *s = (ser_t *)t;
    if (s->fd >= 0)
        close(s->fd);
    s->fd = -1;
}

static int ser_open(master_transport_t *t, char *err, size_t errlen)
{
    ser_t *s = (ser_t *)t;
    const char *what = "open";
    s->fd = open(s->path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (s->fd < 0)
        goto fail;
    struct termios tio;
    what = "tcgetattr";
    if (tcgetattr(s->fd, &tio) != 0)
        goto fail;
    cfmakeraw(&tio);
    tio.c_cflag |= CLOCAL | CREAD;
    cfsetspeed(&tio, s->speed);
    what = "tcsetattr";
    if (tcsetattr(s->fd, TCSANOW, &tio) != 0)
        goto fail;
    /* Bytes queued before we opened are stale samples: drop them. */
    tcflush(s->fd, TCIFLUSH);
    s->synced = false;
    s->acc_len = 0;
    s->acc_overflow = false;
    s->rx_len = s->rx_pos = 0;
    return 0;
fail:;
    int e = errno;
    char why[256];
    snprintf(err, errlen, "%s: %s: %s", s->spec, what,
             tars_open_error(s->path, e, "dialout", why, sizeof why));
    ser_close(t);
    return e == ENOENT ? -ENODEV : -e;
}

/* The one choke point for tty reads: waits up to timeout_ms for bytes.
 * 0 with bytes in rx, -ETIMEDOUT, -ENODEV on hangup / EOF (an unplugged
 * USB-serial adapter), or -errno. */
static int serial_io_read(ser_t *s, int timeout_ms)
{
    for (;;) {
        struct pollfd p = {.fd = s->fd, .events = POLLIN};
        int r = poll(&p, 1, timeout_ms);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            return -errno;
        if (r == 0)
            return -ETIMEDOUT;
        ssize_t n = read(s->fd, s->rx, sizeof(s->rx));
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0 && errno == EAGAIN)
            continue;
        if (n < 0)
            return errno == EIO ? -ENODEV : -errno;
        if (n == 0)
            return -ENODEV;
        s->rx_len = (size_t)n;
        s->rx_pos = 0;
        return 0;
    }
}

static int ser_read(master_transport_t *t, uint8_t *buf, size_t cap, size_t *len, int timeout_ms)
{
    ser_t *s = (ser_t *)t;
    if (s->fd < 0)
        return -ENODEV;
    int64_t deadline = now_ms() + timeout_ms;
    for (;;) {
        while (s->rx_pos < s->rx_len) {
            uint8_t b = s->rx[s->rx_pos++];
            if (b != 0x00) {
                if (s->acc_len < sizeof(s->acc))
                    s->acc[s->acc_len++] = b;
                else
                    s->acc_overflow = true;
                continue;
            }
            bool was_synced = s->synced, overflow = s->acc_overflow;
            size_t n = s->acc_len;
            s->synced = true;
            s->acc_len = 0;
            s->acc_overflow = false;
            if (!was_synced || n == 0)
                continue; /* the tail of a frame begun before open, or an idle delimiter */
            if (overflow || wire_cobs_decode(s->acc, n, buf, cap, len) != 0)
                return -EBADMSG;
            return 0;
        }
        int left = (int)(deadline - now_ms());
        if (left <= 0)
            return -ETIMEDOUT;
        int rc = serial_io_read(s, left);
        if (rc)
            return rc;
    }
}

static void ser_destroy(master_transport_t *t)
{
    ser_close(t);
    free(t);
}

static bool parse_baud(long baud, speed_t *out)
{
    static const struct {
        long b;
        speed_t s;
    } map[] = {{9600, B9600},     {19200, B19200},   {38400, B38400},   {57600, B57600},
               {115200, B115200}, {230400, B230400}, {460800, B460800}, {921600, B921600}};
    for (size_t i = 0; i < sizeof(map) / sizeof(map[0]); i++)
        if (map[i].b == baud) {
            *out = map[i].s;
            return true;
        }
    return false;
}

/* spec: "PATH" or "PATH?baud=N". */
master_transport_t *master_serial_create(const char *spec, char *err, size_t errlen)
{
    ser_t *s = calloc(1, sizeof(*s));
    if (!s) {
        snprintf(err, errlen, "serial:%s: out of memory", spec);
        return NULL;
    }
    s->fd = -1;
    s->speed = B115200;
    snprintf(s->spec, sizeof(s->spec), "serial:%s", spec);
    const char *q = strchr(spec, '?');
    size_t plen = q ? (size_t)(q - spec) : strlen(spec);
    if (plen == 0 || plen >= sizeof(s->path)) {
        snprintf(err, errlen, "%s: expected serial:PATH[?baud=N]", s->spec);
        goto fail;
    }
    memcpy(s->path, spec, plen);
    if (q) {
        char *end = (char *)"";
        long baud = strncmp(q, "?baud=", 6) == 0 ? strtol(q + 6, &end, 10) : -1;
        if (baud < 0 || *end || !parse_baud(baud, &s->speed)) {
            snprintf(err, errlen, "%s: bad option '%s' (expected ?baud=9600..921600)", s->spec, q + 1);
            goto fail;
        }
    }
    s->t.open = ser_open;
    s->t.read = ser_read;
    s->t.close = ser_close;
    s->t.destroy = ser_destroy;
    return &s->t;
fail:
    free(s);
    return NULL;
}
