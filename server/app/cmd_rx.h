/* The server's inbound socket: TARS_COMMAND, TARS_TELEOP, TARS_PLAN and
 * TARS_CLOCK_PING read straight off UDP, not through LCM (issue 14,
 * floods; docs/safety.md "Floods").
 *
 * Why: through LCM, a command waits in the subscription's queue (30
 * messages) behind whatever garbage arrived first, and LCM drops the newest
 * when the queue is full, so under a flood the operator's HEARTBEAT and
 * STOP (and a teleoperation session's targets) are dropped in proportion to
 * the garbage, unseen; and LCM's own socket, which every frame and joint
 * state shares, overflows without anyone counting. Here the control thread
 * reads the socket itself, in batches (recvmmsg), keeps only the bytes of
 * LC02 datagrams on its channels (a few, given at open), and rejects the
 * rest for the cost of a header compare. The socket has its own big
 * receive buffer, and SO_RXQ_OVFL gives the exact number of datagrams the
 * kernel dropped on it: nothing is lost that is not counted, and the loss
 * is reported in arrival order, before the next datagram is handed over, so
 * the server knows that a command may have been lost (and stops the arm)
 * before it acts on anything that came after it.
 *
 * Every datagram on the group and port reaches every socket joined to it,
 * so each LCM handle that subscribes costs the server a read (and a thread
 * woken) per garbage datagram. One socket for everything the server takes
 * in makes that one batched copy: a channel whose messages can be long
 * (TARS_PLAN, up to AUTH_PLAN_MAX_POINTS points) is given a limit with
 * cmd_rx_allow_large, and its LC03 fragments are reassembled here, every
 * size bounded (lcm_frag.h).
 *
 * The socket is an ordinary LCM receiver on the URL's group and port (an
 * LCM sender needs nothing new). Only udpm:// URLs have one; for memq:// and
 * the like the caller keeps subscribing through LCM.
 *
 *   static const char *const ch[] = {"TARS_COMMAND", "TARS_TELEOP"};
 *   char err[256];
 *   cmd_rx_t *r = cmd_rx_open(url, ch, 2, err, sizeof err);
 *   poll cmd_rx_fd(r) ... cmd_rx_drain(r, 4096, on_bytes, on_lost, user);
 *   cmd_rx_close(r);
 *
 * One thread uses a cmd_rx_t (cmd_rx_stats may be called from any). */
#ifndef TARS_SERVER_CMD_RX_H
#define TARS_SERVER_CMD_RX_H

#include <stddef.h>
#include <stdint.h>

typedef struct cmd_rx cmd_rx_t;

#define CMD_RX_MAX_CHANNELS 4

typedef struct {
    uint64_t datagrams; /* read from the socket, any channel */
    uint64_t messages;  /* ... of them LC02 on one of the channels: handed over */
    uint64_t messages_on[CMD_RX_MAX_CHANNELS]; /* ... per channel, in the order given */
    uint64_t malformed;    /* on a channel but not a message: an LC02 datagram longer than
                            * any command or target, a fragment on a channel that takes
                            * none, a fragment refused by lcm_frag.h (sizes, numbers) */
    uint64_t incomplete;   /* long messages begun (fragment 0) and never completed */
    uint64_t reassembled;  /* long messages completed from fragments (in messages) */
    uint64_t kernel_drops; /* dropped by the kernel, buffer full (SO_RXQ_OVFL) */
    int rcvbuf_bytes;      /* the receive buffer the kernel granted */
} cmd_rx_stats_t;

/* The bytes of one message on channels[channel] (LCM payload, after the name). */
typedef void (*cmd_rx_fn)(int channel, const uint8_t *payload, size_t len, void *user);
/* The kernel dropped n datagrams (of any channel) before the one about to be
 * handed over: called first, so the caller can fail safe in arrival order. */
typedef void (*cmd_rx_lost_fn)(uint64_t n, void *user);

/* Opens and joins the URL's group, for 1..CMD_RX_MAX_CHANNELS channels
 * (copied). NULL with err "" when the URL is not udpm:// (no socket to
 * read: use LCM), NULL with err set on failure. */
cmd_rx_t *cmd_rx_open(const char *url, const char *const *channels, int n_channels, char *err,
                      size_t errlen);
void cmd_rx_close(cmd_rx_t *r); /* NULL ok */

/* Asks for a receive buffer of `bytes` (0: the default, 16 MiB), forced
 * past net.core.rmem_max when the process may (CAP_NET_ADMIN). Returns
 * what the kernel granted (it doubles the request for its overhead). */
int cmd_rx_set_rcvbuf(cmd_rx_t *r, int bytes);

/* channel (an index into open's list) takes messages of up to max_msg
 * bytes: LC02 datagrams of any length and LC03 fragments, reassembled. The
 * socket then reads whole datagrams (64 KB slots, not 1 KB). Call before
 * the first drain. 0, or -EINVAL / -ENOMEM. */
#define CMD_RX_LARGE_MAX (16u * 1024u * 1024u)
int cmd_rx_allow_large(cmd_rx_t *r, int channel, size_t max_msg);

int cmd_rx_fd(const cmd_rx_t *r);

/* Reads without blocking until the socket is empty or `max` datagrams were
 * read; fn gets each message on the channels, in arrival order, and lost
 * (NULL: not told) each kernel drop where it happened. Returns the
 * datagrams read (0: none waiting) or -errno. */
int cmd_rx_drain(cmd_rx_t *r, int max, cmd_rx_fn fn, cmd_rx_lost_fn lost, void *user);

void cmd_rx_stats(const cmd_rx_t *r, cmd_rx_stats_t *out);

/* Unit tests: the same parse the socket path uses, on one datagram of n
 * bytes. k >= 1 = a message on channels[k - 1] (payload/len set), 0 =
 * another channel or not LCM (ignored), -1 = on a channel but malformed. */
int cmd_rx_parse(const uint8_t *d, size_t n, const char *const *channels, int n_channels,
                 const uint8_t **payload, size_t *len);

#endif
