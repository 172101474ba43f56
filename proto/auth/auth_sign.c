/* Signing and the raw-bytes view of a signed message shared with the
 * verifier. The MAC rule (docs/protocol.md, "Signing"):
 *
 *   mac = HMAC-SHA256(key, channel || 0x00 || encoding with mac = 32 zero bytes)
 *
 * The channel name cannot contain a NUL (LCM channels are C strings), so
 * channel || NUL || encoding is unambiguous; the encoding starts with the
 * type fingerprint, so the MAC also binds the type.
 */
#include "auth_internal.h"

#include <errno.h>
#include <sodium.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const uint8_t zero_mac[AUTH_MAC_BYTES];

uint64_t auth_be64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++)
        v = v << 8 | p[i];
    return v;
}

uint32_t auth_be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

bool auth_sender_ok(const char *s, size_t n)
{
    if (n == 0 || n > AUTH_SENDER_MAX)
        return false;
    for (size_t i = 0; i < n; i++)
        if (s[i] < 0x21 || s[i] > 0x7e) /* printable, no spaces: safe in log lines */
            return false;
    return true;
}

int auth_parse_header(const uint8_t *b, size_t len, auth_header_t *h, const char **why)
{
    /* Layout of both signed types (LCM: fingerprint, then fields in
     * declaration order, big-endian; a string is int32 length including the
     * NUL, then the bytes):
     *   0 fingerprint(8) 8 key_id(4) 12 counter(8) 20 sign_utime(8)
     *   28 sender_len(4) 32 sender(sender_len) 32+sender_len mac(32) */
    if (len < 8) {
        *why = "truncated before the type fingerprint";
        return -EBADMSG;
    }
    h->fingerprint = (int64_t)auth_be64(b);
    if (len < 32) {
        *why = "truncated inside the header";
        return -EBADMSG;
    }
    h->key_id = (int32_t)auth_be32(b + 8);
    h->counter = (int64_t)auth_be64(b + 12);
    h->sign_utime = (int64_t)auth_be64(b + 20);
    int32_t slen = (int32_t)auth_be32(b + 28);
    if (slen < 2 || slen > AUTH_SENDER_MAX + 1) {
        *why = "sender length out of range (1..63 characters)";
        return -EBADMSG;
    }
    if (len < 32 + (size_t)slen + AUTH_MAC_BYTES) {
        *why = "truncated inside the header";
        return -EBADMSG;
    }
    const char *s = (const char *)b + 32;
    if (s[slen - 1] != '\0' || !auth_sender_ok(s, (size_t)slen - 1)) {
        *why = "sender is not a NUL-terminated printable name";
        return -EBADMSG;
    }
    memcpy(h->sender, s, (size_t)slen);
    h->mac_offset = 32 + (size_t)slen;
    h->header_end = h->mac_offset + AUTH_MAC_BYTES;
    return 0;
}

void auth_compute_mac(const uint8_t key[AUTH_KEY_BYTES], const char *channel, const uint8_t *b,
                      size_t len, size_t mac_offset, uint8_t out[AUTH_MAC_BYTES])
{
    crypto_auth_hmacsha256_state st;
    crypto_auth_hmacsha256_init(&st, key, AUTH_KEY_BYTES);
    crypto_auth_hmacsha256_update(&st, (const unsigned char *)channel, strlen(channel) + 1);
    crypto_auth_hmacsha256_update(&st, b, mac_offset);
    crypto_auth_hmacsha256_update(&st, zero_mac, AUTH_MAC_BYTES);
    crypto_auth_hmacsha256_update(&st, b + mac_offset + AUTH_MAC_BYTES,
                                  len - mac_offset - AUTH_MAC_BYTES);
    crypto_auth_hmacsha256_final(&st, out);
    sodium_memzero(&st, sizeof st);
}

int64_t auth_fingerprint_plan(void)
{
    /* The generated getter is what the generated encoder writes; calling it
     * keeps the verifier right if plan_t ever changes (it would be a new type). */
    return __tars_plan_t_get_hash();
}

int64_t auth_fingerprint_command(void)
{
    return __tars_command_t_get_hash();
}

int64_t auth_fingerprint_teleop(void)
{
    return __tars_teleop_t_get_hash();
}

void auth_stamp(auth_clock_t *clock, int64_t *counter, int64_t *sign_utime)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    int64_t now = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    int64_t c = now > clock->last_counter ? now : clock->last_counter + 1;
    clock->last_counter = c;
    *counter = c;
    *sign_utime = now;
}

/* Encodes a message with its mac zeroed, MACs it and stores the MAC. */
static int sign_encoded(const auth_key_t *key, const char *channel, uint8_t *buf, int n,
                        uint8_t mac_out[AUTH_MAC_BYTES])
{
    auth_header_t h;
    const char *why;
    if (auth_parse_header(buf, (size_t)n, &h, &why) < 0)
        return -EINVAL;
    if (sodium_init() < 0)
        return -EIO;
    auth_compute_mac(key->bytes, channel, buf, (size_t)n, h.mac_offset, mac_out);
    return 0;
}

static bool sign_args_ok(const auth_key_t *key, const char *channel, const char *sender)
{
    return key && channel && *channel && sender && auth_sender_ok(sender, strlen(sender));
}

int auth_sign_plan(const auth_key_t *key, const char *channel, tars_plan_t *msg)
{
    if (!msg || !sign_args_ok(key, channel, msg->sender))
        return -EINVAL;
    msg->key_id = key->id;
    memset(msg->mac, 0, sizeof msg->mac);
    int n = tars_plan_t_encoded_size(msg);
    if (n <= 0)
        return -EINVAL;
    uint8_t *buf = malloc((size_t)n);
    if (!buf)
        return -ENOMEM;
    int rc = tars_plan_t_encode(buf, 0, n, msg) == n ? 0 : -EINVAL;
    if (rc == 0)
        rc = sign_encoded(key, channel, buf, n, msg->mac);
    free(buf);
    return rc;
}

int auth_sign_command(const auth_key_t *key, const char *channel, tars_command_t *msg)
{
    if (!msg || !sign_args_ok(key, channel, msg->sender))
        return -EINVAL;
    msg->key_id = key->id;
    memset(msg->mac, 0, sizeof msg->mac);
    int n = tars_command_t_encoded_size(msg);
    if (n <= 0)
        return -EINVAL;
    uint8_t *buf = malloc((size_t)n);
    if (!buf)
        return -ENOMEM;
    int rc = tars_command_t_encode(buf, 0, n, msg) == n ? 0 : -EINVAL;
    if (rc == 0)
        rc = sign_encoded(key, channel, buf, n, msg->mac);
    free(buf);
    return rc;
}

int auth_sign_teleop(const auth_key_t *key, const char *channel, tars_teleop_t *msg)
{
    if (!msg || !sign_args_ok(key, channel, msg->sender))
        return -EINVAL;
    msg->key_id = key->id;
    memset(msg->mac, 0, sizeof msg->mac);
    int n = tars_teleop_t_encoded_size(msg);
    if (n <= 0)
        return -EINVAL;
    uint8_t *buf = malloc((size_t)n);
    if (!buf)
        return -ENOMEM;
    int rc = tars_teleop_t_encode(buf, 0, n, msg) == n ? 0 : -EINVAL;
    if (rc == 0)
        rc = sign_encoded(key, channel, buf, n, msg->mac);
    free(buf);
    return rc;
}
