/* The server's one tty layer: the `serial:PATH?baud=N` device string, the
 * baud table, raw mode, and the one choke point for serial I/O. Both the
 * robot link (server/robot/) and the master arm's serial variant
 * (server/master/) open and talk to their ttys only through here.
 *
 * No state of its own: the caller owns the fd (and may reopen it after an
 * unplug with the same parsed spec). Functions return 0 or -errno and never
 * print; the parser writes a one-line reason naming the field at fault
 * (docs/conventions.md).
 *
 *   serial_spec_t sp;
 *   char err[256];
 *   if (serial_spec_parse("serial:/dev/ttyUSB0?baud=921600", &sp, err, sizeof err) < 0)
 *       -> "serial:/dev/ttyUSB0?baud=921601: baud=921601: not a supported rate (...)"
 *   const char *what;
 *   int fd = serial_open(&sp, &what);          // raw 8N1, no flow control, flushed
 *   if (fd < 0) -> "serial:/dev/ttyUSB0: <what>: <strerror(-fd)>"
 *   size_t n;
 *   int rc = serial_io(fd, SERIAL_READ, buf, sizeof buf, &n);  // 0, -EAGAIN, -EIO (hangup)
 */
#ifndef TARS_SERIAL_PORT_H
#define TARS_SERIAL_PORT_H

#include <stddef.h>

#define SERIAL_PATH_MAX 200
#define SERIAL_DEFAULT_BAUD 115200L

typedef struct {
    char spec[SERIAL_PATH_MAX + 64]; /* the string as given, for error text */
    char path[SERIAL_PATH_MAX];      /* the device node (a symlink is followed at each open) */
    long baud;                       /* bits/s, one of the table's rates */
} serial_spec_t;

/* Parses "serial:PATH" or "serial:PATH?baud=N" (N a rate of the table,
 * default 115200). 0, or -EINVAL with a reason in err that names the spec
 * and the field: the scheme, the path, the option name or the baud value. */
int serial_spec_parse(const char *spec, serial_spec_t *out, char *err, size_t errlen);

/* The rates the table holds, ascending (9600 .. 4000000); *n their count. */
const long *serial_baud_rates(size_t *n);
/* 1 when baud is one of them, else 0. */
int serial_baud_supported(long baud);

/* Opens sp->path O_RDWR|O_NOCTTY|O_NONBLOCK|O_CLOEXEC, refuses what is not a
 * tty (-ENOTTY), applies serial_set_raw() and drops stale input. Returns
 * the fd, or -errno with *what naming the step that failed ("open",
 * "not a tty", "tcgetattr", "cfsetspeed", "tcsetattr", "speed read back"). */
int serial_open(const serial_spec_t *sp, const char **what);

/* Raw 8N1 at baud: no echo, no canonical mode, no CR/LF translation, no
 * signals from ^C bytes, no software (IXON/IXOFF) and no hardware
 * (CRTSCTS) flow control, CLOCAL (no carrier to wait for), VMIN 1 VTIME 0.
 * Checks cfsetspeed and reads the settings back (tcsetattr succeeds when
 * *any* change took). 0 or -errno, *what as for serial_open. */
int serial_set_raw(int fd, long baud, const char **what);

typedef enum { SERIAL_READ, SERIAL_WRITE } serial_op_t;

/* The one choke point for serial I/O: moves up to len bytes, *done says
 * how many. 0 or -errno: -EAGAIN when the non-blocking fd has nothing / no
 * room; -EIO when the device hung up (read() returning 0, which a tty only
 * does on hangup, or EIO: an unplugged USB-serial adapter, a pty whose
 * master closed). Retries EINTR only. */
int serial_io(int fd, serial_op_t op, void *buf, size_t len, size_t *done);

/* Waits up to timeout_ms (-1: forever) until fd is readable. 0 when it is
 * (or it hung up: the next serial_io says which), -ETIMEDOUT, or -errno.
 * Retries EINTR with the remaining time. */
int serial_wait_readable(int fd, int timeout_ms);

#endif
