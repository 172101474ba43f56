/* The emulator's control socket (--control PATH): a Unix stream socket that
 * takes one command per line and answers one line per command, so a test
 * knows a fault is in force before it goes on ("estop on" -> "ok").
 * This is the test bench's hand on the cabinet, not part of the wire
 * protocol: a real controller has a mushroom button and a cable to pull. */
#ifndef PUMA_BENCH_SOCKET_H
#define PUMA_BENCH_SOCKET_H

#include <poll.h>
#include <stddef.h>

#define CTL_MAX_CLIENTS 4
#define CTL_LINE_MAX 256

/* Executes one command line; writes a one-line answer without newline
 * ("ok ...", or "error: ..."). */
typedef void (*ctl_cmd_fn)(void *arg, const char *line, char *reply, size_t cap);

typedef struct {
    int listen_fd;
    char path[108]; /* sun_path */
    struct {
        int fd; /* -1: free slot */
        char buf[CTL_LINE_MAX];
        size_t len;
    } cl[CTL_MAX_CLIENTS];
} ctl_t;

/* Marks everything closed, so ctl_close and ctl_pollfds are safe on a
 * control socket that was never opened. */
void ctl_init(ctl_t *c);
/* Binds and listens on path (a stale socket from a crashed run is replaced,
 * never another kind of file). 0 or -errno; *what names the failing call. */
int ctl_open(ctl_t *c, const char *path, const char **what);
/* Closes everything and removes the socket file. Safe on a closed ctl. */
void ctl_close(ctl_t *c);

/* Fills up to max pollfds (listener + clients); returns how many. */
int ctl_pollfds(const ctl_t *c, struct pollfd *p, int max);
/* Services the pollfds filled by ctl_pollfds after poll(): accepts, reads
 * whole lines, runs fn on each and writes the reply. */
void ctl_service(ctl_t *c, const struct pollfd *p, int n, ctl_cmd_fn fn, void *arg);

#endif
