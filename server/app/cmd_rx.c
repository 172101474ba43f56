/* TARS_COMMAND's own socket: cmd_rx.h. */
#include "cmd_rx.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#define LC02 0x4c433032u
#define LC03 0x4c433033u
#define NAME_MAX_LEN 63 /* LCM_MAX_CHANNEL_NAME_LENGTH */
#define BATCH 64
/* A signed command_t is 137 bytes at most (a 63-byte sender); anything
 * longer on the channel is not one, and only this much of any other
 * datagram is copied (MSG_TRUNC says the rest was there). */
#define DGRAM_MAX 1024
/* Asked for; the kernel caps SO_RCVBUF at net.core.rmem_max (SO_RCVBUFFORCE,
 * for CAP_NET_ADMIN, does not). 16 MB holds ~0.1 s of a 1e5/s flood. */
#define RCVBUF_WANT (16 * 1024 * 1024)

struct cmd_rx {
    int fd;
    char channel[NAME_MAX_LEN + 1];
    uint32_t last_ovfl; /* the kernel's cumulative drop count, last seen */
    int have_ovfl;
    _Atomic uint64_t datagrams, messages, malformed, kernel_drops;
    int rcvbuf;
    uint8_t buf[BATCH][DGRAM_MAX];
    char ctl[BATCH][CMSG_SPACE(sizeof(uint32_t))];
    struct mmsghdr msgs[BATCH];
    struct iovec iov[BATCH];
};

/* "udpm://A.B.C.D:PORT?opts" (LCM's syntax; no URL = its default). */
static int parse_udpm(const char *url, struct in_addr *group, int *port)
{
    if (!url || !url[0])
        url = getenv("LCM_DEFAULT_URL");
    if (!url || !url[0])
        url = "udpm://239.255.76.67:7667";
    if (strncmp(url, "udpm://", 7) != 0)
        return 0;
    const char *p = url + 7;
    char host[64];
    size_t n = strcspn(p, ":?");
    if (n == 0 || n >= sizeof host)
        return -1;
    memcpy(host, p, n);
    host[n] = '\0';
    if (inet_pton(AF_INET, host, group) != 1)
        return -1;
    *port = 7667;
    if (p[n] == ':') {
        char *end;
        long v = strtol(p + n + 1, &end, 10);
        if (v <= 0 || v > 65535 || (*end && *end != '?'))
            return -1;
        *port = (int)v;
    }
    return 1;
}

cmd_rx_t *cmd_rx_open(const char *url, const char *channel, char *err, size_t errlen)
{
    err[0] = '\0';
    struct in_addr group;
    int port;
    int kind = parse_udpm(url, &group, &port);
    if (kind == 0)
        return NULL;
    if (kind < 0) {
        snprintf(err, errlen, "LCM URL '%s': no multicast group and port in it", url);
        return NULL;
    }
    if (strlen(channel) > NAME_MAX_LEN) {
        snprintf(err, errlen, "channel name '%s' too long", channel);
        return NULL;
    }
    cmd_rx_t *r = calloc(1, sizeof *r);
    if (!r) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    snprintf(r->channel, sizeof r->channel, "%s", channel);
    const char *step = "socket";
    r->fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (r->fd < 0)
        goto fail;
    /* As LCM's own receivers do: every process on the host shares the port. */
    int one = 1, zero = 0;
    step = "SO_REUSEADDR";
    if (setsockopt(r->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0)
        goto fail;
    cmd_rx_set_rcvbuf(r, 0);
    step = "SO_RXQ_OVFL";
    if (setsockopt(r->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0)
        goto fail;
    /* Only this group's datagrams (LCM's sockets take every joined group's). */
    (void)setsockopt(r->fd, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero);
    struct sockaddr_in sa = {
        .sin_family = AF_INET, .sin_port = htons((uint16_t)port), .sin_addr = group};
    step = "bind";
    if (bind(r->fd, (struct sockaddr *)&sa, sizeof sa) < 0)
        goto fail;
    struct ip_mreq mr = {.imr_multiaddr = group, .imr_interface.s_addr = htonl(INADDR_ANY)};
    step = "IP_ADD_MEMBERSHIP";
    if (setsockopt(r->fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mr, sizeof mr) < 0)
        goto fail;
    for (int i = 0; i < BATCH; i++) {
        r->iov[i] = (struct iovec){.iov_base = r->buf[i], .iov_len = DGRAM_MAX};
        r->msgs[i].msg_hdr.msg_iov = &r->iov[i];
        r->msgs[i].msg_hdr.msg_iovlen = 1;
    }
    return r;
fail:
    snprintf(err, errlen, "%s socket on %s:%d: %s: %s", channel, inet_ntoa(group), port, step,
             strerror(errno));
    cmd_rx_close(r);
    return NULL;
}

int cmd_rx_set_rcvbuf(cmd_rx_t *r, int bytes)
{
    /* Forced past rmem_max when allowed, else what rmem_max gives. */
    int want = bytes > 0 ? bytes : RCVBUF_WANT;
    if (setsockopt(r->fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) < 0)
        (void)setsockopt(r->fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
    socklen_t sl = sizeof r->rcvbuf;
    if (getsockopt(r->fd, SOL_SOCKET, SO_RCVBUF, &r->rcvbuf, &sl) < 0)
        r->rcvbuf = -1;
    return r->rcvbuf;
}

void cmd_rx_close(cmd_rx_t *r)
{
    if (!r)
        return;
    if (r->fd >= 0)
        close(r->fd);
    free(r);
}

int cmd_rx_fd(const cmd_rx_t *r)
{
    return r ? r->fd : -1;
}

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* Whether the NUL-terminated name at p (at most n bytes there) is channel. */
static int name_is(const uint8_t *p, size_t n, const char *channel, size_t *name_len)
{
    const uint8_t *nul = memchr(p, 0, n < NAME_MAX_LEN + 1 ? n : NAME_MAX_LEN + 1);
    if (!nul)
        return -1;
    *name_len = (size_t)(nul - p);
    return strcmp((const char *)p, channel) == 0;
}

int cmd_rx_parse(const uint8_t *d, size_t n, const char *channel, const uint8_t **payload,
                 size_t *len)
{
    if (n < 8)
        return 0;
    uint32_t magic = be32(d);
    size_t name_len;
    if (magic == LC02) {
        int is = name_is(d + 8, n - 8, channel, &name_len);
        if (is <= 0)
            return 0; /* another channel, or a name LCM itself would refuse */
        *payload = d + 8 + name_len + 1;
        *len = n - 8 - name_len - 1;
        return 1;
    }
    /* A command is never fragmented: fragment 0 of a message "on the
     * channel" is garbage, counted. Later fragments carry no name. */
    if (magic == LC03 && n >= 20 && d[16] == 0 && d[17] == 0)
        return name_is(d + 20, n - 20, channel, &name_len) == 1 ? -1 : 0;
    return 0;
}

int cmd_rx_drain(cmd_rx_t *r, int max, cmd_rx_fn fn, void *user)
{
    int total = 0;
    while (total < max) {
        int want = max - total < BATCH ? max - total : BATCH;
        for (int i = 0; i < want; i++) {
            struct msghdr *h = &r->msgs[i].msg_hdr;
            h->msg_name = NULL;
            h->msg_namelen = 0;
            h->msg_control = r->ctl[i];
            h->msg_controllen = sizeof r->ctl[i];
            h->msg_flags = 0;
        }
        int got = recvmmsg(r->fd, r->msgs, (unsigned)want, MSG_DONTWAIT, NULL);
        if (got < 0) {
            if (errno == EINTR)
                continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK)
                break;
            return total ? total : -errno;
        }
        uint64_t msgs = 0, bad = 0;
        for (int i = 0; i < got; i++) {
            struct msghdr *h = &r->msgs[i].msg_hdr;
            for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c; c = CMSG_NXTHDR(h, c)) {
                if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
                    uint32_t v;
                    memcpy(&v, CMSG_DATA(c), sizeof v);
                    /* The kernel's counter is cumulative (and wraps at 2^32). */
                    if (r->have_ovfl && v != r->last_ovfl)
                        atomic_fetch_add(&r->kernel_drops, (uint32_t)(v - r->last_ovfl));
                    else if (!r->have_ovfl)
                        atomic_fetch_add(&r->kernel_drops, v);
                    r->last_ovfl = v;
                    r->have_ovfl = 1;
                }
            }
            size_t n = r->msgs[i].msg_len;
            const uint8_t *payload;
            size_t len;
            int kind = cmd_rx_parse(r->buf[i], n, r->channel, &payload, &len);
            if (kind == 1 && (h->msg_flags & MSG_TRUNC))
                kind = -1; /* longer than any command */
            if (kind < 0) {
                bad++;
            } else if (kind == 1) {
                msgs++;
                fn(payload, len, user);
            }
        }
        atomic_fetch_add(&r->datagrams, (uint64_t)got);
        atomic_fetch_add(&r->messages, msgs);
        atomic_fetch_add(&r->malformed, bad);
        total += got;
        if (got < want)
            break;
    }
    return total;
}

void cmd_rx_stats(const cmd_rx_t *r, cmd_rx_stats_t *out)
{
    memset(out, 0, sizeof *out);
    if (!r)
        return;
    out->datagrams = atomic_load(&r->datagrams);
    out->messages = atomic_load(&r->messages);
    out->malformed = atomic_load(&r->malformed);
    out->kernel_drops = atomic_load(&r->kernel_drops);
    out->rcvbuf_bytes = r->rcvbuf;
}
