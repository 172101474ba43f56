/* The emulator's control socket; see bench_socket.h. */
#include "bench_socket.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

void ctl_init(ctl_t *c)
{
    c->listen_fd = -1;
    c->path[0] = '\0';
    for (int i = 0; i < CTL_MAX_CLIENTS; i++) {
        c->cl[i].fd = -1;
        c->cl[i].len = 0;
    }
}

int ctl_open(ctl_t *c, const char *path, const char **what)
{
    struct sockaddr_un sa = {.sun_family = AF_UNIX};
    struct stat st;
    int rc;
    ctl_init(c);
    if (strlen(path) >= sizeof(sa.sun_path)) {
        *what = "path too long for a unix socket";
        return -ENAMETOOLONG;
    }
    if (lstat(path, &st) == 0) {
        if (!S_ISSOCK(st.st_mode)) {
            *what = "exists and is not a socket";
            return -EEXIST;
        }
        unlink(path);
    }
    strcpy(sa.sun_path, path);
    c->listen_fd = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (c->listen_fd < 0) {
        *what = "socket";
        return -errno;
    }
    if (bind(c->listen_fd, (struct sockaddr *)&sa, sizeof(sa)) < 0) {
        *what = "bind";
        goto fail;
    }
    snprintf(c->path, sizeof(c->path), "%s", path);
    if (listen(c->listen_fd, CTL_MAX_CLIENTS) < 0) {
        *what = "listen";
        goto fail;
    }
    return 0;
fail:
    rc = -errno;
    ctl_close(c);
    return rc;
}

void ctl_close(ctl_t *c)
{
    for (int i = 0; i < CTL_MAX_CLIENTS; i++)
        if (c->cl[i].fd >= 0) {
            close(c->cl[i].fd);
            c->cl[i].fd = -1;
        }
    if (c->listen_fd >= 0)
        close(c->listen_fd);
    c->listen_fd = -1;
    if (c->path[0])
        unlink(c->path);
    c->path[0] = '\0';
}

int ctl_pollfds(const ctl_t *c, struct pollfd *p, int max)
{
    int n = 0;
    if (c->listen_fd < 0 || max < 1)
        return 0;
    p[n++] = (struct pollfd){.fd = c->listen_fd, .events = POLLIN};
    for (int i = 0; i < CTL_MAX_CLIENTS && n < max; i++)
        if (c->cl[i].fd >= 0)
            p[n++] = (struct pollfd){.fd = c->cl[i].fd, .events = POLLIN};
    return n;
}

static void drop_client(ctl_t *c, int i)
{
    close(c->cl[i].fd);
    c->cl[i].fd = -1;
    c->cl[i].len = 0;
}

static void reply(int fd, const char *text)
{
    char out[CTL_LINE_MAX + 512];
    int n = snprintf(out, sizeof(out), "%s\n", text);
    if (n < 0)
        return;
    if ((size_t)n >= sizeof(out))
        n = (int)sizeof(out) - 1;
    /* Replies are short and the client waits for them: a full socket buffer
     * means a client that does not read, and it loses its answer. */
    ssize_t w;
    do
        w = send(fd, out, (size_t)n, MSG_NOSIGNAL | MSG_DONTWAIT);
    while (w < 0 && errno == EINTR);
}

static void read_client(ctl_t *c, int i, ctl_cmd_fn fn, void *arg)
{
    char tmp[CTL_LINE_MAX];
    ssize_t r;
    do
        r = read(c->cl[i].fd, tmp, sizeof(tmp));
    while (r < 0 && errno == EINTR);
    if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
        return;
    if (r <= 0) {
        drop_client(c, i);
        return;
    }
    for (ssize_t k = 0; k < r; k++) {
        char ch = tmp[k];
        if (ch == '\n') {
            char answer[512];
            c->cl[i].buf[c->cl[i].len] = '\0';
            if (c->cl[i].len && c->cl[i].buf[c->cl[i].len - 1] == '\r')
                c->cl[i].buf[c->cl[i].len - 1] = '\0';
            answer[0] = '\0';
            fn(arg, c->cl[i].buf, answer, sizeof(answer));
            reply(c->cl[i].fd, answer);
            c->cl[i].len = 0;
        } else if (c->cl[i].len < CTL_LINE_MAX - 1) {
            c->cl[i].buf[c->cl[i].len++] = ch;
        } else {
            reply(c->cl[i].fd, "error: line too long");
            drop_client(c, i);
            return;
        }
    }
}

void ctl_service(ctl_t *c, const struct pollfd *p, int n, ctl_cmd_fn fn, void *arg)
{
    for (int k = 0; k < n; k++) {
        if (!(p[k].revents & (POLLIN | POLLHUP | POLLERR)))
            continue;
        if (p[k].fd == c->listen_fd) {
            int fd = accept4(c->listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);
            if (fd < 0)
                continue;
            int slot = -1;
            for (int i = 0; i < CTL_MAX_CLIENTS && slot < 0; i++)
                if (c->cl[i].fd < 0)
                    slot = i;
            if (slot < 0) {
                reply(fd, "error: too many control clients");
                close(fd);
                continue;
            }
            c->cl[slot].fd = fd;
            c->cl[slot].len = 0;
            continue;
        }
        for (int i = 0; i < CTL_MAX_CLIENTS; i++)
            if (c->cl[i].fd == p[k].fd) {
                read_client(c, i, fn, arg);
                break;
            }
    }
}
