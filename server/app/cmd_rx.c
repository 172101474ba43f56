/* The server's inbound socket (TARS_COMMAND, TARS_TELEOP, TARS_PLAN,
 * TARS_CLOCK_PING): cmd_rx.h. */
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

#include "lcm_frag.h"

#define LC02 0x4c433032u
#define LC03 0x4c433033u
#define NAME_MAX_LEN 63 /* LCM_MAX_CHANNEL_NAME_LENGTH */
#define BATCH 64
/* A signed command_t is 137 bytes at most, a signed teleop_t 209 (a
 * 63-byte sender), each with a 20-byte LC02 header and name; anything
 * longer on a channel is not one, and only this much of any other datagram
 * is copied (MSG_TRUNC says the rest was there). */
#define DGRAM_MAX 1024
/* With a channel that takes long messages (cmd_rx_allow_large): a whole
 * UDP datagram, so an LC02 plan or an LC03 fragment is read in one piece. */
#define DGRAM_LARGE 65536
#define FRAG_SLOTS 8 /* senders whose long messages are reassembled at once */
/* Asked for; the kernel caps SO_RCVBUF at net.core.rmem_max (SO_RCVBUFFORCE,
 * for CAP_NET_ADMIN, does not). 16 MB holds ~0.1 s of a 1e5/s flood. */
#define RCVBUF_WANT (16 * 1024 * 1024)

struct cmd_rx {
    int fd;
    char channel[CMD_RX_MAX_CHANNELS][NAME_MAX_LEN + 1];
    const char *names[CMD_RX_MAX_CHANNELS]; /* = channel[i], for cmd_rx_parse */
    size_t max_msg[CMD_RX_MAX_CHANNELS];    /* 0: one short datagram (a command) */
    int n_channels;
    lcm_frag_t *frag;   /* LC03 reassembly, once a channel takes long messages */
    uint32_t last_ovfl; /* the kernel's cumulative drop count, last seen */
    int have_ovfl;
    _Atomic uint64_t datagrams, messages, malformed, kernel_drops;
    _Atomic uint64_t messages_on[CMD_RX_MAX_CHANNELS];
    int rcvbuf;
    uint8_t *buf; /* BATCH slots of slot_len bytes */
    size_t slot_len;
    struct sockaddr_in from[BATCH]; /* who sent each: fragments are reassembled per sender */
    /* Ancillary data must be aligned for struct cmsghdr (UBSan under
     * make test-asan-safety: after buf it was not). */
    union {
        char bytes[CMSG_SPACE(sizeof(uint32_t))];
        struct cmsghdr align;
    } ctl[BATCH];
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

static int set_slots(cmd_rx_t *r, size_t len)
{
    uint8_t *buf = malloc((size_t)BATCH * len);
    if (!buf)
        return -ENOMEM;
    free(r->buf);
    r->buf = buf;
    r->slot_len = len;
    for (int i = 0; i < BATCH; i++) {
        r->iov[i] = (struct iovec){.iov_base = r->buf + (size_t)i * len, .iov_len = len};
        r->msgs[i].msg_hdr.msg_iov = &r->iov[i];
        r->msgs[i].msg_hdr.msg_iovlen = 1;
    }
    return 0;
}

cmd_rx_t *cmd_rx_open(const char *url, const char *const *channels, int n_channels, char *err,
                      size_t errlen)
{
    err[0] = '\0';
    if (n_channels < 1 || n_channels > CMD_RX_MAX_CHANNELS) {
        snprintf(err, errlen, "%d channels for one socket (1..%d)", n_channels,
                 CMD_RX_MAX_CHANNELS);
        return NULL;
    }
    struct in_addr group;
    int port;
    int kind = parse_udpm(url, &group, &port);
    if (kind == 0)
        return NULL;
    if (kind < 0) {
        snprintf(err, errlen, "LCM URL '%s': no multicast group and port in it", url);
        return NULL;
    }
    char label[CMD_RX_MAX_CHANNELS * (NAME_MAX_LEN + 2)] = "";
    for (int i = 0; i < n_channels; i++) {
        if (strlen(channels[i]) > NAME_MAX_LEN) {
            snprintf(err, errlen, "channel name '%s' too long", channels[i]);
            return NULL;
        }
        size_t at = strlen(label);
        snprintf(label + at, sizeof label - at, "%s%s", i ? "+" : "", channels[i]);
    }
    cmd_rx_t *r = calloc(1, sizeof *r);
    if (!r) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    for (int i = 0; i < n_channels; i++) {
        snprintf(r->channel[i], sizeof r->channel[i], "%s", channels[i]);
        r->names[i] = r->channel[i];
    }
    r->n_channels = n_channels;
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
    step = "buffers";
    errno = ENOMEM;
    if (set_slots(r, DGRAM_MAX) < 0)
        goto fail;
    return r;
fail:
    snprintf(err, errlen, "%s socket on %s:%d: %s: %s", label, inet_ntoa(group), port, step,
             strerror(errno));
    cmd_rx_close(r);
    return NULL;
}

int cmd_rx_allow_large(cmd_rx_t *r, int channel, size_t max_msg)
{
    if (channel < 0 || channel >= r->n_channels || max_msg < 1 || max_msg > CMD_RX_LARGE_MAX)
        return -EINVAL;
    size_t want = max_msg;
    for (int i = 0; i < r->n_channels; i++)
        if (r->max_msg[i] > want)
            want = r->max_msg[i];
    lcm_frag_t *f = lcm_frag_create(want, FRAG_SLOTS);
    if (!f)
        return -ENOMEM;
    if (r->slot_len < DGRAM_LARGE && set_slots(r, DGRAM_LARGE) < 0) {
        lcm_frag_destroy(f);
        return -ENOMEM;
    }
    lcm_frag_destroy(r->frag);
    r->frag = f;
    r->max_msg[channel] = max_msg;
    return 0;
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
    lcm_frag_destroy(r->frag);
    free(r->buf);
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

/* Which of the channels the NUL-terminated name at p (at most n bytes
 * there) is: its index + 1, 0 for none (or no NUL within a name's length). */
static int name_index(const uint8_t *p, size_t n, const char *const *channels, int n_channels,
                      size_t *name_len)
{
    const uint8_t *nul = memchr(p, 0, n < NAME_MAX_LEN + 1 ? n : NAME_MAX_LEN + 1);
    if (!nul)
        return 0;
    *name_len = (size_t)(nul - p);
    for (int i = 0; i < n_channels; i++)
        if (strcmp((const char *)p, channels[i]) == 0)
            return i + 1;
    return 0;
}

int cmd_rx_parse(const uint8_t *d, size_t n, const char *const *channels, int n_channels,
                 const uint8_t **payload, size_t *len)
{
    if (n < 8)
        return 0;
    uint32_t magic = be32(d);
    size_t name_len;
    if (magic == LC02) {
        int k = name_index(d + 8, n - 8, channels, n_channels, &name_len);
        if (k == 0)
            return 0; /* another channel, or a name LCM itself would refuse */
        *payload = d + 8 + name_len + 1;
        *len = n - 8 - name_len - 1;
        return k;
    }
    /* A command or target is never fragmented: fragment 0 of a message "on
     * a channel" is garbage, counted. Later fragments carry no name. */
    lcm_frag_piece_t p;
    if (magic == LC03 && lcm_frag_parse(d, n, &p) == 0 && p.name)
        return name_index((const uint8_t *)p.name, n - (size_t)((const uint8_t *)p.name - d),
                          channels, n_channels, &name_len)
                   ? -1
                   : 0;
    return 0;
}

/* A fragment, with a channel that takes long messages: 1 = a message
 * completed (*k, *payload, *len), 0 = nothing to hand over, -1 = malformed. */
static int take_fragment(cmd_rx_t *r, const uint8_t *d, size_t n, const struct sockaddr_in *from,
                         int *k, const uint8_t **payload, size_t *len)
{
    lcm_frag_piece_t p;
    if (lcm_frag_parse(d, n, &p) < 0)
        return 0; /* no name LCM would send: no message on a channel */
    uint64_t sender = (uint64_t)ntohl(from->sin_addr.s_addr) << 16 | ntohs(from->sin_port);
    lcm_frag_msg_t m;
    int tag = -1;
    if (p.name) {
        for (int i = 0; i < r->n_channels; i++)
            if (strcmp(p.name, r->names[i]) == 0)
                tag = i;
        /* A command or target is never fragmented, and no message is
         * longer than its channel's longest: refused, and the sender's
         * unfinished message (if any) ends here. */
        if (tag >= 0 && (r->max_msg[tag] == 0 || p.msg_size > r->max_msg[tag])) {
            lcm_frag_add(r->frag, sender, -1, &p, &m);
            return -1;
        }
    }
    int rc = lcm_frag_add(r->frag, sender, tag, &p, &m);
    if (rc == LCM_FRAG_BAD)
        return -1;
    if (rc != LCM_FRAG_DONE)
        return 0;
    *k = m.tag + 1;
    *payload = m.data;
    *len = m.len;
    return 1;
}

/* What datagram i of the batch holds: k >= 1 a message on channel k - 1,
 * 0 nothing for us, -1 malformed. */
static int classify(cmd_rx_t *r, int i, const uint8_t **payload, size_t *len)
{
    const uint8_t *d = r->buf + (size_t)i * r->slot_len;
    size_t n = r->msgs[i].msg_len;
    if (r->frag && n >= 4 && be32(d) == LC03) {
        int k = 0;
        int rc = take_fragment(r, d, n, &r->from[i], &k, payload, len);
        return rc > 0 ? k : rc;
    }
    int k = cmd_rx_parse(d, n, r->names, r->n_channels, payload, len);
    /* longer than any command or target (or cut short by the slot) */
    if (k >= 1 &&
        ((r->msgs[i].msg_hdr.msg_flags & MSG_TRUNC) || (r->max_msg[k - 1] == 0 && n > DGRAM_MAX)))
        k = -1;
    return k;
}

/* The kernel's drop count on datagram i, told before the datagram. */
static void note_overflow(cmd_rx_t *r, int i, cmd_rx_lost_fn lost, void *user)
{
    struct msghdr *h = &r->msgs[i].msg_hdr;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c; c = CMSG_NXTHDR(h, c)) {
        if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SO_RXQ_OVFL)
            continue;
        uint32_t v;
        memcpy(&v, CMSG_DATA(c), sizeof v);
        /* The kernel's counter is cumulative (and wraps at 2^32); what
         * grew was dropped before this datagram arrived. */
        uint32_t n_lost = r->have_ovfl ? (uint32_t)(v - r->last_ovfl) : v;
        r->last_ovfl = v;
        r->have_ovfl = 1;
        if (n_lost) {
            atomic_fetch_add(&r->kernel_drops, n_lost);
            if (lost)
                lost(n_lost, user);
        }
    }
}

int cmd_rx_drain(cmd_rx_t *r, int max, cmd_rx_fn fn, cmd_rx_lost_fn lost, void *user)
{
    int total = 0;
    while (total < max) {
        int want = max - total < BATCH ? max - total : BATCH;
        for (int i = 0; i < want; i++) {
            struct msghdr *h = &r->msgs[i].msg_hdr;
            h->msg_name = &r->from[i];
            h->msg_namelen = sizeof r->from[i];
            h->msg_control = r->ctl[i].bytes;
            h->msg_controllen = sizeof r->ctl[i].bytes;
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
            note_overflow(r, i, lost, user);
            const uint8_t *payload;
            size_t len;
            int kind = classify(r, i, &payload, &len);
            if (kind < 0) {
                bad++;
            } else if (kind >= 1) {
                msgs++;
                atomic_fetch_add(&r->messages_on[kind - 1], 1);
                fn(kind - 1, payload, len, user);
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
    for (int i = 0; i < CMD_RX_MAX_CHANNELS; i++)
        out->messages_on[i] = atomic_load(&r->messages_on[i]);
    out->rcvbuf_bytes = r->rcvbuf;
    lcm_frag_stats_t fs;
    lcm_frag_stats(r->frag, &fs);
    out->incomplete = fs.abandoned;
    out->reassembled = fs.completed;
}
