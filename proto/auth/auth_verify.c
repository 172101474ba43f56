/* Verification of raw received bytes, replay protection, per-code counters
 * and the rate-limited log helper. Order of checks, and why:
 *
 *   channel accepted? -> fingerprint is that channel's type? -> header
 *   well-formed? -> key id known? -> MAC (constant time) -> time window ->
 *   counter above the last accepted one for (key id, sender)
 *
 * Everything before the MAC reads only the fixed header layout; the MAC is
 * checked before any time/counter judgement, so STALE and REPLAY are only
 * ever claimed about authentic messages, and a forged message can never
 * touch the replay table (its size is bounded by authentic senders only).
 */
#include "auth_internal.h"

#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
    bool used;
    int32_t key_id;
    char sender[AUTH_SENDER_MAX + 1];
    /* Per channel: plans and commands arrive on two receive paths that may
     * reorder them (docs/safety.md "Floods"), and a MAC binds its channel,
     * so a message can never be replayed onto another one. */
    int64_t last_counter[AUTH_MAX_CHANNELS];
    bool seen[AUTH_MAX_CHANNELS];
    int64_t max_utime; /* newest sign_utime accepted: decides when the entry may be evicted */
} sender_state_t;

typedef struct {
    char name[64];
    int64_t fingerprint;
} channel_t;

struct auth_verifier {
    auth_config_t cfg;
    int64_t session_start_utime;
    auth_key_t keys[AUTH_MAX_KEYS];
    int num_keys;
    channel_t channels[AUTH_MAX_CHANNELS];
    int num_channels;
    sender_state_t senders[AUTH_MAX_SENDERS];
    uint64_t counts[AUTH_NUM_CODES];
};

static const char *const code_names[AUTH_NUM_CODES] = {
    [AUTH_OK] = "OK",
    [AUTH_MALFORMED] = "MALFORMED",
    [AUTH_WRONG_CHANNEL] = "WRONG_CHANNEL",
    [AUTH_UNKNOWN_KEY] = "UNKNOWN_KEY",
    [AUTH_BAD_MAC] = "BAD_MAC",
    [AUTH_STALE] = "STALE",
    [AUTH_REPLAY] = "REPLAY",
    [AUTH_TOO_MANY_SENDERS] = "TOO_MANY_SENDERS",
};

const char *auth_code_name(auth_code_t code)
{
    return (unsigned)code < AUTH_NUM_CODES ? code_names[code] : "UNKNOWN_CODE";
}

static int64_t real_now_utime(void *ctx)
{
    (void)ctx;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int64_t now_utime(const auth_verifier_t *v)
{
    return v->cfg.now_utime(v->cfg.clock_ctx);
}

auth_verifier_t *auth_verifier_create(const auth_config_t *cfg)
{
    if (sodium_init() < 0)
        return NULL;
    auth_verifier_t *v = calloc(1, sizeof *v);
    if (!v)
        return NULL;
    if (cfg)
        v->cfg = *cfg;
    if (v->cfg.window_us <= 0)
        v->cfg.window_us = AUTH_DEFAULT_WINDOW_US;
    if (!v->cfg.now_utime)
        v->cfg.now_utime = real_now_utime;
    v->session_start_utime = now_utime(v);
    return v;
}

void auth_verifier_destroy(auth_verifier_t *v)
{
    if (!v)
        return;
    sodium_memzero(v->keys, sizeof v->keys);
    free(v);
}

int auth_verifier_add_key(auth_verifier_t *v, const auth_key_t *key)
{
    if (!v || !key)
        return -EINVAL;
    for (int i = 0; i < v->num_keys; i++)
        if (v->keys[i].id == key->id)
            return -EEXIST;
    if (v->num_keys == AUTH_MAX_KEYS)
        return -ENOSPC;
    v->keys[v->num_keys++] = *key;
    return 0;
}

int auth_verifier_add_channel(auth_verifier_t *v, const char *channel, int64_t fingerprint)
{
    if (!v || !channel || !*channel || strlen(channel) >= sizeof v->channels[0].name)
        return -EINVAL;
    for (int i = 0; i < v->num_channels; i++)
        if (strcmp(v->channels[i].name, channel) == 0)
            return -EEXIST;
    if (v->num_channels == AUTH_MAX_CHANNELS)
        return -ENOSPC;
    snprintf(v->channels[v->num_channels].name, sizeof v->channels[0].name, "%s", channel);
    v->channels[v->num_channels++].fingerprint = fingerprint;
    return 0;
}

void auth_verifier_counts(const auth_verifier_t *v, uint64_t counts[AUTH_NUM_CODES])
{
    memcpy(counts, v->counts, sizeof v->counts);
}

static const char *type_name(int64_t fp)
{
    if (fp == auth_fingerprint_plan())
        return "plan_t";
    if (fp == auth_fingerprint_command())
        return "command_t";
    if (fp == auth_fingerprint_teleop())
        return "teleop_t";
    return "unknown type";
}

/* Copies a channel name for log lines: the name comes from the network. */
static void safe_copy(char *dst, size_t n, const char *src)
{
    size_t i = 0;
    for (; src && src[i] && i + 1 < n; i++)
        dst[i] = (src[i] >= 0x20 && src[i] < 0x7f) ? src[i] : '?';
    dst[i] = '\0';
}

static auth_code_t result(auth_result_t *why, auth_code_t code, bool with_header, const char *fmt,
                          ...) __attribute__((format(printf, 4, 5)));

static auth_code_t result(auth_result_t *why, auth_code_t code, bool with_header, const char *fmt,
                          ...)
{
    char detail[128];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    why->code = code;
    if (with_header)
        snprintf(why->reason, sizeof why->reason,
                 "%s on %s from '%s' key %" PRId32 " counter %" PRId64 ": %s", auth_code_name(code),
                 why->channel, why->sender, why->key_id, why->counter, detail);
    else
        snprintf(why->reason, sizeof why->reason, "%s on %s: %s", auth_code_name(code),
                 why->channel, detail);
    return code;
}

static const auth_key_t *find_key(const auth_verifier_t *v, int32_t id)
{
    for (int i = 0; i < v->num_keys; i++)
        if (v->keys[i].id == id)
            return &v->keys[i];
    return NULL;
}

static auth_code_t verify(auth_verifier_t *v, const char *channel, const void *data, size_t len,
                          auth_result_t *why, size_t *header_end)
{
    const uint8_t *b = data;
    memset(why, 0, sizeof *why);
    safe_copy(why->channel, sizeof why->channel, channel ? channel : "(null)");
    if (!channel || (!b && len))
        return result(why, AUTH_MALFORMED, false, "no channel or no data");

    const channel_t *ch = NULL;
    for (int i = 0; i < v->num_channels; i++)
        if (strcmp(v->channels[i].name, channel) == 0)
            ch = &v->channels[i];
    if (!ch)
        return result(why, AUTH_WRONG_CHANNEL, false, "channel not accepted by this server");

    auth_header_t h;
    const char *bad;
    int rc = auth_parse_header(b, len, &h, &bad);
    if (rc < 0 && len < 8)
        return result(why, AUTH_MALFORMED, false, "%zu bytes: %s", len, bad);
    if (h.fingerprint != ch->fingerprint)
        return result(why, AUTH_WRONG_CHANNEL, false,
                      "a %s message (fingerprint %016" PRIx64 ") on a %s channel",
                      type_name(h.fingerprint), (uint64_t)h.fingerprint,
                      type_name(ch->fingerprint));
    if (rc < 0)
        return result(why, AUTH_MALFORMED, false, "%zu bytes: %s", len, bad);
    why->key_id = h.key_id;
    why->counter = h.counter;
    why->sign_utime = h.sign_utime;
    memcpy(why->sender, h.sender, sizeof why->sender);
    *header_end = h.header_end;

    const auth_key_t *key = find_key(v, h.key_id);
    if (!key)
        return result(why, AUTH_UNKNOWN_KEY, true, "no key with this id is loaded");

    uint8_t mac[AUTH_MAC_BYTES];
    auth_compute_mac(key->bytes, channel, b, len, h.mac_offset, mac);
    if (crypto_verify_32(mac, b + h.mac_offset) != 0) {
        /* Name a re-publication when we can: the MAC may be right for another
         * channel of the same type. Costs one HMAC per such channel, only on
         * failure, and the channel table is small and fixed. */
        for (int i = 0; i < v->num_channels; i++) {
            const channel_t *o = &v->channels[i];
            if (o == ch || o->fingerprint != ch->fingerprint)
                continue;
            auth_compute_mac(key->bytes, o->name, b, len, h.mac_offset, mac);
            if (crypto_verify_32(mac, b + h.mac_offset) == 0)
                return result(why, AUTH_WRONG_CHANNEL, true, "signed for channel %s", o->name);
        }
        return result(why, AUTH_BAD_MAC, true,
                      "MAC mismatch (%zu bytes; altered, truncated or "
                      "another key)",
                      len);
    }

    int64_t now = now_utime(v), w = v->cfg.window_us;
    /* Subtractions in int64 could overflow with a hostile (but correctly
     * signed) sign_utime; compare in a form that cannot. */
    if (h.sign_utime < now - w)
        return result(why, AUTH_STALE, true, "signed %.3f s ago (window %.3f s)",
                      ((double)now - (double)h.sign_utime) / 1e6, (double)w / 1e6);
    if (h.sign_utime > now + w)
        return result(why, AUTH_STALE, true, "signed %.3f s in the future (window %.3f s)",
                      ((double)h.sign_utime - (double)now) / 1e6, (double)w / 1e6);
    if (h.sign_utime < v->session_start_utime)
        return result(why, AUTH_STALE, true, "signed %.3f s before this server session started",
                      ((double)v->session_start_utime - (double)h.sign_utime) / 1e6);

    sender_state_t *s = NULL, *free_slot = NULL;
    for (int i = 0; i < AUTH_MAX_SENDERS; i++) {
        sender_state_t *e = &v->senders[i];
        if (e->used && e->key_id == h.key_id && strcmp(e->sender, h.sender) == 0) {
            s = e;
            break;
        }
        /* An entry whose every accepted message is already outside the
         * window may be reused: anything replayed from it is STALE anyway. */
        if (!free_slot && (!e->used || e->max_utime < now - w))
            free_slot = e;
    }
    int ci = (int)(ch - v->channels);
    if (s && s->seen[ci] && h.counter <= s->last_counter[ci])
        return result(why, AUTH_REPLAY, true,
                      "counter %" PRId64 " <= last accepted %" PRId64 " on %s", h.counter,
                      s->last_counter[ci], ch->name);
    if (!s) {
        if (!free_slot)
            return result(why, AUTH_TOO_MANY_SENDERS, true, "%d senders active within the window",
                          AUTH_MAX_SENDERS);
        s = free_slot;
        memset(s, 0, sizeof *s);
        s->used = true;
        s->key_id = h.key_id;
        memcpy(s->sender, h.sender, sizeof s->sender);
        s->max_utime = h.sign_utime;
    }
    s->last_counter[ci] = h.counter;
    s->seen[ci] = true;
    if (h.sign_utime > s->max_utime)
        s->max_utime = h.sign_utime;
    return result(why, AUTH_OK, true, "accepted");
}

auth_code_t auth_verify_raw(auth_verifier_t *v, const char *channel, const void *buf, size_t len,
                            auth_result_t *why)
{
    size_t header_end = 0;
    auth_code_t c = verify(v, channel, buf, len, why, &header_end);
    v->counts[c]++;
    return c;
}

/* Reads one LCM string at *off: length incl. NUL in range, NUL-terminated,
 * no embedded NUL. */
static bool check_string(const uint8_t *b, size_t len, size_t *off, size_t max)
{
    if (len - *off < 4)
        return false;
    int32_t n = (int32_t)auth_be32(b + *off);
    if (n < 1 || (size_t)n > max || len - *off - 4 < (size_t)n)
        return false;
    const uint8_t *s = b + *off + 4;
    if (s[n - 1] != 0 || memchr(s, 0, (size_t)n - 1))
        return false;
    *off += 4 + (size_t)n;
    return true;
}

/* The generated decoders trust the sizes in the bytes (negative counts
 * reach malloc, strings need not end in NUL); a signed message comes from a
 * key holder, but a buggy one must not crash the server. */
static const char *check_plan_layout(const uint8_t *b, size_t len, size_t off)
{
    if (len - off < 8)
        return "truncated at plan_id";
    off += 8;
    if (!check_string(b, len, &off, 64))
        return "robot is not a NUL-terminated string of at most 63 bytes";
    if (len - off < 5)
        return "truncated at num_joints/num_points";
    int8_t nj = (int8_t)b[off];
    int32_t np = (int32_t)auth_be32(b + off + 1);
    off += 5;
    if (nj < 0 || np < 0 || np > AUTH_PLAN_MAX_POINTS)
        return "num_joints or num_points out of range";
    uint64_t need = (uint64_t)np * 8u * (2u + (uint64_t)nj);
    if (need != len - off)
        return "array sizes do not match the message length";
    return NULL;
}

auth_code_t auth_open_plan(auth_verifier_t *v, const char *channel, const void *buf, size_t len,
                           tars_plan_t *out, auth_result_t *why)
{
    size_t header_end = 0;
    memset(out, 0, sizeof *out);
    auth_code_t c = verify(v, channel, buf, len, why, &header_end);
    if (c == AUTH_OK) {
        const char *bad = check_plan_layout(buf, len, header_end);
        if (bad)
            c = result(why, AUTH_MALFORMED, true, "%s", bad);
        else if (tars_plan_t_decode(buf, 0, (int)len, out) != (int)len) {
            tars_plan_t_decode_cleanup(out);
            memset(out, 0, sizeof *out);
            c = result(why, AUTH_MALFORMED, true, "LCM decode failed");
        }
    }
    v->counts[c]++;
    return c;
}

auth_code_t auth_open_command(auth_verifier_t *v, const char *channel, const void *buf, size_t len,
                              tars_command_t *out, auth_result_t *why)
{
    size_t header_end = 0;
    memset(out, 0, sizeof *out);
    auth_code_t c = verify(v, channel, buf, len, why, &header_end);
    if (c == AUTH_OK) {
        if (len - header_end != 9) /* command int8 + plan_id int64 */
            c = result(why, AUTH_MALFORMED, true, "payload is %zu bytes, expected 9",
                       len - header_end);
        else if (tars_command_t_decode(buf, 0, (int)len, out) != (int)len) {
            tars_command_t_decode_cleanup(out);
            memset(out, 0, sizeof *out);
            c = result(why, AUTH_MALFORMED, true, "LCM decode failed");
        }
    }
    v->counts[c]++;
    return c;
}

auth_code_t auth_open_teleop(auth_verifier_t *v, const char *channel, const void *buf, size_t len,
                             tars_teleop_t *out, auth_result_t *why)
{
    size_t header_end = 0;
    memset(out, 0, sizeof *out);
    auth_code_t c = verify(v, channel, buf, len, why, &header_end);
    if (c == AUTH_OK) {
        /* session_id, seq, sample_us (3 x int64), deadman (int8), q[6], gripper */
        if (len - header_end != 81)
            c = result(why, AUTH_MALFORMED, true, "payload is %zu bytes, expected 81",
                       len - header_end);
        else if (tars_teleop_t_decode(buf, 0, (int)len, out) != (int)len) {
            tars_teleop_t_decode_cleanup(out);
            memset(out, 0, sizeof *out);
            c = result(why, AUTH_MALFORMED, true, "LCM decode failed");
        }
    }
    v->counts[c]++;
    return c;
}

void auth_log_limiter_init(auth_log_limiter_t *l, int max_per_second)
{
    memset(l, 0, sizeof *l);
    l->max_per_second = max_per_second > 0 ? max_per_second : 5;
    for (int i = 0; i < AUTH_NUM_CODES; i++)
        l->window_start_us[i] = INT64_MIN;
}

bool auth_log_allow(auth_log_limiter_t *l, const auth_result_t *why, int64_t now_us, char *line,
                    size_t linelen)
{
    unsigned c = (unsigned)why->code < AUTH_NUM_CODES ? (unsigned)why->code : AUTH_MALFORMED;
    if (l->window_start_us[c] == INT64_MIN || now_us - l->window_start_us[c] >= 1000000) {
        l->window_start_us[c] = now_us;
        l->lines[c] = 0;
    }
    if (l->lines[c] >= l->max_per_second) {
        l->suppressed[c]++;
        return false;
    }
    l->lines[c]++;
    if (l->suppressed[c])
        snprintf(line, linelen, "auth: %s (%" PRIu64 " similar suppressed)", why->reason,
                 l->suppressed[c]);
    else
        snprintf(line, linelen, "auth: %s", why->reason);
    l->suppressed[c] = 0;
    return true;
}
