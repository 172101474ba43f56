/* Pseudo-terminal plumbing; see pty.h. */
#include "pty.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

int pty_make_raw(int master)
{
    struct termios t;
    if (tcgetattr(master, &t) < 0)
        return -errno;
    /* What a real controller port looks like: 115200 8N1, no flow control,
     * no line discipline (no echo, no CR/LF mangling, no ^C). The baud rate
     * is notional on a pty but hosts read it back and should see a sane one. */
    cfmakeraw(&t);
    t.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
    t.c_cflag |= CS8 | CLOCAL | CREAD;
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    if (cfsetispeed(&t, B115200) < 0 || cfsetospeed(&t, B115200) < 0)
        return -errno;
    if (tcsetattr(master, TCSANOW, &t) < 0)
        return -errno;
    return 0;
}

int pty_open(char *slave, size_t cap, const char **what)
{
    int rc, fd = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        *what = "posix_openpt";
        return -errno;
    }
    if (grantpt(fd) < 0) {
        *what = "grantpt";
        goto fail_errno;
    }
    if (unlockpt(fd) < 0) {
        *what = "unlockpt";
        goto fail_errno;
    }
    if (ptsname_r(fd, slave, cap) != 0) {
        *what = "ptsname_r";
        goto fail_errno;
    }
    rc = pty_make_raw(fd);
    if (rc < 0) {
        *what = "tcsetattr";
        close(fd);
        return rc;
    }
    /* A fresh master reports no hangup before its slave was ever opened,
     * and writes to it are queued for the first opener: a host would start
     * with a backlog of stale frames. Opening and closing the slave once
     * puts the master into the hung-up state pty_peer_present() detects. */
    int s = open(slave, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (s < 0) {
        *what = slave;
        goto fail_errno;
    }
    close(s);
    return fd;
fail_errno:
    rc = -errno;
    close(fd);
    return rc;
}

bool pty_peer_present(int master)
{
    struct pollfd p = {.fd = master, .events = POLLIN};
    if (poll(&p, 1, 0) < 0)
        return false;
    return !(p.revents & (POLLHUP | POLLERR));
}
