/* tars-server under systemd (server/dist/tars-server.service, Type=notify,
 * WatchdogSec): the NOTIFY_SOCKET protocol spoken by hand. A real
 * tars-server on the emulated controller must say READY=1 once its devices
 * are open, WATCHDOG=1 repeatedly at half of WATCHDOG_USEC, and STOPPING=1
 * on SIGTERM; without NOTIFY_SOCKET it says nothing and runs the same. */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "proc_util.h"

#include <check.h>
#include "check_main.h"

#if !defined(TARS_BIN_DIR) || !defined(TARS_PUMA_EMU)
#error "TARS_BIN_DIR and TARS_PUMA_EMU must be defined by the build"
#endif

/* Next datagram within ms, NUL-terminated into buf; 0 or -ETIMEDOUT. */
static int next_msg(int fd, char *buf, size_t len, int ms)
{
    struct pollfd p = {.fd = fd, .events = POLLIN};
    if (poll(&p, 1, ms) <= 0)
        return -ETIMEDOUT;
    ssize_t n = recv(fd, buf, len - 1, 0);
    if (n < 0)
        return -errno;
    buf[n] = '\0';
    return 0;
}

START_TEST(ready_watchdog_stopping)
{
    char sock[] = "/tmp/tars-notify-XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(sock));
    char path[128];
    snprintf(path, sizeof path, "%s/notify", sock);
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    struct sockaddr_un a = {.sun_family = AF_UNIX};
    snprintf(a.sun_path, sizeof a.sun_path, "%.100s", path);
    ck_assert_int_eq(bind(fd, (struct sockaddr *)&a, sizeof a), 0);

    test_proc_t emu, srv;
    char *emu_argv[] = {TARS_PUMA_EMU, NULL};
    ck_assert_int_eq(test_proc_start(&emu, emu_argv, NULL, TEST_PROC_STDOUT), 0);
    char line[256], robot[300];
    ck_assert_int_eq(test_proc_wait_line(&emu, "pty ", 10000, line, sizeof line), 0);
    snprintf(robot, sizeof robot, "serial:%s", line + 4);
    char env_sock[160];
    snprintf(env_sock, sizeof env_sock, "NOTIFY_SOCKET=%s", path);
    char *envp[] = {env_sock, "WATCHDOG_USEC=400000", NULL};
    char *argv[] = {TARS_BIN_DIR "/tars-server", "--robot", robot, "--lcm",
                    "udpm://239.255.76.67:7764?ttl=0", NULL};
    ck_assert_int_eq(test_proc_start(&srv, argv, envp, 0), 0);
    char msg[256];
    ck_assert_int_eq(next_msg(fd, msg, sizeof msg, 15000), 0);
    ck_assert_str_eq(msg, "READY=1");
    int beats = 0;
    while (beats < 3 && next_msg(fd, msg, sizeof msg, 5000) == 0)
        beats += !strcmp(msg, "WATCHDOG=1");
    ck_assert_int_eq(beats, 3);
    kill(srv.pid, SIGTERM);
    int stopping = 0;
    while (!stopping && next_msg(fd, msg, sizeof msg, 5000) == 0)
        stopping = !strcmp(msg, "STOPPING=1");
    ck_assert_int_eq(test_proc_wait(&srv, 5000), 0);
    test_proc_stop(&emu, 3000);
    close(fd);
    unlink(path);
    rmdir(sock);
    ck_assert_msg(stopping, "no STOPPING=1 on SIGTERM");
}
END_TEST

int main(void)
{
    Suite *s = suite_create("service");
    TCase *tc = tcase_create("sd_notify");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, ready_watchdog_stopping);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
