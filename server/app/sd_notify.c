/* sd_notify(3) without libsystemd: one datagram to $NOTIFY_SOCKET. */
#include "sd_notify.h"

#include <errno.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

int sd_notify_send(const char *state)
{
    const char *path = getenv("NOTIFY_SOCKET");
    if (!path || !path[0])
        return 0;
    struct sockaddr_un addr = {.sun_family = AF_UNIX};
    size_t n = strlen(path);
    if (n >= sizeof addr.sun_path)
        return -ENAMETOOLONG;
    memcpy(addr.sun_path, path, n);
    if (addr.sun_path[0] == '@') /* abstract namespace */
        addr.sun_path[0] = '\0';
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return -errno;
    socklen_t len = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + n);
    ssize_t w;
    do {
        w = sendto(fd, state, strlen(state), MSG_NOSIGNAL, (struct sockaddr *)&addr, len);
    } while (w < 0 && errno == EINTR);
    int rc = w < 0 ? -errno : 0;
    close(fd);
    return rc;
}

int64_t sd_watchdog_usec(void)
{
    const char *us = getenv("WATCHDOG_USEC");
    if (!us || !getenv("NOTIFY_SOCKET"))
        return 0;
    const char *pid = getenv("WATCHDOG_PID");
    if (pid && atol(pid) != (long)getpid())
        return 0;
    char *end;
    long long v = strtoll(us, &end, 10);
    return end != us && *end == '\0' && v > 0 ? (int64_t)v : 0;
}
