/* The master arm's serial transport, for boards with a UART or USB-CDC
 * bridge: the same 40-byte packet as the USB variant, COBS-encoded
 * (proto/wire's COBS) and terminated by one 0x00 byte. The device string,
 * raw mode and every read are the serial module's (server/serial/). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "master_internal.h"
#include "host_check.h"
#include "serial_port.h"
#include "wire.h"

/* A frame larger than this is garbage: COBS of 40 bytes is 41. */
#define FRAME_MAX 64

typedef struct {
    master_transport_t t;
    serial_spec_t sp;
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
    const char *what;
    int fd = serial_open(&s->sp, &what);
    if (fd < 0) {
        char why[256];
        snprintf(err, errlen, "%s: %s: %s", s->sp.spec, what,
                 tars_open_error(s->sp.path, -fd, "dialout", why, sizeof why));
        return fd == -ENOENT ? -ENODEV : fd;
    }
    /* serial_open dropped the bytes queued before we opened (stale samples). */
    s->fd = fd;
    s->synced = false;
    s->acc_len = 0;
    s->acc_overflow = false;
    s->rx_len = s->rx_pos = 0;
    return 0;
}

/* Waits up to timeout_ms for bytes into rx. 0 with what arrived in rx
 * (possibly nothing, after a spurious wake-up: the caller waits again for
 * the time left), -ETIMEDOUT, -ENODEV on hangup (an unplugged USB-serial
 * adapter: the serial module's -EIO), or -errno. */
static int fill_rx(ser_t *s, int timeout_ms)
{
    size_t n = 0;
    int rc = serial_wait_readable(s->fd, timeout_ms);
    if (rc < 0)
        return rc;
    rc = serial_io(s->fd, SERIAL_READ, s->rx, sizeof(s->rx), &n);
    if (rc < 0 && rc != -EAGAIN)
        return rc == -EIO ? -ENODEV : rc;
    s->rx_len = n;
    s->rx_pos = 0;
    return 0;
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
        int rc = fill_rx(s, left);
        if (rc)
            return rc;
    }
}

static void ser_destroy(master_transport_t *t)
{
    ser_close(t);
    free(t);
}

/* spec: what follows "serial:", i.e. "PATH" or "PATH?baud=N". */
master_transport_t *master_serial_create(const char *spec, char *err, size_t errlen)
{
    char full[SERIAL_PATH_MAX + 64];
    ser_t *s = calloc(1, sizeof(*s));
    if (!s) {
        snprintf(err, errlen, "serial:%s: out of memory", spec);
        return NULL;
    }
    s->fd = -1;
    snprintf(full, sizeof(full), "serial:%s", spec);
    if (serial_spec_parse(full, &s->sp, err, errlen) < 0) {
        free(s);
        return NULL;
    }
    s->t.open = ser_open;
    s->t.read = ser_read;
    s->t.close = ser_close;
    s->t.destroy = ser_destroy;
    return &s->t;
}
