/* tars-server's TARS_COMMAND socket (server/app/cmd_rx.h). The parse of one
 * datagram, then a real socket on a multicast group: messages on the
 * channel arrive in order and nothing else does; fragments and oversize
 * datagrams on the channel are counted as malformed; and when the buffer
 * overflows, what was handed over plus what the kernel says it dropped is
 * exactly what was sent. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check_main.h"
#include "cmd_rx.h"
#include "lcm_attack.h"

#define URL "udpm://239.255.76.67:7795?ttl=0"
#define CH "TARS_COMMAND"

static size_t lc02(uint8_t *d, const char *channel, const char *payload)
{
    static const uint8_t hdr[8] = {'L', 'C', '0', '2', 0, 0, 0, 7};
    memcpy(d, hdr, 8);
    size_t n = strlen(channel) + 1, p = strlen(payload);
    memcpy(d + 8, channel, n);
    memcpy(d + 8 + n, payload, p);
    return 8 + n + p;
}

START_TEST(parse_takes_only_lc02_on_the_channel)
{
    uint8_t d[256];
    const uint8_t *pl = NULL;
    size_t len = 0;
    size_t n = lc02(d, CH, "hello");
    ck_assert_int_eq(cmd_rx_parse(d, n, CH, &pl, &len), 1);
    ck_assert_uint_eq(len, 5);
    ck_assert_int_eq(memcmp(pl, "hello", 5), 0);
    /* an empty payload is still a message (the verifier calls it MALFORMED) */
    n = lc02(d, CH, "");
    ck_assert_int_eq(cmd_rx_parse(d, n, CH, &pl, &len), 1);
    ck_assert_uint_eq(len, 0);
    n = lc02(d, "TARS_PLAN", "hello");
    ck_assert_int_eq(cmd_rx_parse(d, n, CH, &pl, &len), 0);
    n = lc02(d, "TARS_COMMANDX", "x");
    ck_assert_int_eq(cmd_rx_parse(d, n, CH, &pl, &len), 0);
    n = lc02(d, "TARS_COMMAN", "x");
    ck_assert_int_eq(cmd_rx_parse(d, n, CH, &pl, &len), 0);
    /* the name without its NUL (cut short), too short for a header, other magic */
    n = lc02(d, CH, "");
    ck_assert_int_eq(cmd_rx_parse(d, n - 1, CH, &pl, &len), 0);
    ck_assert_int_eq(cmd_rx_parse(d, 7, CH, &pl, &len), 0);
    d[3] = '4';
    n = lc02(d, CH, "x");
    d[3] = '4';
    ck_assert_int_eq(cmd_rx_parse(d, n, CH, &pl, &len), 0);
    /* LC03: fragment 0 names the channel -> malformed; later fragments carry no name */
    uint8_t f[64] = {'L', 'C', '0', '3', 0, 0, 0, 9, 0, 0, 0x10, 0, 0, 0, 0, 0, 0, 0, 0, 2};
    memcpy(f + 20, CH, sizeof CH);
    ck_assert_int_eq(cmd_rx_parse(f, 20 + sizeof CH + 4, CH, &pl, &len), -1);
    memcpy(f + 20, "TARS_PLAN", sizeof "TARS_PLAN");
    ck_assert_int_eq(cmd_rx_parse(f, 20 + sizeof CH + 4, CH, &pl, &len), 0);
    f[17] = 1;
    memcpy(f + 20, CH, sizeof CH);
    ck_assert_int_eq(cmd_rx_parse(f, 20 + sizeof CH + 4, CH, &pl, &len), 0);
}
END_TEST

START_TEST(open_refuses_bad_urls_and_skips_non_udpm)
{
    char err[256] = "x";
    ck_assert_ptr_null(cmd_rx_open("memq://", CH, err, sizeof err));
    ck_assert_str_eq(err, "");
    ck_assert_ptr_null(cmd_rx_open("udpm://not-an-address:7667", CH, err, sizeof err));
    ck_assert_msg(strstr(err, "udpm://not-an-address:7667"), "%s", err);
    ck_assert_ptr_null(cmd_rx_open("udpm://239.255.76.67:99999", CH, err, sizeof err));
    ck_assert_msg(strstr(err, "99999"), "%s", err);
}
END_TEST

static struct {
    int n;
    char got[64][16];
    char last[16];
} seen;

static void on_msg(const uint8_t *p, size_t len, void *user)
{
    (void)user;
    if (seen.n < 64) {
        snprintf(seen.got[seen.n], sizeof seen.got[0], "%.*s", (int)len, (const char *)p);
    }
    snprintf(seen.last, sizeof seen.last, "%.*s", (int)len, (const char *)p);
    seen.n++;
}

static int drain_all(cmd_rx_t *r, int expect)
{
    int total = 0;
    for (int i = 0; i < 200 && total < expect; i++) {
        int got = cmd_rx_drain(r, 4096, on_msg, NULL);
        ck_assert_int_ge(got, 0);
        total += got;
        if (total < expect)
            usleep(5000);
    }
    return total;
}

START_TEST(socket_hands_over_the_channel_in_order)
{
    char err[256];
    cmd_rx_t *r = cmd_rx_open(URL, CH, err, sizeof err);
    ck_assert_msg(r, "%s", err);
    lcm_attack_t *a = lcm_attack_create(URL, err, sizeof err);
    ck_assert_msg(a, "%s", err);
    memset(&seen, 0, sizeof seen);
    ck_assert_int_eq(cmd_rx_drain(r, 4096, on_msg, NULL), 0); /* nothing yet */
    ck_assert_int_eq(lcm_attack_send_lc02(a, 1, CH, "one", 3), 0);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 2, "TARS_PLAN", "plan", 4), 0);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 3, CH, "two", 3), 0);
    static uint8_t big[3000];
    memset(big, 'b', sizeof big);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 4, CH, big, sizeof big), 0); /* no command is */
    ck_assert_int_eq(lcm_attack_send_lc03(a, 5, 4000, 0, 0, 2, CH, big, 1000), 0);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 6, "TARS_STEREO", big, sizeof big), 0);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 7, CH, "three", 5), 0);
    ck_assert_int_eq(drain_all(r, 7), 7);
    ck_assert_int_eq(seen.n, 3);
    ck_assert_str_eq(seen.got[0], "one");
    ck_assert_str_eq(seen.got[1], "two");
    ck_assert_str_eq(seen.got[2], "three");
    cmd_rx_stats_t st;
    cmd_rx_stats(r, &st);
    ck_assert_uint_eq(st.datagrams, 7);
    ck_assert_uint_eq(st.messages, 3);
    ck_assert_uint_eq(st.malformed, 2);
    ck_assert_uint_eq(st.kernel_drops, 0);
    ck_assert_int_gt(st.rcvbuf_bytes, 0);
    lcm_attack_destroy(a);
    cmd_rx_close(r);
}
END_TEST

/* A small buffer and nobody reading: the kernel drops most of a burst, and
 * SO_RXQ_OVFL tells exactly how many. */
START_TEST(overflow_is_counted_exactly)
{
    char err[256];
    cmd_rx_t *r = cmd_rx_open(URL, CH, err, sizeof err);
    ck_assert_msg(r, "%s", err);
    ck_assert_int_gt(cmd_rx_set_rcvbuf(r, 4096), 0);
    lcm_attack_t *a = lcm_attack_create(URL, err, sizeof err);
    ck_assert_msg(a, "%s", err);
    memset(&seen, 0, sizeof seen);
    const int sent = 3000;
    for (int i = 0; i < sent; i++)
        ck_assert_int_eq(lcm_attack_send_lc02(a, (uint32_t)i, CH, "hb", 2), 0);
    /* one datagram after the drain-less burst carries the drop count */
    drain_all(r, 1);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 99999, CH, "last", 4), 0);
    drain_all(r, 1);
    cmd_rx_stats_t st;
    cmd_rx_stats(r, &st);
    ck_assert_msg(st.kernel_drops > 0, "a %d-byte buffer held %d datagrams", st.rcvbuf_bytes, sent);
    ck_assert_uint_eq(st.messages, st.datagrams);
    ck_assert_uint_eq(st.datagrams + st.kernel_drops, (uint64_t)sent + 1);
    ck_assert_str_eq(seen.last, "last");
    lcm_attack_destroy(a);
    cmd_rx_close(r);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("cmd_rx");
    TCase *tc = tcase_create("parse");
    tcase_add_test(tc, parse_takes_only_lc02_on_the_channel);
    tcase_add_test(tc, open_refuses_bad_urls_and_skips_non_udpm);
    suite_add_tcase(s, tc);
    TCase *net = tcase_create("socket");
    tcase_set_timeout(net, 30);
    tcase_add_test(net, socket_hands_over_the_channel_in_order);
    tcase_add_test(net, overflow_is_counted_exactly);
    suite_add_tcase(s, net);
    return tars_check_run(s);
}
