/* Check suite of server/auth: signing, raw-bytes verification, every
 * rejection reason, replay state, key files and the tars-keygen CLI. */
#include "auth.h"
#include "proc_util.h"

#include <check.h>
#include <errno.h>
#include <fcntl.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define NOW0 1765670400000000LL /* the fake wall clock, µs */

static int64_t g_now = NOW0;
static int64_t fake_clock(void *ctx)
{
    (void)ctx;
    return g_now;
}

static auth_key_t test_key(int32_t id, uint8_t fill)
{
    auth_key_t k;
    k.id = id;
    for (int i = 0; i < AUTH_KEY_BYTES; i++)
        k.bytes[i] = (uint8_t)(fill + i);
    return k;
}

/* A small plan message; arrays owned by the fixture statics. */
static double g_t[3] = {0.0, 1.0, 2.5};
static double g_q[3][6] = {
    {0, 0, 0, 0, 0, 0}, {0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, {1, -1, 0.5, 0, 0, 2}};
static double *g_rows[3] = {g_q[0], g_q[1], g_q[2]};
static double g_grip[3] = {1.0, 0.5, 0.0};

static tars_plan_t make_plan(const char *sender, int64_t counter, int64_t utime)
{
    tars_plan_t m;
    memset(&m, 0, sizeof m);
    m.counter = counter;
    m.sign_utime = utime;
    m.sender = (char *)sender;
    m.plan_id = 42;
    m.robot = "puma560";
    m.num_joints = 6;
    m.num_points = 3;
    m.t = g_t;
    m.q = g_rows;
    m.gripper = g_grip;
    return m;
}

static tars_command_t make_command(const char *sender, int64_t counter, int64_t utime)
{
    tars_command_t c;
    memset(&c, 0, sizeof c);
    c.counter = counter;
    c.sign_utime = utime;
    c.sender = (char *)sender;
    c.command = TARS_COMMAND_T_STOP;
    c.plan_id = 42;
    return c;
}

/* Signs and encodes; returns the length, buffer malloc'ed. */
static int signed_plan(const auth_key_t *k, const char *channel, const char *sender,
                       int64_t counter, int64_t utime, uint8_t **out)
{
    tars_plan_t m = make_plan(sender, counter, utime);
    ck_assert_int_eq(auth_sign_plan(k, channel, &m), 0);
    int n = tars_plan_t_encoded_size(&m);
    *out = malloc((size_t)n);
    ck_assert_int_eq(tars_plan_t_encode(*out, 0, n, &m), n);
    return n;
}

static int signed_command(const auth_key_t *k, const char *channel, const char *sender,
                          int64_t counter, int64_t utime, uint8_t **out)
{
    tars_command_t c = make_command(sender, counter, utime);
    ck_assert_int_eq(auth_sign_command(k, channel, &c), 0);
    int n = tars_command_t_encoded_size(&c);
    *out = malloc((size_t)n);
    ck_assert_int_eq(tars_command_t_encode(*out, 0, n, &c), n);
    return n;
}

static auth_verifier_t *make_verifier(void)
{
    g_now = NOW0;
    auth_config_t cfg = {.window_us = 5000000, .now_utime = fake_clock};
    auth_verifier_t *v = auth_verifier_create(&cfg);
    ck_assert_ptr_nonnull(v);
    auth_key_t k = test_key(1, 0x10);
    ck_assert_int_eq(auth_verifier_add_key(v, &k), 0);
    ck_assert_int_eq(auth_verifier_add_channel(v, "TARS_PLAN", auth_fingerprint_plan()), 0);
    ck_assert_int_eq(auth_verifier_add_channel(v, "TARS_COMMAND", auth_fingerprint_command()), 0);
    return v;
}

START_TEST(plan_round_trip)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    int n = signed_plan(&k, "TARS_PLAN", "op1", 100, NOW0, &b);
    auth_result_t why;
    tars_plan_t out;
    ck_assert_int_eq(auth_open_plan(v, "TARS_PLAN", b, (size_t)n, &out, &why), AUTH_OK);
    ck_assert_str_eq(out.robot, "puma560");
    ck_assert_int_eq(out.num_points, 3);
    ck_assert_double_eq(out.q[2][5], 2.0);
    ck_assert_str_eq(why.sender, "op1");
    ck_assert_int_eq(why.counter, 100);
    tars_plan_t_decode_cleanup(&out);
    uint64_t counts[AUTH_NUM_CODES];
    auth_verifier_counts(v, counts);
    ck_assert_uint_eq(counts[AUTH_OK], 1);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

START_TEST(command_round_trip)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    int n = signed_command(&k, "TARS_COMMAND", "op1", 5, NOW0, &b);
    auth_result_t why;
    tars_command_t out;
    ck_assert_int_eq(auth_open_command(v, "TARS_COMMAND", b, (size_t)n, &out, &why), AUTH_OK);
    ck_assert_int_eq(out.command, TARS_COMMAND_T_STOP);
    ck_assert_int_eq(out.plan_id, 42);
    tars_command_t_decode_cleanup(&out);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

/* The MAC follows docs/protocol.md literally, computed here independently
 * of the library: HMAC(key, channel NUL encoding-with-zero-mac). */
START_TEST(mac_matches_protocol_doc)
{
    auth_key_t k = test_key(3, 0x77);
    tars_command_t c = make_command("op1", 9, NOW0);
    ck_assert_int_eq(auth_sign_command(&k, "TARS_COMMAND", &c), 0);
    ck_assert_int_eq(c.key_id, 3);
    uint8_t mac[32];
    memcpy(mac, c.mac, 32);
    memset(c.mac, 0, 32);
    int n = tars_command_t_encoded_size(&c);
    const char ch[] = "TARS_COMMAND";
    uint8_t *msg = malloc(sizeof ch + (size_t)n);
    memcpy(msg, ch, sizeof ch); /* includes the NUL */
    tars_command_t_encode(msg + sizeof ch, 0, n, &c);
    uint8_t want[32];
    crypto_auth_hmacsha256(want, msg, sizeof ch + (size_t)n, k.bytes);
    ck_assert_mem_eq(mac, want, 32);
    free(msg);
}
END_TEST

/* Every single-byte change anywhere is rejected, and none of the rejected
 * messages moved the replay state: the original still verifies after. */
START_TEST(every_byte_flip_rejected)
{
    const int types[2] = {0, 1};
    for (int ti = 0; ti < 2; ti++) {
        auth_verifier_t *v = make_verifier();
        auth_key_t k = test_key(1, 0x10);
        uint8_t *b;
        const char *ch = types[ti] ? "TARS_COMMAND" : "TARS_PLAN";
        int n = types[ti] ? signed_command(&k, ch, "op1", 100, NOW0, &b)
                          : signed_plan(&k, ch, "op1", 100, NOW0, &b);
        for (int i = 0; i < n; i++) {
            for (int bit = 0; bit < 8; bit++) {
                b[i] ^= (uint8_t)(1u << bit);
                auth_result_t why;
                auth_code_t c = auth_verify_raw(v, ch, b, (size_t)n, &why);
                if (c == AUTH_OK)
                    ck_abort_msg("%s: flipping bit %d of byte %d was accepted", ch, bit, i);
                b[i] ^= (uint8_t)(1u << bit);
            }
        }
        auth_result_t why;
        ck_assert_int_eq(auth_verify_raw(v, ch, b, (size_t)n, &why), AUTH_OK);
        free(b);
        auth_verifier_destroy(v);
    }
}
END_TEST

START_TEST(unknown_key)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(2, 0x10); /* same bytes, other id */
    uint8_t *b;
    int n = signed_plan(&k, "TARS_PLAN", "op1", 1, NOW0, &b);
    auth_result_t why;
    ck_assert_int_eq(auth_verify_raw(v, "TARS_PLAN", b, (size_t)n, &why), AUTH_UNKNOWN_KEY);
    ck_assert_ptr_nonnull(strstr(why.reason, "UNKNOWN_KEY"));
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

START_TEST(wrong_key_bytes_is_bad_mac)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x11);
    uint8_t *b;
    int n = signed_plan(&k, "TARS_PLAN", "op1", 1, NOW0, &b);
    auth_result_t why;
    ck_assert_int_eq(auth_verify_raw(v, "TARS_PLAN", b, (size_t)n, &why), AUTH_BAD_MAC);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

START_TEST(replay_equal_and_lower_counter)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    auth_result_t why;
    int n = signed_command(&k, "TARS_COMMAND", "op1", 100, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_OK);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_REPLAY);
    ck_assert_ptr_nonnull(strstr(why.reason, "counter 100 <= last accepted 100"));
    free(b);
    n = signed_command(&k, "TARS_COMMAND", "op1", 99, NOW0 + 1, &b); /* new time, old counter */
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_REPLAY);
    free(b);
    n = signed_command(&k, "TARS_COMMAND", "op1", 101, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_OK);
    free(b);
    /* counters are per sender: another client may use any counter */
    n = signed_command(&k, "TARS_COMMAND", "op2", 5, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_OK);
    free(b);
    /* Each channel has its own sequence: the server reads TARS_COMMAND off
     * its own socket, so a HEARTBEAT signed after a plan can overtake it
     * (issue 14); a plan whose counter is below that command's is new... */
    n = signed_plan(&k, "TARS_PLAN", "op2", 4, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_PLAN", b, (size_t)n, &why), AUTH_OK);
    /* ... and its replay is refused, naming the channel */
    ck_assert_int_eq(auth_verify_raw(v, "TARS_PLAN", b, (size_t)n, &why), AUTH_REPLAY);
    ck_assert_ptr_nonnull(strstr(why.reason, "counter 4 <= last accepted 4 on TARS_PLAN"));
    free(b);
    /* the command sequence is unchanged by it */
    n = signed_command(&k, "TARS_COMMAND", "op2", 5, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_REPLAY);
    free(b);
    uint64_t counts[AUTH_NUM_CODES];
    auth_verifier_counts(v, counts);
    ck_assert_uint_eq(counts[AUTH_REPLAY], 4);
    ck_assert_uint_eq(counts[AUTH_OK], 4);
    auth_verifier_destroy(v);
}
END_TEST

START_TEST(stale_and_future)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    auth_result_t why;
    g_now = NOW0 + 20000000; /* 20 s into the session */
    int n = signed_command(&k, "TARS_COMMAND", "op1", 1, g_now - 5000001, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_STALE);
    ck_assert_ptr_nonnull(strstr(why.reason, "ago"));
    free(b);
    n = signed_command(&k, "TARS_COMMAND", "op1", 2, g_now + 5000001, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_STALE);
    ck_assert_ptr_nonnull(strstr(why.reason, "future"));
    free(b);
    /* exactly at the window edges: accepted */
    n = signed_command(&k, "TARS_COMMAND", "op1", 3, g_now - 5000000, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_OK);
    free(b);
    n = signed_command(&k, "TARS_COMMAND", "op1", 4, g_now + 5000000, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_OK);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

/* A message captured just before a server restart is inside the time
 * window but from before the new session: STALE, not accepted. */
START_TEST(signed_before_session)
{
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    int n = signed_command(&k, "TARS_COMMAND", "op1", 1, NOW0 - 1000, &b);
    auth_verifier_t *v = make_verifier(); /* session starts at NOW0 */
    auth_result_t why;
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_STALE);
    ck_assert_ptr_nonnull(strstr(why.reason, "before this server session"));
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

START_TEST(republished_on_other_channel)
{
    auth_verifier_t *v = make_verifier();
    ck_assert_int_eq(auth_verifier_add_channel(v, "TARS_PLAN_SIM", auth_fingerprint_plan()), 0);
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    auth_result_t why;
    int n = signed_plan(&k, "TARS_PLAN_SIM", "op1", 1, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_PLAN", b, (size_t)n, &why), AUTH_WRONG_CHANNEL);
    ck_assert_ptr_nonnull(strstr(why.reason, "signed for channel TARS_PLAN_SIM"));
    /* a channel the server does not listen to */
    ck_assert_int_eq(auth_verify_raw(v, "OTHER", b, (size_t)n, &why), AUTH_WRONG_CHANNEL);
    /* signed for a channel the server does not know: a plain MAC failure */
    free(b);
    n = signed_plan(&k, "SOMEWHERE", "op1", 2, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_PLAN", b, (size_t)n, &why), AUTH_BAD_MAC);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

START_TEST(plan_bytes_on_command_channel)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    auth_result_t why;
    int n = signed_plan(&k, "TARS_COMMAND", "op1", 1, NOW0, &b); /* even signed for it */
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_WRONG_CHANNEL);
    ck_assert_ptr_nonnull(strstr(why.reason, "a plan_t message"));
    free(b);
    n = signed_command(&k, "TARS_PLAN", "op1", 2, NOW0, &b);
    tars_plan_t out;
    ck_assert_int_eq(auth_open_plan(v, "TARS_PLAN", b, (size_t)n, &out, &why), AUTH_WRONG_CHANNEL);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

START_TEST(truncated_every_length)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    int n = signed_plan(&k, "TARS_PLAN", "op1", 1, NOW0, &b);
    const int header_end = 8 + 4 + 8 + 8 + 4 + 4 /* "op1\0" */ + 32;
    for (int len = 0; len < n; len++) {
        /* an exact-size copy, so a read past len is an ASan/valgrind error */
        uint8_t *c = malloc(len ? (size_t)len : 1);
        memcpy(c, b, (size_t)len);
        auth_result_t why;
        tars_plan_t out;
        auth_code_t code = auth_open_plan(v, "TARS_PLAN", c, (size_t)len, &out, &why);
        if (code == AUTH_OK)
            ck_abort_msg("truncated to %d of %d bytes: accepted", len, n);
        if (len < header_end && code != AUTH_MALFORMED)
            ck_abort_msg("truncated to %d bytes (inside the header): %s", len, why.reason);
        if (len >= header_end && code != AUTH_BAD_MAC)
            ck_abort_msg("truncated to %d bytes (inside the payload): %s", len, why.reason);
        free(c);
    }
    /* one extra byte is tampering too */
    uint8_t *longer = malloc((size_t)n + 1);
    memcpy(longer, b, (size_t)n);
    longer[n] = 0;
    auth_result_t why;
    ck_assert_int_eq(auth_verify_raw(v, "TARS_PLAN", longer, (size_t)n + 1, &why), AUTH_BAD_MAC);
    free(longer);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_PLAN", b, (size_t)n, &why), AUTH_OK);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

/* A key holder's malformed payload (sizes the generated decoder would trust)
 * is MALFORMED after the MAC, never a crash. */
START_TEST(signed_but_malformed_payload)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x10);
    tars_plan_t m = make_plan("op1", 1, NOW0);
    ck_assert_int_eq(auth_sign_plan(&k, "TARS_PLAN", &m), 0);
    int n = tars_plan_t_encoded_size(&m);
    uint8_t *b = malloc((size_t)n);
    tars_plan_t_encode(b, 0, n, &m);
    /* num_points (after plan_id and robot "puma560") := -1, then re-sign */
    size_t off = 8 + 4 + 8 + 8 + 4 + 4 + 32 + 8 + 4 + 8 + 1;
    b[off] = b[off + 1] = b[off + 2] = b[off + 3] = 0xff;
    memset(b + 36, 0, 32);
    uint8_t *msg = malloc(10 + (size_t)n);
    memcpy(msg, "TARS_PLAN", 10);
    memcpy(msg + 10, b, (size_t)n);
    crypto_auth_hmacsha256(b + 36, msg, 10 + (size_t)n, k.bytes);
    auth_result_t why;
    tars_plan_t out;
    ck_assert_int_eq(auth_open_plan(v, "TARS_PLAN", b, (size_t)n, &out, &why), AUTH_MALFORMED);
    ck_assert_ptr_nonnull(strstr(why.reason, "out of range"));
    free(msg);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

/* Re-signs b (sender "op1": the MAC sits at bytes 36..67) over its first n
 * bytes, as a key holder with a buggy encoder would. */
static void resign(const auth_key_t *k, const char *channel, uint8_t *b, size_t n)
{
    size_t c = strlen(channel) + 1;
    uint8_t *msg = malloc(c + n);
    ck_assert_ptr_nonnull(msg);
    memset(b + 36, 0, 32);
    memcpy(msg, channel, c);
    memcpy(msg + c, b, n);
    crypto_auth_hmacsha256(b + 36, msg, c + n, k->bytes);
    free(msg);
}

/* Every payload check of docs/safety.md ("Verification"), each on a message
 * its key holder signed: MALFORMED, never decoded. Offsets for sender "op1",
 * robot "puma560", 3 waypoints: num_joints at 88, num_points at 89. */
START_TEST(signed_payload_checks_each)
{
    auth_key_t k = test_key(1, 0x10);
    enum { NJ = 88, NP = 89 };
    for (int variant = 0; variant < 7; variant++) {
        auth_verifier_t *v = make_verifier();
        tars_plan_t m = make_plan("op1", 10 + variant, NOW0);
        ck_assert_int_eq(auth_sign_plan(&k, "TARS_PLAN", &m), 0);
        int n = tars_plan_t_encoded_size(&m);
        uint8_t *b = calloc(1, (size_t)n + 16);
        ck_assert_ptr_nonnull(b);
        tars_plan_t_encode(b, 0, n, &m);
        ck_assert_uint_eq(b[NJ], 6);
        size_t len = (size_t)n;
        const char *what = "";
        switch (variant) {
        case 0: /* num_points over the limit (10000) */
            b[NP] = 0, b[NP + 1] = 0, b[NP + 2] = 0x27, b[NP + 3] = 0x11; /* 10001 */
            what = "num_points 10001";
            break;
        case 1: /* a negative num_joints */
            b[NJ] = 0xff;
            what = "num_joints -1";
            break;
        case 2: /* robot string without its NUL */
            b[87] = 'X';
            what = "robot without NUL";
            break;
        case 3: /* arrays do not fill the message: 8 bytes too many */
            len += 8;
            what = "8 bytes after the arrays";
            break;
        case 4: /* ... or 8 bytes too few */
            len -= 8;
            what = "8 bytes short";
            break;
        case 5: /* num_points claims fewer than the arrays hold */
            b[NP + 3] = 2;
            what = "num_points 2 for 3 waypoints";
            break;
        case 6: /* the sender string without its NUL (header) */
            b[35] = '!';
            what = "sender without NUL";
            break;
        }
        resign(&k, "TARS_PLAN", b, len);
        auth_result_t why;
        tars_plan_t out;
        auth_code_t c = auth_open_plan(v, "TARS_PLAN", b, len, &out, &why);
        if (c == AUTH_OK)
            tars_plan_t_decode_cleanup(&out);
        ck_assert_msg(c == AUTH_MALFORMED, "%s: %s (%s)", what, auth_code_name(c), why.reason);
        free(b);
        auth_verifier_destroy(v);
    }
    /* A non-printable or spaced sender, on a command: MALFORMED before any
     * key is looked up (the sender goes into log lines). */
    for (int variant = 0; variant < 2; variant++) {
        auth_verifier_t *v = make_verifier();
        uint8_t *b;
        int n = signed_command(&k, "TARS_COMMAND", "op1", 50, NOW0, &b);
        b[34] = variant ? ' ' : 0x01; /* "op1" -> "o\x01" / "o " */
        resign(&k, "TARS_COMMAND", b, (size_t)n);
        auth_result_t why;
        tars_command_t out;
        auth_code_t c = auth_open_command(v, "TARS_COMMAND", b, (size_t)n, &out, &why);
        if (c == AUTH_OK)
            tars_command_t_decode_cleanup(&out);
        ck_assert_msg(c == AUTH_MALFORMED, "sender variant %d: %s (%s)", variant, auth_code_name(c),
                      why.reason);
        free(b);
        auth_verifier_destroy(v);
    }
}
END_TEST

START_TEST(sign_refuses_bad_sender)
{
    auth_key_t k = test_key(1, 0x10);
    tars_command_t c = make_command("", 1, NOW0);
    ck_assert_int_eq(auth_sign_command(&k, "TARS_COMMAND", &c), -EINVAL);
    c.sender = "has space";
    ck_assert_int_eq(auth_sign_command(&k, "TARS_COMMAND", &c), -EINVAL);
    c.sender = NULL;
    ck_assert_int_eq(auth_sign_command(&k, "TARS_COMMAND", &c), -EINVAL);
}
END_TEST

START_TEST(stamp_strictly_increasing)
{
    auth_clock_t clk = {0};
    int64_t last = 0, c, u;
    for (int i = 0; i < 1000; i++) {
        auth_stamp(&clk, &c, &u);
        ck_assert_int_gt(c, last);
        last = c;
    }
    /* a client restarted later starts above: the counter follows the wall clock */
    ck_assert_int_ge(c, u);
    ck_assert_int_gt(u, 1700000000000000LL);
}
END_TEST

START_TEST(log_limiter)
{
    auth_log_limiter_t l;
    auth_log_limiter_init(&l, 3);
    auth_result_t r = {.code = AUTH_BAD_MAC};
    snprintf(r.reason, sizeof r.reason, "BAD_MAC on TARS_PLAN: x");
    char line[512];
    int printed = 0;
    for (int i = 0; i < 10; i++)
        printed += auth_log_allow(&l, &r, 1000000 + i, line, sizeof line);
    ck_assert_int_eq(printed, 3);
    /* another reason has its own budget */
    auth_result_t s = {.code = AUTH_REPLAY};
    ck_assert(auth_log_allow(&l, &s, 1000010, line, sizeof line));
    /* next second: printed again, with the count of what was dropped */
    ck_assert(auth_log_allow(&l, &r, 2000000, line, sizeof line));
    ck_assert_str_eq(line, "auth: BAD_MAC on TARS_PLAN: x (7 similar suppressed)");
    ck_assert(auth_log_allow(&l, &r, 2000001, line, sizeof line));
    ck_assert_str_eq(line, "auth: BAD_MAC on TARS_PLAN: x");
}
END_TEST

START_TEST(sender_table_full)
{
    auth_verifier_t *v = make_verifier();
    auth_key_t k = test_key(1, 0x10);
    uint8_t *b;
    auth_result_t why;
    char name[16];
    for (int i = 0; i < AUTH_MAX_SENDERS; i++) {
        snprintf(name, sizeof name, "op%d", i);
        int n = signed_command(&k, "TARS_COMMAND", name, 1, NOW0, &b);
        ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_OK);
        free(b);
    }
    int n = signed_command(&k, "TARS_COMMAND", "late", 1, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_TOO_MANY_SENDERS);
    free(b);
    /* once the others' messages are all outside the window, their slots are reused,
     * and their old messages stay rejected (STALE) */
    g_now = NOW0 + 6000000;
    n = signed_command(&k, "TARS_COMMAND", "late", 2, g_now, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_OK);
    free(b);
    n = signed_command(&k, "TARS_COMMAND", "op0", 1, NOW0, &b);
    ck_assert_int_eq(auth_verify_raw(v, "TARS_COMMAND", b, (size_t)n, &why), AUTH_STALE);
    free(b);
    auth_verifier_destroy(v);
}
END_TEST

/* --- key files --- */

static char g_dir[64];

static void dir_setup(void)
{
    snprintf(g_dir, sizeof g_dir, "/tmp/test_auth.XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(g_dir));
}

static void dir_teardown(void)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "test_auth: could not remove %s\n", g_dir);
}

static void write_file(const char *path, const char *text, mode_t mode)
{
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fputs(text, f);
    fclose(f);
    ck_assert_int_eq(chmod(path, mode), 0);
}

#define GOOD_KEY "id 7\nkey 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n"

START_TEST(key_load_ok)
{
    char p[128];
    snprintf(p, sizeof p, "%s/key", g_dir);
    write_file(p, "# comment\n\n" GOOD_KEY, 0600);
    auth_key_t k;
    char err[512];
    ck_assert_int_eq(tars_key_load(p, &k, err, sizeof err), 0);
    ck_assert_int_eq(k.id, 7);
    ck_assert_uint_eq(k.bytes[0], 0);
    ck_assert_uint_eq(k.bytes[31], 0x1f);
    write_file(p, GOOD_KEY, 0400); /* read-only for the owner is fine */
    ck_assert_int_eq(tars_key_load(p, &k, err, sizeof err), 0);
}
END_TEST

START_TEST(key_load_refuses_modes)
{
    char p[128];
    snprintf(p, sizeof p, "%s/key", g_dir);
    const mode_t bad[] = {0644, 0640, 0604, 0620, 0602, 0660};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_file(p, GOOD_KEY, bad[i]);
        auth_key_t k;
        char err[512], hint[256];
        ck_assert_int_eq(tars_key_load(p, &k, err, sizeof err), -EPERM);
        snprintf(hint, sizeof hint, "chmod 600 %s", p);
        if (!strstr(err, hint) || !strstr(err, p))
            ck_abort_msg("mode %04o: error lacks the file or the hint: %s", (unsigned)bad[i], err);
    }
}
END_TEST

START_TEST(key_load_refuses_content)
{
    static const char *const bad[] = {
        "",
        "id 7\n",
        "key 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n",
        "id 7\nkey 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e\n", /* 31 B */
        "id 7\nkey 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f00\n",
        "id 7\nkey 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1g\n",
        "id x\nkey 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n",
        "id 7\nid 8\nkey 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n",
        GOOD_KEY "extra line\n",
    };
    char p[128];
    snprintf(p, sizeof p, "%s/key", g_dir);
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_file(p, bad[i], 0600);
        auth_key_t k;
        char err[512] = "";
        if (tars_key_load(p, &k, err, sizeof err) != -EINVAL || !strstr(err, p))
            ck_abort_msg("content %zu not refused with the file named: '%s'", i, err);
    }
    /* 32 raw bytes are not the format either */
    int fd = open(p, O_WRONLY | O_TRUNC);
    uint8_t raw[32] = {0};
    ck_assert_int_eq(write(fd, raw, sizeof raw), 32);
    close(fd);
    auth_key_t k;
    char err[512];
    ck_assert_int_eq(tars_key_load(p, &k, err, sizeof err), -EINVAL);
}
END_TEST

/* A key file is a small regular file: 4 KiB passes, 4097 bytes, a FIFO
 * (which must not block the server at start) and a directory do not. */
START_TEST(key_load_refuses_big_fifo_and_directory)
{
    char p[128], err[512];
    auth_key_t k;
    snprintf(p, sizeof p, "%s/key", g_dir);
    char text[4200];
    size_t key_len = strlen(GOOD_KEY);
    for (int size = 4096; size <= 4097; size++) {
        /* GOOD_KEY, then '#' comment lines up to exactly `size` bytes */
        memset(text, '#', sizeof text);
        memcpy(text, GOOD_KEY, key_len);
        for (int i = (int)key_len + 63; i < size; i += 64)
            text[i] = '\n';
        text[size - 1] = '\n';
        text[size] = '\0';
        write_file(p, text, 0600);
        struct stat st;
        ck_assert_int_eq(stat(p, &st), 0);
        ck_assert_int_eq(st.st_size, size);
        int rc = tars_key_load(p, &k, err, sizeof err);
        if (size == 4096) {
            ck_assert_msg(rc == 0, "4096 bytes: %s", err);
        } else {
            ck_assert_int_eq(rc, -EINVAL);
            ck_assert_msg(strstr(err, "too large") && strstr(err, p), "%s", err);
        }
    }
    char fifo[128], dirp[128];
    snprintf(fifo, sizeof fifo, "%s/fifo", g_dir);
    ck_assert_int_eq(mkfifo(fifo, 0600), 0);
    ck_assert_int_eq(tars_key_load(fifo, &k, err, sizeof err), -EINVAL);
    ck_assert_msg(strstr(err, "not a regular file") && strstr(err, fifo), "%s", err);
    snprintf(dirp, sizeof dirp, "%s/dir", g_dir);
    ck_assert_int_eq(mkdir(dirp, 0700), 0);
    ck_assert_int_eq(tars_key_load(dirp, &k, err, sizeof err), -EINVAL);
    ck_assert_msg(strstr(err, "not a regular file") && strstr(err, dirp), "%s", err);
}
END_TEST

START_TEST(key_load_missing_and_owner)
{
    char p[128];
    snprintf(p, sizeof p, "%s/nope", g_dir);
    auth_key_t k;
    char err[512];
    ck_assert_int_eq(tars_key_load(p, &k, err, sizeof err), -ENOENT);
    ck_assert_ptr_nonnull(strstr(err, p));
    snprintf(p, sizeof p, "%s/key", g_dir);
    write_file(p, GOOD_KEY, 0600);
    if (geteuid() == 0) { /* only root can give a file away */
        ck_assert_int_eq(chown(p, 65534, 65534), 0);
        ck_assert_int_eq(tars_key_load(p, &k, err, sizeof err), -EPERM);
        ck_assert_ptr_nonnull(strstr(err, "owned by uid 65534"));
    }
    /* a symlink to a good key is refused: the checks must be about the file read */
    char l[128];
    snprintf(l, sizeof l, "%s/link", g_dir);
    ck_assert_int_eq(symlink(p, l), 0);
    ck_assert_int_lt(tars_key_load(l, &k, err, sizeof err), 0);
}
END_TEST

START_TEST(key_save_load_round_trip)
{
    char p[128];
    snprintf(p, sizeof p, "%s/k2", g_dir);
    auth_key_t k, back;
    ck_assert_int_eq(tars_key_generate(12, &k), 0);
    char err[512];
    ck_assert_int_eq(tars_key_save(p, &k, false, err, sizeof err), 0);
    struct stat st;
    ck_assert_int_eq(stat(p, &st), 0);
    ck_assert_uint_eq(st.st_mode & 0777, 0600);
    ck_assert_int_eq(tars_key_load(p, &back, err, sizeof err), 0);
    ck_assert_int_eq(back.id, 12);
    ck_assert_mem_eq(back.bytes, k.bytes, 32);
    ck_assert_int_eq(tars_key_save(p, &k, false, err, sizeof err), -EEXIST);
    ck_assert_int_eq(tars_key_save(p, &k, true, err, sizeof err), 0);
}
END_TEST

static int run_keygen(char *const argv[], char *out, size_t outlen)
{
    test_proc_t pr;
    ck_assert_int_eq(test_proc_start(&pr, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    out[0] = '\0';
    test_proc_wait_line(&pr, "tars-keygen", 10000, out, outlen);
    int rc = test_proc_wait(&pr, 10000);
    if (rc < 0)
        rc = test_proc_stop(&pr, 100);
    return rc;
}

START_TEST(keygen_cli)
{
    char p[128], line[512];
    snprintf(p, sizeof p, "%s/site.key", g_dir);
    char *const gen[] = {TARS_KEYGEN_BIN, "--id", "5", "--out", p, NULL};
    ck_assert_int_eq(run_keygen(gen, line, sizeof line), 0);
    struct stat st;
    ck_assert_int_eq(stat(p, &st), 0);
    ck_assert_uint_eq(st.st_mode & 0777, 0600);
    auth_key_t k1, k2;
    char err[512];
    ck_assert_int_eq(tars_key_load(p, &k1, err, sizeof err), 0);
    ck_assert_int_eq(k1.id, 5);
    /* refuses to overwrite; the key is unchanged */
    ck_assert_int_eq(run_keygen(gen, line, sizeof line), 1);
    ck_assert_ptr_nonnull(strstr(line, "refusing to overwrite"));
    ck_assert_int_eq(tars_key_load(p, &k2, err, sizeof err), 0);
    ck_assert_mem_eq(k1.bytes, k2.bytes, 32);
    /* --force replaces it with a new random key */
    char *const force[] = {TARS_KEYGEN_BIN, "--force", "--out", p, NULL};
    ck_assert_int_eq(run_keygen(force, line, sizeof line), 0);
    ck_assert_int_eq(tars_key_load(p, &k2, err, sizeof err), 0);
    ck_assert_int_eq(k2.id, 1);
    ck_assert(memcmp(k1.bytes, k2.bytes, 32) != 0);
    /* usage errors */
    char *const noout[] = {TARS_KEYGEN_BIN, NULL};
    ck_assert_int_eq(run_keygen(noout, line, sizeof line), 2);
    char *const badid[] = {TARS_KEYGEN_BIN, "--id", "-3", "--out", p, NULL};
    ck_assert_int_eq(run_keygen(badid, line, sizeof line), 2);
    char *const help[] = {TARS_KEYGEN_BIN, "--help", NULL};
    test_proc_t pr;
    ck_assert_int_eq(test_proc_start(&pr, help, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_int_eq(test_proc_wait_line(&pr, "usage: tars-keygen", 10000, line, sizeof line), 0);
    ck_assert_int_eq(test_proc_wait(&pr, 10000), 0);
}
END_TEST

static Suite *auth_suite(void)
{
    Suite *s = suite_create("auth");
    TCase *sig = tcase_create("sign_verify");
    tcase_add_test(sig, plan_round_trip);
    tcase_add_test(sig, command_round_trip);
    tcase_add_test(sig, mac_matches_protocol_doc);
    tcase_add_test(sig, sign_refuses_bad_sender);
    tcase_add_test(sig, stamp_strictly_increasing);
    suite_add_tcase(s, sig);

    TCase *rej = tcase_create("rejections");
    tcase_set_timeout(rej, 60);
    tcase_add_test(rej, every_byte_flip_rejected);
    tcase_add_test(rej, unknown_key);
    tcase_add_test(rej, wrong_key_bytes_is_bad_mac);
    tcase_add_test(rej, replay_equal_and_lower_counter);
    tcase_add_test(rej, stale_and_future);
    tcase_add_test(rej, signed_before_session);
    tcase_add_test(rej, republished_on_other_channel);
    tcase_add_test(rej, plan_bytes_on_command_channel);
    tcase_add_test(rej, truncated_every_length);
    tcase_add_test(rej, signed_but_malformed_payload);
    tcase_add_test(rej, signed_payload_checks_each);
    tcase_add_test(rej, sender_table_full);
    tcase_add_test(rej, log_limiter);
    suite_add_tcase(s, rej);

    TCase *keys = tcase_create("key_files");
    tcase_set_timeout(keys, 30);
    tcase_add_checked_fixture(keys, dir_setup, dir_teardown);
    tcase_add_test(keys, key_load_ok);
    tcase_add_test(keys, key_load_refuses_modes);
    tcase_add_test(keys, key_load_refuses_content);
    tcase_add_test(keys, key_load_missing_and_owner);
    tcase_add_test(keys, key_load_refuses_big_fifo_and_directory);
    tcase_add_test(keys, key_save_load_round_trip);
    tcase_add_test(keys, keygen_cli);
    suite_add_tcase(s, keys);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(auth_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
