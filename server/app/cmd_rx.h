/* The command channel's own receive socket: TARS_COMMAND read straight off
 * UDP, not through LCM (issue 14, floods; docs/safety.md "Floods").
 *
 * Why: through LCM, a command waits in the subscription's queue (30
 * messages) behind whatever garbage arrived first, and LCM drops the newest
 * when the queue is full, so under a flood the operator's HEARTBEAT and
 * STOP are dropped in proportion to the garbage, unseen. Here the control
 * thread reads the socket itself, in batches (recvmmsg), keeps only the
 * bytes of LC02 datagrams on the one channel, and rejects the rest for the
 * cost of a header compare. The socket has its own big receive buffer, and
 * SO_RXQ_OVFL gives the exact number of datagrams the kernel dropped on it:
 * nothing is lost that is not counted, so the server can know that a
 * command may have been lost (and stop the arm).
 *
 * The socket is an ordinary LCM receiver on the URL's group and port (an
 * LCM sender needs nothing new). Only udpm:// URLs have one; for memq:// and
 * the like the caller keeps subscribing through LCM.
 *
 *   char err[256];
 *   cmd_rx_t *r = cmd_rx_open(url, "TARS_COMMAND", err, sizeof err);
 *   poll cmd_rx_fd(r) ... cmd_rx_drain(r, 4096, on_bytes, user);
 *   cmd_rx_close(r);
 *
 * One thread uses a cmd_rx_t (cmd_rx_stats may be called from any). */
#ifndef TARS_SERVER_CMD_RX_H
#define TARS_SERVER_CMD_RX_H

#include <stddef.h>
#include <stdint.h>

typedef struct cmd_rx cmd_rx_t;

typedef struct {
    uint64_t datagrams;    /* read from the socket, any channel */
    uint64_t messages;     /* ... of them LC02 on the channel: handed to the callback */
    uint64_t malformed;    /* on the channel but not a whole LC02 datagram (fragments,
                            * longer than any command, no NUL after the name) */
    uint64_t kernel_drops; /* dropped by the kernel, buffer full (SO_RXQ_OVFL) */
    int rcvbuf_bytes;      /* the receive buffer the kernel granted */
} cmd_rx_stats_t;

/* The bytes of one message on the channel (LCM payload, after the name). */
typedef void (*cmd_rx_fn)(const uint8_t *payload, size_t len, void *user);

/* Opens and joins the URL's group. NULL with err "" when the URL is not
 * udpm:// (no socket to read: use LCM), NULL with err set on failure. */
cmd_rx_t *cmd_rx_open(const char *url, const char *channel, char *err, size_t errlen);
void cmd_rx_close(cmd_rx_t *r); /* NULL ok */

/* Asks for a receive buffer of `bytes` (0: the default, 16 MiB), forced
 * past net.core.rmem_max when the process may (CAP_NET_ADMIN). Returns
 * what the kernel granted (it doubles the request for its overhead). */
int cmd_rx_set_rcvbuf(cmd_rx_t *r, int bytes);

int cmd_rx_fd(const cmd_rx_t *r);

/* Reads without blocking until the socket is empty or `max` datagrams were
 * read; fn gets each message on the channel, in arrival order. Returns the
 * datagrams read (0: none waiting) or -errno. */
int cmd_rx_drain(cmd_rx_t *r, int max, cmd_rx_fn fn, void *user);

void cmd_rx_stats(const cmd_rx_t *r, cmd_rx_stats_t *out);

/* Unit tests: the same parse the socket path uses, on one datagram of n
 * bytes. 1 = a message on the channel (payload/len set), 0 = another
 * channel or not LCM (ignored), -1 = on the channel but malformed. */
int cmd_rx_parse(const uint8_t *d, size_t n, const char *channel, const uint8_t **payload,
                 size_t *len);

#endif
