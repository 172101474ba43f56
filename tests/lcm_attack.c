/* Malformed LCM datagrams (lcm_attack.h). The packet layouts are LCM's
 * udpm wire format, big-endian:
 *   LC02: magic 0x4c433032, seqno u32, channel NUL, payload
 *   LC03: magic 0x4c433033, seqno u32, msg_size u32, fragment_offset u32,
 *         fragment_no u16, fragments_in_msg u16, [channel NUL], data */
#include "lcm_attack.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#define LC02 0x4c433032u
#define LC03 0x4c433033u
#define MAX_DGRAM 65507

struct lcm_attack {
    int fd;
    struct sockaddr_in to;
    uint8_t buf[MAX_DGRAM];
};

lcm_attack_t *lcm_attack_create(const char *url, char *err, size_t errlen)
{
    char group[64];
    int port;
    if (!url || sscanf(url, "udpm://%63[0-9.]:%d", group, &port) != 2 || port <= 0 ||
        port > 65535) {
        snprintf(err, errlen, "'%s' is not udpm://GROUP:PORT", url ? url : "(null)");
        return NULL;
    }
    lcm_attack_t *a = calloc(1, sizeof *a);
    if (!a) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    a->to.sin_family = AF_INET;
    a->to.sin_port = htons((uint16_t)port);
    if (inet_pton(AF_INET, group, &a->to.sin_addr) != 1) {
        snprintf(err, errlen, "%s: not an IPv4 group", group);
        goto fail;
    }
    a->fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (a->fd < 0) {
        snprintf(err, errlen, "socket: %s", strerror(errno));
        goto fail;
    }
    /* As LCM's ttl=0: the datagrams stay on this host (the loopback route of
     * tests/run_all.sh's namespace), and come back to local receivers. */
    int ttl = 0, loop = 1;
    setsockopt(a->fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
    setsockopt(a->fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop);
    return a;
fail:
    free(a);
    return NULL;
}

void lcm_attack_destroy(lcm_attack_t *a)
{
    if (!a)
        return;
    close(a->fd);
    free(a);
}

int lcm_attack_send_raw(lcm_attack_t *a, const void *bytes, size_t len)
{
    for (;;) {
        ssize_t n = sendto(a->fd, bytes, len, 0, (const struct sockaddr *)&a->to, sizeof a->to);
        if (n >= 0)
            return 0;
        if (errno == EINTR)
            continue;
        if (errno == ENOBUFS || errno == EAGAIN) { /* our own send queue: wait for it */
            usleep(1000);
            continue;
        }
        return -errno;
    }
}

static size_t put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
    return 4;
}

static size_t put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)v;
    return 2;
}

/* Appends channel + NUL and up to len data bytes that still fit. */
static size_t put_tail(lcm_attack_t *a, size_t off, const char *channel, const void *data,
                       size_t len)
{
    if (channel) {
        size_t c = strlen(channel) + 1;
        if (c > MAX_DGRAM - off)
            c = MAX_DGRAM - off;
        memcpy(a->buf + off, channel, c);
        off += c;
    }
    if (len > MAX_DGRAM - off)
        len = MAX_DGRAM - off;
    if (data)
        memcpy(a->buf + off, data, len);
    else
        memset(a->buf + off, 0xA5, len);
    return off + len;
}

int lcm_attack_send_lc02(lcm_attack_t *a, uint32_t seqno, const char *channel, const void *payload,
                         size_t len)
{
    size_t off = put32(a->buf, LC02);
    off += put32(a->buf + off, seqno);
    off = put_tail(a, off, channel, payload, len);
    return lcm_attack_send_raw(a, a->buf, off);
}

size_t lcm_attack_make_lc02(uint8_t *out, uint32_t seqno, const char *channel, const void *payload,
                            size_t len)
{
    size_t off = put32(out, LC02);
    off += put32(out + off, seqno);
    size_t c = strlen(channel) + 1;
    memcpy(out + off, channel, c);
    off += c;
    memcpy(out + off, payload, len);
    return off + len;
}

int lcm_attack_send_batch(lcm_attack_t *a, const void *const *bytes, const size_t *lens, int n)
{
    enum { B = 64 };
    struct mmsghdr m[B];
    struct iovec v[B];
    int done = 0;
    while (done < n) {
        int k = n - done < B ? n - done : B;
        for (int i = 0; i < k; i++) {
            v[i] = (struct iovec){.iov_base = (void *)bytes[done + i], .iov_len = lens[done + i]};
            m[i] = (struct mmsghdr){.msg_hdr = {.msg_name = &a->to,
                                                .msg_namelen = sizeof a->to,
                                                .msg_iov = &v[i],
                                                .msg_iovlen = 1}};
        }
        int got = sendmmsg(a->fd, m, (unsigned)k, 0);
        if (got < 0) {
            if (errno == EINTR)
                continue;
            if (errno == ENOBUFS || errno == EAGAIN) { /* our own send queue: wait for it */
                usleep(1000);
                continue;
            }
            return -errno;
        }
        done += got;
    }
    return 0;
}

int lcm_attack_send_lc03(lcm_attack_t *a, uint32_t seqno, uint32_t msg_size,
                         uint32_t fragment_offset, uint16_t fragment_no, uint16_t fragments_in_msg,
                         const char *channel, const void *data, size_t len)
{
    size_t off = put32(a->buf, LC03);
    off += put32(a->buf + off, seqno);
    off += put32(a->buf + off, msg_size);
    off += put32(a->buf + off, fragment_offset);
    off += put16(a->buf + off, fragment_no);
    off += put16(a->buf + off, fragments_in_msg);
    off = put_tail(a, off, channel, data, len);
    return lcm_attack_send_raw(a, a->buf, off);
}

#define TRY(call)                                                                                  \
    do {                                                                                           \
        int rc_ = (call);                                                                          \
        if (rc_ < 0)                                                                               \
            return rc_;                                                                            \
        sent++;                                                                                    \
    } while (0)

int lcm_attack_barrage(lcm_attack_t *a, const char *ch, uint32_t s)
{
    int sent = 0;
    static uint8_t junk[MAX_DGRAM];
    for (size_t i = 0; i < sizeof junk; i++)
        junk[i] = (uint8_t)(i * 131u + 7u);
    char longname[400];
    memset(longname, 'A', sizeof longname - 1);
    longname[sizeof longname - 1] = 0;

    /* The 1.3.1 fragment-offset overflow: offset + size wraps in 32 bits. */
    TRY(lcm_attack_send_lc03(a, s + 1, 2000, 0, 0, 2, ch, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 1, 2000, 0xFFFFFF00u, 1, 2, NULL, junk, 1000));
    /* Variants: the last byte of the address space, the offset at the end,
     * a fragment past msg_size, a fragment 0 larger than the message. */
    TRY(lcm_attack_send_lc03(a, s + 2, 2000, 0, 0, 2, ch, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 2, 2000, 0xFFFFFFFFu, 1, 2, NULL, junk, 1));
    TRY(lcm_attack_send_lc03(a, s + 3, 2000, 0, 0, 2, ch, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 3, 2000, 2000, 1, 2, NULL, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 4, 2000, 0, 0, 2, ch, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 4, 2000, 1500, 1, 2, NULL, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 5, 10, 0, 0, 2, ch, junk, 1000));
    /* Bad fragment counts: none, a fragment number beyond the count, the
     * largest count, one fragment saying it is one of one but short. */
    TRY(lcm_attack_send_lc03(a, s + 6, 2000, 0, 0, 0, ch, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 7, 2000, 0, 0, 2, ch, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 7, 2000, 1000, 5, 2, NULL, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 8, 0xFFFFFFFFu, 0, 0, 65535, ch, junk, 60000));
    TRY(lcm_attack_send_lc03(a, s + 9, 1u << 30, 0, 0, 2, ch, junk, 60000));
    TRY(lcm_attack_send_lc03(a, s + 10, 0, 0, 0, 2, ch, junk, 0));
    TRY(lcm_attack_send_lc03(a, s + 11, 5000, 0, 0, 1, ch, junk, 100));
    /* A later fragment with no fragment 0 before it; fragment 0 twice. */
    TRY(lcm_attack_send_lc03(a, s + 12, 2000, 1000, 1, 2, NULL, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 13, 3000, 0, 0, 3, ch, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 13, 3000, 0, 0, 3, ch, junk, 1000));
    TRY(lcm_attack_send_lc03(a, s + 13, 3000, 0xFFFFF000u, 2, 3, NULL, junk, 5000));
    /* Fragment 0 whose channel never ends, or is too long. */
    TRY(lcm_attack_send_lc03(a, s + 14, 2000, 0, 0, 2, NULL, longname, strlen(longname)));
    TRY(lcm_attack_send_lc03(a, s + 15, 2000, 0, 0, 2, longname, junk, 100));
    /* Truncated LC03 headers. */
    TRY(lcm_attack_send_raw(a, "LC03", 4));
    {
        uint8_t h[19];
        memset(h, 0, sizeof h);
        put32(h, LC03);
        TRY(lcm_attack_send_raw(a, h, sizeof h));
    }
    /* LC02: empty, short, no channel, unterminated or too-long channel,
     * empty and full-size payloads of junk for the subscribed channel. */
    TRY(lcm_attack_send_raw(a, "", 0));
    TRY(lcm_attack_send_raw(a, "LC0", 3));
    TRY(lcm_attack_send_raw(a, "LC02", 4));
    {
        uint8_t h[8];
        put32(h, LC02);
        put32(h + 4, s + 16);
        TRY(lcm_attack_send_raw(a, h, sizeof h));
    }
    TRY(lcm_attack_send_lc02(a, s + 17, NULL, longname, strlen(longname)));
    TRY(lcm_attack_send_lc02(a, s + 18, longname, junk, 10));
    TRY(lcm_attack_send_lc02(a, s + 19, ch, NULL, 0));
    TRY(lcm_attack_send_lc02(a, s + 20, ch, junk, 7));
    TRY(lcm_attack_send_lc02(a, s + 21, ch, junk, MAX_DGRAM));
    /* Neither magic. */
    {
        uint8_t h[64];
        memset(h, 0x5A, sizeof h);
        put32(h, 0x4c433034u);
        TRY(lcm_attack_send_raw(a, h, sizeof h));
    }
    return sent;
}
