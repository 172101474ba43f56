/* server/app/lcm_frag.h: the server's own reassembly of fragmented LCM
 * messages (a TARS_PLAN over ~64 KB). A message cut as LCM cuts it comes
 * back byte for byte, in any order after its fragment 0; LCM 1.3.1's
 * fragment-offset overflow and every other lie about sizes, numbers and
 * counts is refused before a byte is copied (ASan in make test-asan would
 * see a write outside the buffer); a message never completed is counted and
 * never handed over; and a flood of senders cannot take more than the
 * slots' memory. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check_main.h"
#include "lcm_frag.h"

#define FRAG 1000 /* bytes a fragment carries here (LCM's are ~64 KB) */

static lcm_frag_piece_t piece(uint32_t seq, uint32_t size, uint32_t off, uint16_t no,
                              uint16_t n, const uint8_t *data, size_t len)
{
    lcm_frag_piece_t p = {.seqno = seq, .msg_size = size, .offset = off, .frag_no = no,
                          .n_frags = n, .name = no == 0 ? "TARS_PLAN" : NULL, .data = data,
                          .len = len};
    return p;
}

static uint8_t msg[5000];

static void fill(void)
{
    for (size_t i = 0; i < sizeof msg; i++)
        msg[i] = (uint8_t)(i * 131u + 7u);
}

/* Fragment k of a message of `size` bytes cut in FRAG-byte pieces. */
static lcm_frag_piece_t cut(uint32_t seq, uint32_t size, uint16_t k)
{
    uint16_t n = (uint16_t)((size + FRAG - 1) / FRAG);
    uint32_t off = (uint32_t)k * FRAG;
    size_t len = size - off < FRAG ? size - off : FRAG;
    return piece(seq, size, off, k, n, msg + off, len);
}

static void expect_counts(const lcm_frag_t *f, uint64_t started, uint64_t completed,
                          uint64_t abandoned, uint64_t bad)
{
    lcm_frag_stats_t st;
    lcm_frag_stats(f, &st);
    ck_assert_uint_eq(st.started, started);
    ck_assert_uint_eq(st.completed, completed);
    ck_assert_uint_eq(st.abandoned, abandoned);
    ck_assert_uint_eq(st.bad, bad);
}

START_TEST(parse_reads_the_header_and_the_name)
{
    uint8_t d[64] = {'L', 'C', '0', '3', 0, 0, 0, 9, 0, 0, 0x0b, 0xb8, 0, 0, 0, 0, 0, 0, 0, 3};
    memcpy(d + 20, "TARS_PLAN", 10);
    memcpy(d + 30, "abcd", 4);
    lcm_frag_piece_t p;
    ck_assert_int_eq(lcm_frag_parse(d, 34, &p), 0);
    ck_assert_uint_eq(p.seqno, 9);
    ck_assert_uint_eq(p.msg_size, 3000);
    ck_assert_uint_eq(p.n_frags, 3);
    ck_assert_str_eq(p.name, "TARS_PLAN");
    ck_assert_uint_eq(p.len, 4);
    ck_assert_int_eq(memcmp(p.data, "abcd", 4), 0);
    /* A later fragment has no name: all of it is data. */
    d[17] = 1;
    ck_assert_int_eq(lcm_frag_parse(d, 34, &p), 0);
    ck_assert_ptr_null(p.name);
    ck_assert_uint_eq(p.len, 14);
    /* Too short, not LC03, fragment 0 with no NUL or an empty name. */
    d[17] = 0;
    ck_assert_int_eq(lcm_frag_parse(d, 19, &p), -1);
    ck_assert_int_eq(lcm_frag_parse(d, 25, &p), -1);
    d[20] = 0;
    ck_assert_int_eq(lcm_frag_parse(d, 34, &p), -1);
    d[3] = '2';
    ck_assert_int_eq(lcm_frag_parse(d, 34, &p), -1);
}
END_TEST

START_TEST(a_message_comes_back_whole_in_any_order_after_fragment_0)
{
    fill();
    lcm_frag_t *f = lcm_frag_create(sizeof msg, 4);
    ck_assert_ptr_nonnull(f);
    lcm_frag_msg_t m;
    lcm_frag_piece_t p = cut(1, 5000, 0);
    ck_assert_int_eq(lcm_frag_add(f, 42, 3, &p, &m), LCM_FRAG_PENDING);
    const uint16_t order[] = {3, 1, 4};
    for (int i = 0; i < 3; i++) {
        p = cut(1, 5000, order[i]);
        ck_assert_int_eq(lcm_frag_add(f, 42, -1, &p, &m), LCM_FRAG_PENDING);
    }
    p = cut(1, 5000, 2);
    ck_assert_int_eq(lcm_frag_add(f, 42, -1, &p, &m), LCM_FRAG_DONE);
    ck_assert_int_eq(m.tag, 3);
    ck_assert_uint_eq(m.len, 5000);
    ck_assert_int_eq(memcmp(m.data, msg, 5000), 0);
    /* Done means forgotten: the same fragment again is no message's. */
    ck_assert_int_eq(lcm_frag_add(f, 42, -1, &p, &m), LCM_FRAG_IGNORED);
    expect_counts(f, 1, 1, 0, 0);
    lcm_frag_destroy(f);
}
END_TEST

/* Fragments before their fragment 0 (the channel is not known yet), or of
 * messages on channels nobody follows, are nobody's. */
START_TEST(fragments_without_their_fragment_0_are_ignored)
{
    fill();
    lcm_frag_t *f = lcm_frag_create(sizeof msg, 4);
    lcm_frag_msg_t m;
    lcm_frag_piece_t p = cut(1, 3000, 1);
    ck_assert_int_eq(lcm_frag_add(f, 42, -1, &p, &m), LCM_FRAG_IGNORED);
    p = cut(1, 3000, 0);
    ck_assert_int_eq(lcm_frag_add(f, 42, -1, &p, &m), LCM_FRAG_IGNORED); /* TARS_STEREO's */
    p = cut(1, 3000, 2);
    ck_assert_int_eq(lcm_frag_add(f, 42, -1, &p, &m), LCM_FRAG_IGNORED);
    expect_counts(f, 0, 0, 0, 0);
    lcm_frag_destroy(f);
}
END_TEST

/* Issue 14's attack on LCM 1.3.1: fragment 0 of a 2-fragment message, then
 * fragment 1 at offset 0xFFFFFF00 (offset + size wraps in 32 bits). And
 * every other lie. Each is refused and ends the message; the sender's next
 * honest message still comes through. */
START_TEST(lies_about_sizes_numbers_and_counts_are_refused)
{
    fill();
    lcm_frag_t *f = lcm_frag_create(sizeof msg, 4);
    lcm_frag_msg_t m;
    static uint8_t junk[1000];
    struct {
        const char *what;
        lcm_frag_piece_t later; /* after an honest fragment 0 of 2000 bytes in 2 */
    } lies[] = {
        {"offset 0xFFFFFF00", piece(5, 2000, 0xFFFFFF00u, 1, 2, junk, 1000)},
        {"offset + length past the end", piece(5, 2000, 1001, 1, 2, junk, 1000)},
        {"fragment number >= count", piece(5, 2000, 1000, 2, 2, junk, 1000)},
        {"another size", piece(5, 4000, 1000, 1, 2, junk, 1000)},
        {"another count", piece(5, 2000, 1000, 1, 3, junk, 1000)},
        {"overlap (tiles with a gap)", piece(5, 2000, 999, 1, 2, junk, 1000)},
    };
    for (size_t i = 0; i < sizeof lies / sizeof lies[0]; i++) {
        lcm_frag_piece_t p0 = piece(5, 2000, 0, 0, 2, msg, 1000);
        ck_assert_int_eq(lcm_frag_add(f, 7, 1, &p0, &m), LCM_FRAG_PENDING);
        int rc = lcm_frag_add(f, 7, -1, &lies[i].later, &m);
        /* the overlap is only seen when the count is complete */
        ck_assert_msg(rc == LCM_FRAG_BAD, "%s: %d", lies[i].what, rc);
    }
    /* Fragment 0 itself lying. */
    lcm_frag_piece_t bad0[] = {
        piece(6, 0, 0, 0, 2, msg, 0),                    /* size 0 */
        piece(6, sizeof msg + 1, 0, 0, 2, msg, 1000),    /* longer than the longest */
        piece(6, 2000, 0, 0, 0, msg, 1000),              /* no fragments */
        piece(6, 2000, 0, 0, LCM_FRAG_MAX_FRAGMENTS + 1, msg, 1000),
        piece(6, 2000, 8, 0, 2, msg, 1000),              /* fragment 0 not at 0 */
        piece(6, 500, 0, 0, 2, msg, 1000),               /* carries more than the size */
    };
    for (size_t i = 0; i < sizeof bad0 / sizeof bad0[0]; i++)
        ck_assert_msg(lcm_frag_add(f, 7, 1, &bad0[i], &m) == LCM_FRAG_BAD, "fragment 0 lie %zu", i);
    /* A duplicate fragment. */
    lcm_frag_piece_t p0 = cut(8, 3000, 0), p1 = cut(8, 3000, 1);
    ck_assert_int_eq(lcm_frag_add(f, 7, 1, &p0, &m), LCM_FRAG_PENDING);
    ck_assert_int_eq(lcm_frag_add(f, 7, -1, &p1, &m), LCM_FRAG_PENDING);
    ck_assert_int_eq(lcm_frag_add(f, 7, -1, &p1, &m), LCM_FRAG_BAD);
    lcm_frag_stats_t st;
    lcm_frag_stats(f, &st);
    ck_assert_uint_eq(st.bad, 6 + 6 + 1);
    ck_assert_uint_eq(st.completed, 0);
    ck_assert_uint_eq(st.abandoned, 6 + 1); /* the messages begun and refused */
    /* Still the sender's honest message comes back whole. */
    for (uint16_t k = 0; k < 3; k++) {
        lcm_frag_piece_t p = cut(9, 3000, k);
        ck_assert_int_eq(lcm_frag_add(f, 7, k == 0 ? 1 : -1, &p, &m),
                         k == 2 ? LCM_FRAG_DONE : LCM_FRAG_PENDING);
    }
    ck_assert_int_eq(memcmp(m.data, msg, 3000), 0);
    lcm_frag_destroy(f);
}
END_TEST

/* A sender's next message (a new sequence number, or a fragment 0 of a
 * channel nobody follows) ends its unfinished one: counted, never handed
 * over, and the new one is not mixed with the old. */
START_TEST(a_senders_next_message_ends_its_unfinished_one)
{
    fill();
    lcm_frag_t *f = lcm_frag_create(sizeof msg, 4);
    lcm_frag_msg_t m;
    lcm_frag_piece_t p = cut(1, 3000, 0);
    ck_assert_int_eq(lcm_frag_add(f, 7, 1, &p, &m), LCM_FRAG_PENDING);
    p = cut(2, 3000, 1); /* seq 2: message 1 is over */
    ck_assert_int_eq(lcm_frag_add(f, 7, -1, &p, &m), LCM_FRAG_IGNORED);
    p = cut(1, 3000, 1);
    ck_assert_int_eq(lcm_frag_add(f, 7, -1, &p, &m), LCM_FRAG_IGNORED);
    p = cut(3, 3000, 0);
    ck_assert_int_eq(lcm_frag_add(f, 7, 1, &p, &m), LCM_FRAG_PENDING);
    p = cut(4, 3000, 0);
    ck_assert_int_eq(lcm_frag_add(f, 7, -1, &p, &m), LCM_FRAG_IGNORED); /* another channel's */
    p = cut(3, 3000, 1);
    ck_assert_int_eq(lcm_frag_add(f, 7, -1, &p, &m), LCM_FRAG_IGNORED);
    expect_counts(f, 2, 0, 2, 0);
    lcm_frag_destroy(f);
}
END_TEST

/* More senders than slots: the one touched longest ago gives way; the
 * others complete. Each sender's message is its own. */
START_TEST(more_senders_than_slots)
{
    fill();
    lcm_frag_t *f = lcm_frag_create(sizeof msg, 2);
    lcm_frag_msg_t m;
    lcm_frag_piece_t p = cut(1, 2000, 0);
    ck_assert_int_eq(lcm_frag_add(f, 100, 0, &p, &m), LCM_FRAG_PENDING);
    ck_assert_int_eq(lcm_frag_add(f, 200, 1, &p, &m), LCM_FRAG_PENDING);
    ck_assert_int_eq(lcm_frag_add(f, 300, 2, &p, &m), LCM_FRAG_PENDING); /* 100 gives way */
    lcm_frag_piece_t last = cut(1, 2000, 1);
    ck_assert_int_eq(lcm_frag_add(f, 100, -1, &last, &m), LCM_FRAG_IGNORED);
    ck_assert_int_eq(lcm_frag_add(f, 300, -1, &last, &m), LCM_FRAG_DONE);
    ck_assert_int_eq(m.tag, 2);
    ck_assert_int_eq(lcm_frag_add(f, 200, -1, &last, &m), LCM_FRAG_DONE);
    ck_assert_int_eq(m.tag, 1);
    ck_assert_int_eq(memcmp(m.data, msg, 2000), 0);
    expect_counts(f, 3, 2, 1, 0);
    lcm_frag_destroy(f);
}
END_TEST

START_TEST(create_refuses_bad_limits)
{
    ck_assert_ptr_null(lcm_frag_create(0, 4));
    ck_assert_ptr_null(lcm_frag_create(1000, 0));
    ck_assert_ptr_null(lcm_frag_create(1000, 65));
    ck_assert_ptr_null(lcm_frag_create((size_t)65 * 1024 * 1024, 4));
    lcm_frag_destroy(NULL);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("lcm_frag");
    TCase *tc = tcase_create("reassembly");
    tcase_add_test(tc, parse_reads_the_header_and_the_name);
    tcase_add_test(tc, a_message_comes_back_whole_in_any_order_after_fragment_0);
    tcase_add_test(tc, fragments_without_their_fragment_0_are_ignored);
    tcase_add_test(tc, lies_about_sizes_numbers_and_counts_are_refused);
    tcase_add_test(tc, a_senders_next_message_ends_its_unfinished_one);
    tcase_add_test(tc, more_senders_than_slots);
    tcase_add_test(tc, create_refuses_bad_limits);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
