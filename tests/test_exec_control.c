/* server/app/exec_control.c: a STOP the tty refuses (-EAGAIN, its output
 * buffer full because the controller stopped reading) is kept and retried
 * first on every later call, and reaches the wire once there is room.
 *
 * The robot link runs on a real pty; the test holds the master end, fills
 * the slave's output until the kernel says EAGAIN, asks the control for a
 * STOP (the link's transition into OK always sends one), then reads the
 * master empty and looks for the STOP frame among what arrives next. */
#include <check.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "check_main.h"
#include "exec_control.h"
#include "robot/robot_link.h"
#include "tars_time.h"
#include "wire.h"

static int stop_frames_in(int master)
{
    static uint8_t dbuf[4096];
    wire_decoder_t d;
    wire_decoder_init(&d, dbuf, sizeof dbuf);
    uint8_t buf[4096];
    int stops = 0;
    for (;;) {
        ssize_t n = read(master, buf, sizeof buf);
        if (n <= 0)
            break;
        size_t off = 0, used;
        while (off < (size_t)n) {
            wire_msg_t m;
            if (wire_decoder_feed(&d, buf + off, (size_t)n - off, &used, &m) == 1 &&
                m.type == WIRE_MSG_STOP)
                stops++;
            off += used;
        }
    }
    return stops;
}

static int pending_says(const control_pending_t *p, const char *what)
{
    for (int i = 0; i < p->n_notes; i++)
        if (strstr(p->notes[i], what))
            return 1;
    return 0;
}

START_TEST(a_refused_stop_is_retried_until_it_is_on_the_wire)
{
    int master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    ck_assert_int_ge(master, 0);
    ck_assert_int_eq(grantpt(master), 0);
    ck_assert_int_eq(unlockpt(master), 0);
    char spec[128], err[256];
    snprintf(spec, sizeof spec, "serial:%s", ptsname(master));
    robot_link_t *link = robot_link_create(spec, err, sizeof err);
    ck_assert_msg(link, "%s", err);
    lcm_t *pub = lcm_create("memq://");
    ck_assert_ptr_nonnull(pub);
    exec_config_t cfg;
    exec_config_default(&cfg);
    control_t *c = control_create(pub, "memq://", link, &cfg, err, sizeof err);
    ck_assert_msg(c, "%s", err);
    stop_frames_in(master); /* the link's HELLO */

    /* The controller stops reading: fill the tty until the kernel refuses. */
    int fd = robot_link_fd(link);
    int fl = fcntl(fd, F_GETFL);
    ck_assert_int_eq(fcntl(fd, F_SETFL, fl | O_NONBLOCK), 0);
    /* Until not even one byte fits, twice in a row after a pause: the
     * kernel moves data from the tty's flip buffers into the line buffer
     * in the background, which frees room again for a while. */
    static uint8_t junk[1024];
    memset(junk, 0x55, sizeof junk); /* no 0x00: no frame delimiter */
    size_t filled = 0;
    for (int full = 0, i = 0; full < 2 && i < 1000; i++) {
        int wrote = 0;
        for (size_t chunk = sizeof junk; chunk > 0; chunk /= 2) {
            for (;;) {
                ssize_t w = write(fd, junk, chunk);
                if (w <= 0) {
                    ck_assert_int_eq(errno, EAGAIN);
                    break;
                }
                filled += (size_t)w;
                wrote = 1;
            }
        }
        full = wrote ? 0 : full + 1;
        usleep(50000);
    }
    ck_assert_uint_gt(filled, 0);

    /* The link comes up: the executor asks for STOP, the tty refuses it. */
    control_pending_t pend = {0};
    control_lock(c);
    control_robot_locked(c, NULL, 0, ROBOT_LINK_OK, tars_mono_us(), &pend);
    control_unlock(c);
    ck_assert_msg(pending_says(&pend, "send STOP") && pending_says(&pend, "retrying"),
                  "no refused STOP noted (%d notes: %s)", pend.n_notes,
                  pend.n_notes ? pend.notes[0] : "");
    control_flush(c, &pend);
    /* Still full: every later call tries again, and says so. */
    for (int k = 0; k < 3; k++) {
        control_pending_t p2 = {0};
        control_lock(c);
        control_robot_locked(c, NULL, 0, ROBOT_LINK_OK, tars_mono_us(), &p2);
        control_unlock(c);
        ck_assert_msg(pending_says(&p2, "send STOP"), "call %d did not retry the STOP", k);
        control_flush(c, &p2);
    }
    ck_assert_int_eq(stop_frames_in(master), 0); /* read the junk; no STOP among it */

    /* Room again: the next call puts the STOP on the wire, once. */
    control_pending_t p3 = {0};
    control_lock(c);
    control_robot_locked(c, NULL, 0, ROBOT_LINK_OK, tars_mono_us(), &p3);
    control_unlock(c);
    ck_assert(!pending_says(&p3, "send STOP"));
    control_flush(c, &p3);
    usleep(50000);
    ck_assert_int_eq(stop_frames_in(master), 1);
    /* and no more after it: nothing is outstanding */
    control_pending_t p4 = {0};
    control_lock(c);
    control_robot_locked(c, NULL, 0, ROBOT_LINK_OK, tars_mono_us(), &p4);
    control_unlock(c);
    control_flush(c, &p4);
    usleep(50000);
    ck_assert_int_eq(stop_frames_in(master), 0);

    control_destroy(c);
    lcm_destroy(pub);
    robot_link_destroy(link);
    close(master);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("exec_control");
    TCase *t = tcase_create("stop_retry");
    tcase_set_timeout(t, 30);
    tcase_add_test(t, a_refused_stop_is_retried_until_it_is_on_the_wire);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
