/* Host-setup diagnostics (proto/host): the multicast-route check agrees
 * with what LCM itself can do, in real network namespaces set up as a lab
 * PC is found (no route; a route over lo without MULTICAST; fixed), and its
 * message names the fix; tars-server and tars-status print it. A device
 * node's group is named when an unprivileged user is refused. */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "host_check.h"
#include "proc_util.h"

#include <check.h>
#include "check_main.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif

static const char *url = "udpm://239.255.76.67:7762?ttl=0";

/* A fresh network namespace: only lo, down, no routes (a machine before
 * bring-up). Needs root (CAP_SYS_ADMIN); the suites run as root. */
static void fresh_netns(void)
{
    ck_assert_msg(unshare(CLONE_NEWNET) == 0, "unshare(CLONE_NEWNET): %s (run as root)",
                  strerror(errno));
}

static void sh(const char *cmd)
{
    ck_assert_msg(system(cmd) == 0, "%s failed", cmd);
}

START_TEST(route_present_is_fine)
{
    /* tests/run_all.sh gave this namespace lo multicast + 224.0.0.0/4. */
    char err[512] = "";
    ck_assert_msg(tars_lcm_route_check(url, err, sizeof err) == 0, "%s", err);
    ck_assert_int_eq(tars_lcm_route_check("memq://", err, sizeof err), 0);
    ck_assert_int_eq(tars_lcm_route_check("udpm://10.1.2.3:7667", err, sizeof err), -EINVAL);
    ck_assert_ptr_nonnull(strstr(err, "not a multicast address"));
}
END_TEST

START_TEST(no_route_names_the_fix_and_lcm_agrees)
{
    fresh_netns();
    char err[512] = "";
    ck_assert_int_eq(tars_lcm_route_check(url, err, sizeof err), -ENETUNREACH);
    ck_assert_msg(strstr(err, "no route to the multicast group 239.255.76.67"), "%s", err);
    /* lo is down here too: the fix brings it up first (a route over a down
     * link cannot be added). */
    const char *fix = "sudo ip link set lo up multicast on && sudo ip route add 224.0.0.0/4 dev lo";
    ck_assert_msg(strstr(err, fix), "%s", err);
    /* The check is not crying wolf: LCM itself cannot open this URL. */
    lcm_t *l = lcm_create(url);
    ck_assert_ptr_null(l);
    /* The exact commands the message gives (less sudo: we are root), then
     * the check and LCM agree it works. */
    char cmd[256];
    snprintf(cmd, sizeof cmd, "%s", fix);
    for (char *at; (at = strstr(cmd, "sudo "));)
        memmove(at, at + 5, strlen(at + 5) + 1);
    sh(cmd);
    ck_assert_msg(tars_lcm_route_check(url, err, sizeof err) == 0, "%s", err);
    l = lcm_create(url);
    ck_assert_ptr_nonnull(l);
    lcm_destroy(l);
}
END_TEST

/* lo up with MULTICAST but no route (routes over lo are dropped whenever it
 * goes down): only the route is missing, and only it is named. */
START_TEST(lo_up_without_route_names_only_the_route)
{
    fresh_netns();
    sh("ip link set lo up multicast on");
    char err[512] = "";
    ck_assert_int_eq(tars_lcm_route_check(url, err, sizeof err), -ENETUNREACH);
    ck_assert_msg(strstr(err, "Fix, on one machine: sudo ip route add 224.0.0.0/4 dev lo;"), "%s",
                  err);
}
END_TEST

START_TEST(lo_without_multicast_flag_and_then_fixed)
{
    fresh_netns();
    sh("ip link set lo up && ip route add 224.0.0.0/4 dev lo");
    char err[512] = "";
    ck_assert_int_eq(tars_lcm_route_check(url, err, sizeof err), -ENETDOWN);
    ck_assert_msg(strstr(err, "leaves by lo, which has no MULTICAST flag. Fix: sudo ip link set "
                              "lo multicast on"), "%s", err);
    /* The exact command the message gives, then LCM works. */
    sh("ip link set lo multicast on");
    ck_assert_msg(tars_lcm_route_check(url, err, sizeof err) == 0, "%s", err);
    lcm_t *l = lcm_create(url);
    ck_assert_ptr_nonnull(l);
    lcm_destroy(l);
}
END_TEST

/* Runs a tool in this (fresh) namespace; returns exit status, stderr in out. */
static int run_in_ns(char *const argv[], char *out, size_t outlen)
{
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    size_t n = 0;
    char line[1024];
    while (n + 1 < outlen && test_proc_wait_line(&p, "", 10000, line, sizeof line) == 0)
        n += (size_t)snprintf(out + n, outlen - n, "%s\n", line);
    return test_proc_wait(&p, 10000);
}

START_TEST(tools_print_the_one_message)
{
    fresh_netns();
    char out[4096] = "";
    char *server[] = {TARS_BIN_DIR "/tars-server", "--robot", "serial:/dev/null", "--lcm",
                      (char *)url, NULL};
    int rc = run_in_ns(server, out, sizeof out);
    ck_assert_msg(rc == 1, "tars-server exit %d: %s", rc, out);
    ck_assert_msg(!strncmp(out, "tars-server: LCM URL", 20) &&
                      strstr(out, "no route to the multicast group") &&
                      strstr(out, "ip route add 224.0.0.0/4 dev lo"),
                  "%s", out);
    char *status[] = {TARS_BIN_DIR "/tars-status", "--lcm", (char *)url, "--once", NULL};
    out[0] = '\0';
    rc = run_in_ns(status, out, sizeof out);
    ck_assert_msg(rc == 1, "tars-status exit %d: %s", rc, out);
    ck_assert_msg(!strncmp(out, "tars-status: LCM URL", 20) &&
                      strstr(out, "no route to the multicast group"), "%s", out);
}
END_TEST

START_TEST(permission_denied_names_the_group)
{
    char path[] = "/tmp/tars-host-node-XXXXXX";
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    close(fd);
    struct group *video = getgrnam("video");
    ck_assert_ptr_nonnull(video);
    ck_assert_int_eq(chown(path, 0, video->gr_gid), 0);
    ck_assert_int_eq(chmod(path, 0660), 0);
    pid_t pid = fork();
    if (pid == 0) {
        /* An operator who is not in the group, as on a fresh lab PC. */
        if (setgroups(0, NULL) || setgid(65534) || setuid(65534))
            _exit(3);
        int f = open(path, O_RDWR);
        if (f >= 0 || errno != EACCES)
            _exit(4);
        char msg[256];
        tars_open_error(path, errno, "dialout", msg, sizeof msg);
        _exit(strstr(msg, "Permission denied (join group 'video': sudo usermod -aG video $USER")
                  ? 0 : 5);
    }
    int st;
    waitpid(pid, &st, 0);
    /* A node still root-owned (no udev rule yet): the caller's group. */
    ck_assert_int_eq(chown(path, 0, 0), 0);
    char msg[256];
    tars_open_error(path, EACCES, "dialout", msg, sizeof msg);
    unlink(path);
    ck_assert_msg(WIFEXITED(st) && WEXITSTATUS(st) == 0, "child status %d", st);
    ck_assert_msg(strstr(msg, "join group 'dialout'"), "%s", msg);
    tars_open_error(path, ENOENT, "dialout", msg, sizeof msg);
    ck_assert_str_eq(msg, "No such file or directory");
}
END_TEST

int main(void)
{
    Suite *s = suite_create("host");
    TCase *tc = tcase_create("route");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, route_present_is_fine);
    tcase_add_test(tc, no_route_names_the_fix_and_lcm_agrees);
    tcase_add_test(tc, lo_up_without_route_names_only_the_route);
    tcase_add_test(tc, lo_without_multicast_flag_and_then_fixed);
    tcase_add_test(tc, tools_print_the_one_message);
    tcase_add_test(tc, permission_denied_names_the_group);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
