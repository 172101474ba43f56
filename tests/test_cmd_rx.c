/* tars-server's control socket (server/app/cmd_rx.h: TARS_COMMAND and
 * TARS_TELEOP). The parse of one datagram, then a real socket on a
 * multicast group: messages on the channels arrive in order, each with its
 * channel, and nothing else does; fragments and oversize datagrams on a
 * channel are counted as malformed; and when the buffer overflows, what was
 * handed over plus what the kernel says it dropped is exactly what was
 * sent, and the loss is reported before the first datagram after it. */
#include <check.h>
#include <errno.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check_main.h"
#include "cmd_rx.h"
#include "lcm_attack.h"

#define URL "udpm://239.255.76.67:7795?ttl=0"
#define CH "TARS_COMMAND"
#define TELE "TARS_TELEOP"
static const char *const ONE[] = {CH};
static const char *const TWO[] = {CH, TELE};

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
    ck_assert_int_eq(cmd_rx_parse(d, n, ONE, 1, &pl, &len), 1);
    ck_assert_uint_eq(len, 5);
    ck_assert_int_eq(memcmp(pl, "hello", 5), 0);
    /* an empty payload is still a message (the verifier calls it MALFORMED) */
    n = lc02(d, CH, "");
    ck_assert_int_eq(cmd_rx_parse(d, n, ONE, 1, &pl, &len), 1);
    ck_assert_uint_eq(len, 0);
    n = lc02(d, "TARS_PLAN", "hello");
    ck_assert_int_eq(cmd_rx_parse(d, n, ONE, 1, &pl, &len), 0);
    n = lc02(d, "TARS_COMMANDX", "x");
    ck_assert_int_eq(cmd_rx_parse(d, n, ONE, 1, &pl, &len), 0);
    n = lc02(d, "TARS_COMMAN", "x");
    ck_assert_int_eq(cmd_rx_parse(d, n, ONE, 1, &pl, &len), 0);
    /* the name without its NUL (cut short), too short for a header, other magic */
    n = lc02(d, CH, "");
    ck_assert_int_eq(cmd_rx_parse(d, n - 1, ONE, 1, &pl, &len), 0);
    ck_assert_int_eq(cmd_rx_parse(d, 7, ONE, 1, &pl, &len), 0);
    d[3] = '4';
    n = lc02(d, CH, "x");
    d[3] = '4';
    ck_assert_int_eq(cmd_rx_parse(d, n, ONE, 1, &pl, &len), 0);
    /* LC03: fragment 0 names the channel -> malformed; later fragments carry no name */
    uint8_t f[64] = {'L', 'C', '0', '3', 0, 0, 0, 9, 0, 0, 0x10, 0, 0, 0, 0, 0, 0, 0, 0, 2};
    memcpy(f + 20, CH, sizeof CH);
    ck_assert_int_eq(cmd_rx_parse(f, 20 + sizeof CH + 4, ONE, 1, &pl, &len), -1);
    memcpy(f + 20, "TARS_PLAN", sizeof "TARS_PLAN");
    ck_assert_int_eq(cmd_rx_parse(f, 20 + sizeof CH + 4, ONE, 1, &pl, &len), 0);
    f[17] = 1;
    memcpy(f + 20, CH, sizeof CH);
    ck_assert_int_eq(cmd_rx_parse(f, 20 + sizeof CH + 4, ONE, 1, &pl, &len), 0);
}
END_TEST

START_TEST(open_refuses_bad_urls_and_skips_non_udpm)
{
    char err[256] = "x";
    ck_assert_ptr_null(cmd_rx_open("memq://", ONE, 1, err, sizeof err));
    ck_assert_str_eq(err, "");
    ck_assert_ptr_null(cmd_rx_open("udpm://not-an-address:7667", ONE, 1, err, sizeof err));
    ck_assert_msg(strstr(err, "udpm://not-an-address:7667"), "%s", err);
    ck_assert_ptr_null(cmd_rx_open("udpm://239.255.76.67:99999", ONE, 1, err, sizeof err));
    ck_assert_msg(strstr(err, "99999"), "%s", err);
}
END_TEST

START_TEST(parse_tells_the_channels_apart)
{
    uint8_t d[256];
    const uint8_t *pl = NULL;
    size_t len = 0;
    size_t n = lc02(d, TELE, "target");
    ck_assert_int_eq(cmd_rx_parse(d, n, TWO, 2, &pl, &len), 2);
    ck_assert_uint_eq(len, 6);
    ck_assert_int_eq(memcmp(pl, "target", 6), 0);
    ck_assert_int_eq(cmd_rx_parse(d, n, ONE, 1, &pl, &len), 0); /* not asked for */
    n = lc02(d, CH, "hb");
    ck_assert_int_eq(cmd_rx_parse(d, n, TWO, 2, &pl, &len), 1);
    n = lc02(d, "TARS_TELEOPS", "x");
    ck_assert_int_eq(cmd_rx_parse(d, n, TWO, 2, &pl, &len), 0);
    /* a fragmented "target" is garbage, counted like a fragmented command */
    uint8_t f[64] = {'L', 'C', '0', '3', 0, 0, 0, 9, 0, 0, 0x10, 0, 0, 0, 0, 0, 0, 0, 0, 2};
    memcpy(f + 20, TELE, sizeof TELE);
    ck_assert_int_eq(cmd_rx_parse(f, 20 + sizeof TELE + 4, TWO, 2, &pl, &len), -1);
    char err[256] = "";
    static const char *const five[] = {CH, TELE, "A", "B", "C"};
    ck_assert_ptr_null(cmd_rx_open(URL, five, 5, err, sizeof err));
    ck_assert_msg(strstr(err, "5 channels"), "%s", err);
    ck_assert_ptr_null(cmd_rx_open(URL, five, 0, err, sizeof err));
    ck_assert_msg(strstr(err, "0 channels"), "%s", err);
}
END_TEST

static struct {
    int n;
    char got[64][16];
    int channel[64];
    char last[16];
    uint64_t lost;       /* what on_lost was told, in all */
    int lost_calls;
    int n_at_first_lost; /* messages handed over before the first loss was told */
} seen;

static void on_msg(int channel, const uint8_t *p, size_t len, void *user)
{
    (void)user;
    if (seen.n < 64) {
        snprintf(seen.got[seen.n], sizeof seen.got[0], "%.*s", (int)len, (const char *)p);
        seen.channel[seen.n] = channel;
    }
    snprintf(seen.last, sizeof seen.last, "%.*s", (int)len, (const char *)p);
    seen.n++;
}

static void on_lost(uint64_t n, void *user)
{
    (void)user;
    if (!seen.lost_calls++)
        seen.n_at_first_lost = seen.n;
    seen.lost += n;
}

static int drain_all(cmd_rx_t *r, int expect)
{
    int total = 0;
    for (int i = 0; i < 200 && total < expect; i++) {
        int got = cmd_rx_drain(r, 4096, on_msg, on_lost, NULL);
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
    cmd_rx_t *r = cmd_rx_open(URL, ONE, 1, err, sizeof err);
    ck_assert_msg(r, "%s", err);
    lcm_attack_t *a = lcm_attack_create(URL, err, sizeof err);
    ck_assert_msg(a, "%s", err);
    memset(&seen, 0, sizeof seen);
    ck_assert_int_eq(cmd_rx_drain(r, 4096, on_msg, on_lost, NULL), 0); /* nothing yet */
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

/* Both control channels on one socket: each message comes with its
 * channel, in arrival order, and is counted per channel. */
START_TEST(socket_hands_over_both_channels)
{
    char err[256];
    cmd_rx_t *r = cmd_rx_open(URL, TWO, 2, err, sizeof err);
    ck_assert_msg(r, "%s", err);
    lcm_attack_t *a = lcm_attack_create(URL, err, sizeof err);
    ck_assert_msg(a, "%s", err);
    memset(&seen, 0, sizeof seen);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 1, TELE, "t1", 2), 0);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 2, CH, "hb", 2), 0);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 3, "TARS_PLAN", "plan", 4), 0);
    ck_assert_int_eq(lcm_attack_send_lc02(a, 4, TELE, "t2", 2), 0);
    ck_assert_int_eq(drain_all(r, 4), 4);
    ck_assert_int_eq(seen.n, 3);
    ck_assert_str_eq(seen.got[0], "t1");
    ck_assert_int_eq(seen.channel[0], 1);
    ck_assert_str_eq(seen.got[1], "hb");
    ck_assert_int_eq(seen.channel[1], 0);
    ck_assert_str_eq(seen.got[2], "t2");
    ck_assert_int_eq(seen.channel[2], 1);
    cmd_rx_stats_t st;
    cmd_rx_stats(r, &st);
    ck_assert_uint_eq(st.messages, 3);
    ck_assert_uint_eq(st.messages_on[0], 1);
    ck_assert_uint_eq(st.messages_on[1], 2);
    ck_assert_int_eq(seen.lost_calls, 0);
    lcm_attack_destroy(a);
    cmd_rx_close(r);
}
END_TEST

/* A small buffer and nobody reading: the kernel drops most of a burst, and
 * SO_RXQ_OVFL tells exactly how many. */
START_TEST(overflow_is_counted_exactly)
{
    char err[256];
    cmd_rx_t *r = cmd_rx_open(URL, ONE, 1, err, sizeof err);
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
    /* The loss was told, exactly, and before what came after it. */
    ck_assert_uint_eq(seen.lost, st.kernel_drops);
    ck_assert_int_ge(seen.lost_calls, 1);
    ck_assert_int_lt(seen.n_at_first_lost, seen.n);
    lcm_attack_destroy(a);
    cmd_rx_close(r);
}
END_TEST

/* ------------------------------------------- long messages (TARS_PLAN) */

#define PLAN "TARS_PLAN"
static const char *const THREE[] = {CH, TELE, PLAN};
static struct {
    int n;
    int channel[16];
    size_t len[16];
    int exact[16]; /* the bytes were the ones sent */
} big;
static uint8_t sent_big[300000];

static void on_big(int channel, const uint8_t *p, size_t len, void *user)
{
    (void)user;
    if (big.n < 16) {
        big.channel[big.n] = channel;
        big.len[big.n] = len;
        big.exact[big.n] = len <= sizeof sent_big && memcmp(p, sent_big, len) == 0;
    }
    big.n++;
}

static int drain_big(cmd_rx_t *r, int want_messages)
{
    for (int i = 0; i < 200 && big.n < want_messages; i++) {
        ck_assert_int_ge(cmd_rx_drain(r, 4096, on_big, NULL, NULL), 0);
        if (big.n < want_messages)
            usleep(5000);
    }
    usleep(20000);
    ck_assert_int_ge(cmd_rx_drain(r, 4096, on_big, NULL, NULL), 0); /* and nothing more */
    return big.n;
}

/* What a real LCM handle (LCM 1.5.3) publishes: a 250 KB message on a
 * channel that takes long ones comes back whole from its fragments, a 5 KB
 * one as one datagram, in order with the commands around them; a message
 * longer than the channel's limit is refused, and so is a long one on a
 * command channel. */
START_TEST(long_messages_come_back_whole)
{
    char err[256];
    cmd_rx_t *r = cmd_rx_open(URL, THREE, 3, err, sizeof err);
    ck_assert_msg(r, "%s", err);
    ck_assert_int_eq(cmd_rx_allow_large(r, 5, 1000), -EINVAL);
    ck_assert_int_eq(cmd_rx_allow_large(r, 2, 0), -EINVAL);
    ck_assert_int_eq(cmd_rx_allow_large(r, 2, 260000), 0);
    lcm_t *lcm = lcm_create(URL);
    ck_assert_ptr_nonnull(lcm);
    for (size_t i = 0; i < sizeof sent_big; i++)
        sent_big[i] = (uint8_t)(i * 251u + (i >> 8));
    memset(&big, 0, sizeof big);
    ck_assert_int_eq(lcm_publish(lcm, CH, sent_big, 100), 0);
    ck_assert_int_eq(lcm_publish(lcm, PLAN, sent_big, 250000), 0); /* 4 fragments */
    ck_assert_int_eq(lcm_publish(lcm, PLAN, sent_big, 5000), 0);   /* one LC02 */
    ck_assert_int_eq(lcm_publish(lcm, "TARS_STEREO", sent_big, 200000), 0);
    ck_assert_int_eq(lcm_publish(lcm, PLAN, sent_big, 270000), 0); /* over the limit */
    ck_assert_int_eq(lcm_publish(lcm, CH, sent_big, 90000), 0);    /* no command is */
    ck_assert_int_eq(lcm_publish(lcm, TELE, sent_big, 200), 0);
    ck_assert_int_eq(drain_big(r, 4), 4);
    ck_assert_int_eq(big.channel[0], 0);
    ck_assert_uint_eq(big.len[0], 100);
    ck_assert_int_eq(big.channel[1], 2);
    ck_assert_uint_eq(big.len[1], 250000);
    ck_assert_msg(big.exact[1], "the reassembled 250 KB differ from what was sent");
    ck_assert_int_eq(big.channel[2], 2);
    ck_assert_uint_eq(big.len[2], 5000);
    ck_assert(big.exact[2]);
    ck_assert_int_eq(big.channel[3], 1);
    ck_assert_uint_eq(big.len[3], 200);
    cmd_rx_stats_t st;
    cmd_rx_stats(r, &st);
    ck_assert_uint_eq(st.messages_on[2], 2);
    ck_assert_uint_eq(st.malformed, 2); /* the over-long plan's and the command's fragment 0 */
    ck_assert_uint_eq(st.incomplete, 0);
    ck_assert_uint_eq(st.kernel_drops, 0);
    lcm_destroy(lcm);
    cmd_rx_close(r);
}
END_TEST

/* lcm_attack's whole catalogue (LCM 1.3.1's fragment-offset overflow and
 * its variants, bad sizes and counts) on the long channel: nothing is
 * handed over, the socket goes on, and an honest long message after it
 * still comes back whole. */
START_TEST(the_fragment_attacks_hand_over_nothing)
{
    char err[256];
    cmd_rx_t *r = cmd_rx_open(URL, THREE, 3, err, sizeof err);
    ck_assert_msg(r, "%s", err);
    ck_assert_int_eq(cmd_rx_allow_large(r, 2, 260000), 0);
    lcm_attack_t *a = lcm_attack_create(URL, err, sizeof err);
    ck_assert_msg(a, "%s", err);
    memset(&big, 0, sizeof big);
    int sent = lcm_attack_barrage(a, PLAN, 1000);
    ck_assert_int_gt(sent, 10);
    usleep(50000);
    int read = 0;
    for (int i = 0; i < 20; i++) {
        int got = cmd_rx_drain(r, 4096, on_big, NULL, NULL);
        ck_assert_int_ge(got, 0);
        read += got;
        usleep(5000);
    }
    cmd_rx_stats_t st;
    cmd_rx_stats(r, &st);
    ck_assert_int_eq(read, sent);
    ck_assert_uint_gt(st.malformed + st.incomplete, 0);
    /* LC02 garbage on the channel is handed over (the verifier refuses it);
     * nothing is reassembled from the barrage's fragments */
    ck_assert_uint_eq(st.reassembled, 0);
    int before = big.n;
    lcm_t *lcm = lcm_create(URL);
    ck_assert_ptr_nonnull(lcm);
    ck_assert_int_eq(lcm_publish(lcm, PLAN, sent_big, 200000), 0);
    ck_assert_int_eq(drain_big(r, before + 1), before + 1);
    ck_assert_uint_eq(big.len[before], 200000);
    ck_assert(big.exact[before]);
    cmd_rx_stats(r, &st);
    ck_assert_uint_eq(st.reassembled, 1);
    lcm_destroy(lcm);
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
    tcase_add_test(tc, parse_tells_the_channels_apart);
    suite_add_tcase(s, tc);
    TCase *net = tcase_create("socket");
    tcase_set_timeout(net, 30);
    tcase_add_test(net, socket_hands_over_the_channel_in_order);
    tcase_add_test(net, socket_hands_over_both_channels);
    tcase_add_test(net, overflow_is_counted_exactly);
    tcase_add_test(net, long_messages_come_back_whole);
    tcase_add_test(net, the_fragment_attacks_hand_over_nothing);
    suite_add_tcase(s, net);
    return tars_check_run(s);
}
