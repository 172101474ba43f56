/* The one tty layer; see serial_port.h. */
#include "serial_port.h"
#include "tars_time.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

/* ---- the baud table -------------------------------------------------------- */

/* Up to 4 Mbaud: FTDI and CP210x adapters run 921600..3000000 and faster
 * controller boards use them; Linux has the constants for all of these. */
static const struct {
    long rate;
    speed_t c;
} rates[] = {{9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
             {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
             {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
             {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
             {3500000, B3500000}, {4000000, B4000000}};
#define NRATES (sizeof(rates) / sizeof(rates[0]))

const long *serial_baud_rates(size_t *n)
{
    static long list[NRATES];
    for (size_t i = 0; i < NRATES; i++)
        list[i] = rates[i].rate;
    *n = NRATES;
    return list;
}

static speed_t speed_of(long baud)
{
    for (size_t i = 0; i < NRATES; i++)
        if (rates[i].rate == baud)
            return rates[i].c;
    return 0;
}

int serial_baud_supported(long baud)
{
    return speed_of(baud) != 0;
}

/* ---- the device string ----------------------------------------------------- */

static int parse_baud(const serial_spec_t *sp, const char *val, size_t vlen, long *out, char *err,
                      size_t errlen)
{
    char num[24], *end;
    if (vlen == 0) {
        snprintf(err, errlen, "%s: baud=: missing value (want baud=N, e.g. baud=115200)", sp->spec);
        return -EINVAL;
    }
    if (vlen >= sizeof(num)) {
        snprintf(err, errlen, "%s: baud=%.*s...: not a number", sp->spec, 12, val);
        return -EINVAL;
    }
    memcpy(num, val, vlen);
    num[vlen] = '\0';
    errno = 0;
    long baud = strtol(num, &end, 10);
    if (end == num || *end || errno || num[0] == '-' || num[0] == '+') {
        snprintf(err, errlen, "%s: baud=%s: not a number", sp->spec, num);
        return -EINVAL;
    }
    if (!serial_baud_supported(baud)) {
        snprintf(err, errlen, "%s: baud=%s: not a supported rate (%ld..%ld, standard rates)",
                 sp->spec, num, rates[0].rate, rates[NRATES - 1].rate);
        return -EINVAL;
    }
    *out = baud;
    return 0;
}

int serial_spec_parse(const char *spec, serial_spec_t *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof(*out));
    if (!spec)
        spec = "(null)";
    snprintf(out->spec, sizeof(out->spec), "%s", spec);
    const char *colon = strchr(spec, ':');
    if (!colon) {
        snprintf(err, errlen, "%s: missing scheme (want serial:PATH[?baud=N])", spec);
        return -EINVAL;
    }
    if ((size_t)(colon - spec) != 6 || strncmp(spec, "serial", 6) != 0) {
        snprintf(err, errlen, "%s: unknown scheme '%.*s' (want serial:PATH[?baud=N])", spec,
                 (int)(colon - spec), spec);
        return -EINVAL;
    }
    const char *p = colon + 1, *q = strchr(p, '?');
    size_t plen = q ? (size_t)(q - p) : strlen(p);
    if (plen == 0) {
        snprintf(err, errlen, "%s: missing device path (want serial:PATH[?baud=N])", spec);
        return -EINVAL;
    }
    if (plen >= sizeof(out->path)) {
        snprintf(err, errlen, "%s: device path longer than %d bytes", spec, SERIAL_PATH_MAX - 1);
        return -EINVAL;
    }
    memcpy(out->path, p, plen);
    out->path[plen] = '\0';
    out->baud = SERIAL_DEFAULT_BAUD;
    bool have_baud = false;
    while (q && *q) {
        const char *opt = q + 1, *amp = strchr(opt, '&');
        size_t olen = amp ? (size_t)(amp - opt) : strlen(opt);
        const char *eq = memchr(opt, '=', olen);
        size_t nlen = eq ? (size_t)(eq - opt) : olen;
        if (nlen == 4 && strncmp(opt, "baud", 4) == 0 && eq) {
            if (have_baud) {
                snprintf(err, errlen, "%s: baud given twice", spec);
                return -EINVAL;
            }
            int rc = parse_baud(out, eq + 1, olen - nlen - 1, &out->baud, err, errlen);
            if (rc < 0)
                return rc;
            have_baud = true;
        } else {
            snprintf(err, errlen, "%s: unknown option '%.*s' (want baud=N)", spec, (int)nlen, opt);
            return -EINVAL;
        }
        q = amp;
    }
    return 0;
}

/* ---- raw mode and open ------------------------------------------------------ */

int serial_set_raw(int fd, long baud, const char **what)
{
    struct termios t, back;
    speed_t speed = speed_of(baud);
    if (!speed) {
        *what = "cfsetspeed";
        return -EINVAL;
    }
    *what = "tcgetattr";
    if (tcgetattr(fd, &t) < 0)
        return -errno;
    /* Binary frames: no echo, no CR/LF translation, no signals from ^C
     * bytes, no software flow control eating 0x11/0x13 (cfmakeraw leaves
     * IXOFF alone: clear it too), no RTS/CTS handshake (three-wire cables
     * and USB adapters with CTS floating would never send). CLOCAL: a USB
     * adapter or a pty has no carrier line to wait for. */
    cfmakeraw(&t);
    t.c_iflag &= ~(IXON | IXOFF | IXANY);
    t.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
    t.c_cflag |= CS8 | CLOCAL | CREAD;
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    *what = "cfsetspeed";
    if (cfsetspeed(&t, speed) < 0)
        return -errno;
    *what = "tcsetattr";
    if (tcsetattr(fd, TCSANOW, &t) < 0)
        return -errno;
    /* tcsetattr reports success when any one of the changes took (POSIX):
     * a driver that cannot do the rate keeps its old one silently. Read
     * the settings back and refuse a line that is not what we asked for. */
    *what = "speed read back";
    if (tcgetattr(fd, &back) < 0)
        return -errno;
    if (cfgetospeed(&back) != speed || cfgetispeed(&back) != speed)
        return -EINVAL;
    *what = "raw mode read back";
    if ((back.c_lflag & (ICANON | ECHO | ISIG)) || (back.c_iflag & (IXON | IXOFF)) ||
        (back.c_cflag & (CRTSCTS | PARENB | CSTOPB)) || (back.c_cflag & CSIZE) != CS8)
        return -EINVAL;
    return 0;
}

int serial_open(const serial_spec_t *sp, const char **what)
{
    int rc;
    *what = "open";
    int fd = open(sp->path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return -errno;
    if (!isatty(fd)) {
        *what = "not a tty";
        rc = -ENOTTY;
        goto fail;
    }
    rc = serial_set_raw(fd, sp->baud, what);
    if (rc < 0)
        goto fail;
    /* Drop whatever the line buffered before we came: stale frames carry
     * host receive times that lie, and a half frame costs a resync. */
    tcflush(fd, TCIOFLUSH);
    return fd;
fail:
    close(fd);
    return rc;
}

/* ---- the I/O choke point ---------------------------------------------------- */

int serial_io(int fd, serial_op_t op, void *buf, size_t len, size_t *done)
{
    ssize_t n;
    *done = 0;
    do
        n = op == SERIAL_READ ? read(fd, buf, len) : write(fd, buf, len);
    while (n < 0 && errno == EINTR);
    if (n < 0)
        return errno == EWOULDBLOCK ? -EAGAIN : -errno;
    if (n == 0 && op == SERIAL_READ && len > 0)
        return -EIO; /* hangup: a tty read returns 0 only then */
    *done = (size_t)n;
    return 0;
}

int serial_wait_readable(int fd, int timeout_ms)
{
    int64_t deadline = timeout_ms < 0 ? 0 : (tars_mono_us() / 1000) + timeout_ms;
    for (;;) {
        int left = -1;
        if (timeout_ms >= 0) {
            int64_t l = deadline - (tars_mono_us() / 1000);
            left = l > 0 ? (int)l : 0;
        }
        struct pollfd p = {.fd = fd, .events = POLLIN};
        int r = poll(&p, 1, left);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            return -errno;
        if (r == 0)
            return -ETIMEDOUT;
        if (p.revents & POLLNVAL)
            return -EBADF;
        return 0;
    }
}
