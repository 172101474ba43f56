/* Check suite of the one tty layer (server/serial/): the serial:PATH?baud=N
 * string, the baud table, raw mode and the I/O choke point, on real
 * pseudo-terminals. The test holds the pty master (the "cable end" a
 * controller would hold) and opens the slave through serial_open(), as the
 * robot link and the master arm open /dev/ttyUSB0. */
#include <check.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

#include "serial_port.h"
#include "check_main.h"

/* ------------------------------------------------------------ fixture */

static int master = -1, slave = -1;
static char slave_path[128];

/* A pty whose slave was left in the tty default (cooked, echo, XON/XOFF):
 * what serial_open must undo. */
static void open_pty(void)
{
    master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    ck_assert_int_ge(master, 0);
    ck_assert_int_eq(grantpt(master), 0);
    ck_assert_int_eq(unlockpt(master), 0);
    ck_assert_int_eq(ptsname_r(master, slave_path, sizeof slave_path), 0);
    struct termios t;
    ck_assert_int_eq(tcgetattr(master, &t), 0);
    t.c_lflag |= ICANON | ECHO | ISIG;
    t.c_iflag |= IXON | IXOFF | ICRNL;
    t.c_oflag |= OPOST | ONLCR;
    t.c_cflag |= CRTSCTS | PARENB;
    ck_assert_int_eq(tcsetattr(master, TCSANOW, &t), 0);
}

static void teardown(void)
{
    if (slave >= 0)
        close(slave);
    if (master >= 0)
        close(master);
    slave = master = -1;
}

static int open_spec(const char *query)
{
    char spec[256], err[256] = "";
    serial_spec_t sp;
    const char *what = "";
    snprintf(spec, sizeof spec, "serial:%s%s", slave_path, query);
    ck_assert_msg(serial_spec_parse(spec, &sp, err, sizeof err) == 0, "%s", err);
    int fd = serial_open(&sp, &what);
    ck_assert_msg(fd >= 0, "%s: %s: %s", spec, what, strerror(-fd));
    return fd;
}

/* Reads from a non-blocking fd until n bytes arrived or nothing more comes
 * for 200 ms. */
static size_t read_all(int fd, unsigned char *buf, size_t n)
{
    size_t got = 0;
    while (got < n) {
        if (serial_wait_readable(fd, 200) == -ETIMEDOUT)
            break;
        size_t k = 0;
        int rc = serial_io(fd, SERIAL_READ, buf + got, n - got, &k);
        if (rc == -EAGAIN)
            continue;
        ck_assert_msg(rc == 0, "read: %s", strerror(-rc));
        got += k;
    }
    return got;
}

/* ------------------------------------------------------------ the string */

START_TEST(spec_defaults_to_115200)
{
    serial_spec_t sp;
    char err[256] = "";
    ck_assert_int_eq(serial_spec_parse("serial:/dev/ttyUSB0", &sp, err, sizeof err), 0);
    ck_assert_str_eq(sp.path, "/dev/ttyUSB0");
    ck_assert_int_eq(sp.baud, 115200);
    ck_assert_int_eq(serial_spec_parse("serial:/dev/serial/by-id/usb-FTDI_x-if00-port0?baud=921600",
                                       &sp, err, sizeof err), 0);
    ck_assert_str_eq(sp.path, "/dev/serial/by-id/usb-FTDI_x-if00-port0");
    ck_assert_int_eq(sp.baud, 921600);
}
END_TEST

/* One table for both users of serial lines: up to 4 Mbaud, every rate
 * accepted by the parser. */
START_TEST(table_reaches_4_mbaud_and_every_rate_parses)
{
    size_t n;
    const long *r = serial_baud_rates(&n);
    ck_assert_uint_ge(n, 12);
    ck_assert_int_eq(r[0], 9600);
    ck_assert_int_eq(r[n - 1], 4000000);
    for (size_t i = 0; i < n; i++) {
        char spec[64], err[256] = "";
        serial_spec_t sp;
        if (i)
            ck_assert_int_lt(r[i - 1], r[i]);
        snprintf(spec, sizeof spec, "serial:/dev/ttyS0?baud=%ld", r[i]);
        ck_assert_msg(serial_spec_parse(spec, &sp, err, sizeof err) == 0, "%s", err);
        ck_assert_int_eq(sp.baud, r[i]);
    }
    ck_assert(serial_baud_supported(921600));
    ck_assert(serial_baud_supported(3000000));
    ck_assert(!serial_baud_supported(921601));
    ck_assert(!serial_baud_supported(0));
}
END_TEST

START_TEST(spec_errors_name_the_field)
{
    static const char *const cases[][2] = {
        {"/dev/ttyUSB0", "missing scheme"},
        {"usb:/dev/ttyUSB0", "unknown scheme 'usb'"},
        {"serial:", "missing device path"},
        {"serial:?baud=9600", "missing device path"},
        {"serial:/dev/ttyUSB0?baud=12", "baud=12: not a supported rate"},
        {"serial:/dev/ttyUSB0?baud=921601", "baud=921601: not a supported rate"},
        {"serial:/dev/ttyUSB0?baud=fast", "baud=fast: not a number"},
        {"serial:/dev/ttyUSB0?baud=-9600", "baud=-9600: not a number"},
        {"serial:/dev/ttyUSB0?baud=9600x", "baud=9600x: not a number"},
        {"serial:/dev/ttyUSB0?baud=", "baud=: missing value"},
        {"serial:/dev/ttyUSB0?parity=even", "unknown option 'parity'"},
        {"serial:/dev/ttyUSB0?baud", "unknown option 'baud'"},
        {"serial:/dev/ttyUSB0?baud=9600&baud=19200", "baud given twice"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        serial_spec_t sp;
        char err[256] = "";
        ck_assert_int_eq(serial_spec_parse(cases[i][0], &sp, err, sizeof err), -EINVAL);
        ck_assert_msg(strncmp(err, cases[i][0], strlen(cases[i][0])) == 0,
                      "'%s' does not start with the spec '%s'", err, cases[i][0]);
        ck_assert_msg(strstr(err, cases[i][1]), "'%s': '%s' lacks '%s'", cases[i][0], err,
                      cases[i][1]);
    }
    char longspec[400] = "serial:/";
    memset(longspec + 8, 'x', 300);
    serial_spec_t sp;
    char err[512] = "";
    ck_assert_int_eq(serial_spec_parse(longspec, &sp, err, sizeof err), -EINVAL);
    ck_assert_ptr_nonnull(strstr(err, "device path longer than"));
}
END_TEST

/* ------------------------------------------------------------ open and raw mode */

/* The speed constants, typed again here on purpose: a second copy that
 * checks the module's table. */
static const struct {
    long rate;
    speed_t c;
} want_speed[] = {{9600, B9600},     {115200, B115200},   {230400, B230400},
                  {460800, B460800}, {921600, B921600},   {1000000, B1000000},
                  {2000000, B2000000}, {3000000, B3000000}, {4000000, B4000000}};

START_TEST(open_makes_the_line_raw_8n1_without_flow_control)
{
    for (size_t i = 0; i < sizeof want_speed / sizeof want_speed[0]; i++) {
        open_pty();
        char q[32];
        snprintf(q, sizeof q, "?baud=%ld", want_speed[i].rate);
        slave = open_spec(q);
        struct termios t;
        ck_assert_int_eq(tcgetattr(slave, &t), 0);
        ck_assert_msg(cfgetospeed(&t) == want_speed[i].c && cfgetispeed(&t) == want_speed[i].c,
                      "baud %ld not applied", want_speed[i].rate);
        ck_assert_uint_eq(t.c_lflag & (ICANON | ECHO | ISIG | IEXTEN), 0);
        ck_assert_uint_eq(t.c_iflag & (IXON | IXOFF | ICRNL | INLCR | ISTRIP), 0);
        ck_assert_uint_eq(t.c_oflag & OPOST, 0);
        ck_assert_uint_eq(t.c_cflag & (CRTSCTS | PARENB | CSTOPB), 0);
        ck_assert_uint_eq(t.c_cflag & CSIZE, CS8);
        ck_assert_uint_eq(t.c_cflag & (CLOCAL | CREAD), CLOCAL | CREAD);
        ck_assert_int_eq(t.c_cc[VMIN], 1);
        ck_assert_int_eq(t.c_cc[VTIME], 0);
        ck_assert_int_ne(fcntl(slave, F_GETFL) & O_NONBLOCK, 0);
        ck_assert_int_ne(fcntl(slave, F_GETFD) & FD_CLOEXEC, 0);
        teardown();
    }
}
END_TEST

/* Binary frames cross unchanged both ways: XON/XOFF (0x11/0x13), ^C, CR,
 * LF, NUL and 0xFF are data, and nothing is echoed back to the sender. */
START_TEST(every_byte_value_crosses_unchanged_both_ways)
{
    open_pty();
    slave = open_spec("?baud=921600");
    unsigned char out[256], in[300];
    for (int i = 0; i < 256; i++)
        out[i] = (unsigned char)i;
    ck_assert_int_eq(write(master, out, sizeof out), (ssize_t)sizeof out);
    ck_assert_uint_eq(read_all(slave, in, sizeof in), 256);
    ck_assert_mem_eq(in, out, 256);
    ck_assert_uint_eq(read_all(master, in, sizeof in), 0); /* no echo */

    size_t done = 0;
    ck_assert_int_eq(serial_io(slave, SERIAL_WRITE, out, sizeof out, &done), 0);
    ck_assert_uint_eq(done, 256);
    ck_assert_uint_eq(read_all(master, in, sizeof in), 256); /* no LF -> CR LF */
    ck_assert_mem_eq(in, out, 256);
}
END_TEST

/* What a controller sent before we opened is stale: dropped on open. */
START_TEST(bytes_queued_before_open_are_dropped)
{
    open_pty();
    ck_assert_int_eq(write(master, "stale frame\n", 12), 12);
    slave = open_spec("");
    unsigned char b[16];
    size_t n = 99;
    ck_assert_int_eq(serial_io(slave, SERIAL_READ, b, sizeof b, &n), -EAGAIN);
    ck_assert_uint_eq(n, 0);
    ck_assert_int_eq(write(master, "new", 3), 3);
    ck_assert_uint_eq(read_all(slave, b, 3), 3);
    ck_assert_mem_eq(b, "new", 3);
}
END_TEST

START_TEST(open_refuses_what_is_not_a_tty)
{
    serial_spec_t sp;
    char err[256];
    const char *what = "";
    ck_assert_int_eq(serial_spec_parse("serial:/dev/null", &sp, err, sizeof err), 0);
    ck_assert_int_eq(serial_open(&sp, &what), -ENOTTY);
    ck_assert_str_eq(what, "not a tty");
    char file[] = "/tmp/tars-test-serial-XXXXXX";
    int fd = mkstemp(file);
    ck_assert_int_ge(fd, 0);
    close(fd);
    char spec[64];
    snprintf(spec, sizeof spec, "serial:%s", file);
    ck_assert_int_eq(serial_spec_parse(spec, &sp, err, sizeof err), 0);
    ck_assert_int_eq(serial_open(&sp, &what), -ENOTTY);
    unlink(file);
    ck_assert_int_eq(serial_open(&sp, &what), -ENOENT);
    ck_assert_str_eq(what, "open");
}
END_TEST

START_TEST(set_raw_refuses_a_rate_outside_the_table)
{
    open_pty();
    slave = open_spec("");
    const char *what = "";
    ck_assert_int_eq(serial_set_raw(slave, 12345, &what), -EINVAL);
    ck_assert_int_eq(serial_set_raw(slave, 4000000, &what), 0);
}
END_TEST

/* ------------------------------------------------------------ the choke point */

START_TEST(empty_line_is_eagain_wait_times_out)
{
    open_pty();
    slave = open_spec("");
    unsigned char b[8];
    size_t n;
    ck_assert_int_eq(serial_io(slave, SERIAL_READ, b, sizeof b, &n), -EAGAIN);
    ck_assert_int_eq(serial_wait_readable(slave, 20), -ETIMEDOUT);
    ck_assert_int_eq(write(master, "x", 1), 1);
    ck_assert_int_eq(serial_wait_readable(slave, 2000), 0);
    ck_assert_int_eq(serial_io(slave, SERIAL_READ, b, sizeof b, &n), 0);
    ck_assert_uint_eq(n, 1);
}
END_TEST

/* The cable end goes away (a USB-serial adapter pulled out; here the pty
 * master closes): the tty hangs up, and every read says -EIO from then on,
 * even once a new device appears: only a reopen gets a live line again. */
START_TEST(hangup_reads_as_eio)
{
    open_pty();
    slave = open_spec("");
    close(master);
    master = -1;
    ck_assert_int_eq(serial_wait_readable(slave, 2000), 0); /* POLLHUP wakes the poller */
    unsigned char b[8];
    size_t n = 99;
    ck_assert_int_eq(serial_io(slave, SERIAL_READ, b, sizeof b, &n), -EIO);
    ck_assert_uint_eq(n, 0);
    ck_assert_int_eq(serial_io(slave, SERIAL_READ, b, sizeof b, &n), -EIO);
    ck_assert_int_lt(serial_io(slave, SERIAL_WRITE, b, 1, &n), 0);
    ck_assert_int_eq(serial_wait_readable(-1, 10), -ETIMEDOUT); /* poll skips fd -1 */
}
END_TEST

int main(void)
{
    Suite *s = suite_create("serial");
    TCase *c = tcase_create("spec");
    tcase_add_test(c, spec_defaults_to_115200);
    tcase_add_test(c, table_reaches_4_mbaud_and_every_rate_parses);
    tcase_add_test(c, spec_errors_name_the_field);
    suite_add_tcase(s, c);
    c = tcase_create("pty");
    tcase_add_checked_fixture(c, NULL, teardown);
    tcase_add_test(c, open_makes_the_line_raw_8n1_without_flow_control);
    tcase_add_test(c, every_byte_value_crosses_unchanged_both_ways);
    tcase_add_test(c, bytes_queued_before_open_are_dropped);
    tcase_add_test(c, open_refuses_what_is_not_a_tty);
    tcase_add_test(c, set_raw_refuses_a_rate_outside_the_table);
    tcase_add_test(c, empty_line_is_eagain_wait_times_out);
    tcase_add_test(c, hangup_reads_as_eio);
    suite_add_tcase(s, c);
    return tars_check_run(s);
}
