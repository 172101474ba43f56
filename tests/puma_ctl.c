/* See puma_ctl.h. */
#include "puma_ctl.h"

#include <check.h>
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

int puma_ctl_connect(const char *path)
{
    struct sockaddr_un sa = {.sun_family = AF_UNIX};
    snprintf(sa.sun_path, sizeof(sa.sun_path), "%s", path);
    int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    ck_assert_int_ge(fd, 0);
    ck_assert_msg(connect(fd, (struct sockaddr *)&sa, sizeof(sa)) == 0, "connect %s: %s", path,
                  strerror(errno));
    return fd;
}

void puma_ctl(int fd, const char *cmd, char *reply, size_t cap)
{
    char buf[1024];
    size_t len = 0;
    snprintf(buf, sizeof(buf), "%s\n", cmd);
    ck_assert_int_eq(write(fd, buf, strlen(buf)), (ssize_t)strlen(buf));
    while (len == 0 || buf[len - 1] != '\n') {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        ck_assert_msg(poll(&p, 1, 3000) == 1, "no reply to '%s'", cmd);
        ssize_t r = read(fd, buf + len, sizeof(buf) - 1 - len);
        ck_assert_int_gt(r, 0);
        len += (size_t)r;
    }
    buf[len - 1] = '\0';
    ck_assert_msg(strncmp(buf, "ok", 2) == 0, "'%s' -> '%s'", cmd, buf);
    if (reply)
        snprintf(reply, cap, "%s", buf);
}

long long puma_ctl_stat(int fd, const char *key)
{
    char reply[1024], pat[64];
    puma_ctl(fd, "stats", reply, sizeof(reply));
    snprintf(pat, sizeof(pat), " %s=", key);
    const char *p = strstr(reply, pat);
    ck_assert_msg(p != NULL, "no %s in '%s'", key, reply);
    return atoll(p + strlen(pat));
}

void puma_ctl_pose(int fd, double q[6])
{
    char reply[256];
    puma_ctl(fd, "pose", reply, sizeof(reply));
    ck_assert_msg(sscanf(reply, "ok q=%lf,%lf,%lf,%lf,%lf,%lf", &q[0], &q[1], &q[2], &q[3], &q[4],
                         &q[5]) == 6,
                  "pose: '%s'", reply);
}
