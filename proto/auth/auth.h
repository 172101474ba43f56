/* Authentication of client -> server messages (plan_t, command_t, teleop_t): shared
 * keys, HMAC-SHA256 signing, verification of the raw received bytes before
 * anything is decoded, and replay protection. docs/safety.md ("Signed
 * messages") and docs/protocol.md ("Signing") describe the rules; this file
 * is their only implementation, used by the server and by the clients.
 *
 *   auth_key_t key; char err[256];
 *   if (tars_key_load("/etc/tars/key", &key, err, sizeof err) < 0) { log err; exit }
 *
 *   // client: stamp, then sign
 *   auth_stamp(&clock, &cmd.counter, &cmd.sign_utime);
 *   cmd.sender = "op1";
 *   auth_sign_command(&key, "TARS_COMMAND", &cmd);
 *
 *   // server: one verifier per server session
 *   auth_verifier_t *v = auth_verifier_create(NULL);   // defaults
 *   auth_verifier_add_key(v, &key);
 *   auth_verifier_add_channel(v, "TARS_PLAN", auth_fingerprint_plan());
 *   auth_verifier_add_channel(v, "TARS_COMMAND", auth_fingerprint_command());
 *   // in the raw LCM handler (lcm_subscribe, not tars_plan_t_subscribe):
 *   auth_result_t why; tars_plan_t plan;
 *   if (auth_open_plan(v, rbuf->channel, rbuf->data, rbuf->data_size, &plan, &why) != AUTH_OK)
 *       { if (auth_log_allow(&limiter, &why, now_us, line, sizeof line)) log line; return; }
 *   ... use plan ...; tars_plan_t_decode_cleanup(&plan);
 *
 * Functions return 0 or -errno unless said otherwise; nothing here prints
 * (docs/conventions.md). The verifier is not thread-safe: one thread owns it.
 */
#ifndef TARS_AUTH_H
#define TARS_AUTH_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "tars_command_t.h"
#include "tars_plan_t.h"
#include "tars_teleop_t.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AUTH_KEY_BYTES 32
#define AUTH_MAC_BYTES 32
#define AUTH_SENDER_MAX 63 /* bytes of a sender name, without the NUL */
#define AUTH_MAX_KEYS 16
#define AUTH_MAX_CHANNELS 8
#define AUTH_MAX_SENDERS 64 /* replay-state entries (key id, sender) */
#define AUTH_DEFAULT_WINDOW_US 5000000LL
#define AUTH_PLAN_MAX_POINTS 10000 /* larger plans are MALFORMED before decoding */

/* Named auth_key_t, not key_t: <sys/types.h> already has a key_t (SysV IPC). */
typedef struct {
    int32_t id;
    uint8_t bytes[AUTH_KEY_BYTES];
} auth_key_t;

/* Loads a key file (format in docs/safety.md: "id N" and "key <64 hex>" lines).
 * Refuses a missing file, a non-regular file, a wrong format or size, a file
 * readable or writable by group/others (err says "chmod 600 FILE") and a file
 * not owned by the effective user. err names the file. */
int tars_key_load(const char *path, auth_key_t *out, char *err, size_t errlen);

/* Writes key to path with mode 0600, atomically: a temp file in the same
 * directory, fsync, then link() (refuses an existing path: -EEXIST) or, with
 * overwrite, rename(). */
int tars_key_save(const char *path, const auth_key_t *key, bool overwrite, char *err,
                  size_t errlen);

/* Fresh random key (randombytes_buf). */
int tars_key_generate(int32_t id, auth_key_t *out);

/* Wipes the key bytes (sodium_memzero). */
void tars_key_wipe(auth_key_t *key);

/* --- signing (clients) --- */

/* Counter/timestamp source of one client: counter = max(last + 1, wall µs),
 * so it is strictly increasing within a run and, because it follows the wall
 * clock, above anything the same client sent before a restart (see
 * docs/safety.md, "Sessions"). */
typedef struct {
    int64_t last_counter;
} auth_clock_t;

void auth_stamp(auth_clock_t *clock, int64_t *counter, int64_t *sign_utime);

/* Set msg->key_id = key->id and fill msg->mac per docs/protocol.md
 * "Signing". The other header fields must be set already (auth_stamp,
 * sender). -EINVAL for a NULL/invalid message, -ENOMEM. */
int auth_sign_plan(const auth_key_t *key, const char *channel, tars_plan_t *msg);
int auth_sign_command(const auth_key_t *key, const char *channel, tars_command_t *msg);
int auth_sign_teleop(const auth_key_t *key, const char *channel, tars_teleop_t *msg);

/* LCM type fingerprints (the first 8 bytes of an encoding). */
int64_t auth_fingerprint_plan(void);
int64_t auth_fingerprint_command(void);
int64_t auth_fingerprint_teleop(void);

/* --- verification (server) --- */

typedef enum {
    AUTH_OK = 0,
    AUTH_MALFORMED,     /* truncated, bad string, bad sizes */
    AUTH_WRONG_CHANNEL, /* channel not accepted, wrong type for it, signed for another */
    AUTH_UNKNOWN_KEY,
    AUTH_BAD_MAC,
    AUTH_STALE,            /* sign_utime outside the window or before this session */
    AUTH_REPLAY,           /* counter <= last accepted for (key id, sender) */
    AUTH_TOO_MANY_SENDERS, /* replay table full of senders active within the window */
    AUTH_NUM_CODES
} auth_code_t;

const char *auth_code_name(auth_code_t code); /* "BAD_MAC", ... */

typedef struct {
    auth_code_t code;
    /* Header fields as read from the bytes; meaningful from the header parse
     * on (UNKNOWN_KEY and later). Before BAD_MAC is ruled out they are
     * unauthenticated claims: log them as such. */
    int32_t key_id;
    int64_t counter;
    int64_t sign_utime;
    char sender[AUTH_SENDER_MAX + 1]; /* printable ASCII only (checked) */
    char channel[64];                 /* truncated copy, non-printables replaced */
    char reason[384];                 /* one line, e.g. "REPLAY: counter 5 <= last 7 ..." */
} auth_result_t;

typedef struct {
    int64_t window_us; /* |now - sign_utime| allowed; 0 = AUTH_DEFAULT_WINDOW_US */
    /* Wall clock in µs (CLOCK_REALTIME); NULL = the real one. Tests inject theirs. */
    int64_t (*now_utime)(void *ctx);
    void *clock_ctx;
} auth_config_t;

typedef struct auth_verifier auth_verifier_t;

/* cfg NULL = defaults. The session starts now: messages signed before it
 * are STALE (a replay captured before a server restart cannot be replayed
 * into the new session). NULL on allocation failure. */
auth_verifier_t *auth_verifier_create(const auth_config_t *cfg);
void auth_verifier_destroy(auth_verifier_t *v); /* wipes the keys */

/* -EEXIST for a duplicate id, -ENOSPC when full. */
int auth_verifier_add_key(auth_verifier_t *v, const auth_key_t *key);
/* Accept messages of the type with this fingerprint on this channel. */
int auth_verifier_add_channel(auth_verifier_t *v, const char *channel, int64_t fingerprint);

/* Verifies raw received bytes: fingerprint for the channel, header, key,
 * MAC (constant-time), time window, counter. Only on AUTH_OK is the replay
 * state advanced. Reads nothing of the payload. Returns why->code. */
auth_code_t auth_verify_raw(auth_verifier_t *v, const char *channel, const void *buf, size_t len,
                            auth_result_t *why);

/* auth_verify_raw, then a structural check of the authenticated payload
 * (sizes, strings, exact length: the generated LCM decoders trust these)
 * and the decode. On AUTH_OK the caller owns *out (tars_*_decode_cleanup).
 * A structural failure is AUTH_MALFORMED, and the counter stays consumed. */
auth_code_t auth_open_plan(auth_verifier_t *v, const char *channel, const void *buf, size_t len,
                           tars_plan_t *out, auth_result_t *why);
auth_code_t auth_open_command(auth_verifier_t *v, const char *channel, const void *buf, size_t len,
                              tars_command_t *out, auth_result_t *why);
auth_code_t auth_open_teleop(auth_verifier_t *v, const char *channel, const void *buf, size_t len,
                             tars_teleop_t *out, auth_result_t *why);

/* Results counted per code since creation. */
void auth_verifier_counts(const auth_verifier_t *v, uint64_t counts[AUTH_NUM_CODES]);

/* --- rate-limited logging --- */

typedef struct {
    int max_per_second; /* lines per reason code per second; <= 0 means 5 */
    int64_t window_start_us[AUTH_NUM_CODES];
    int lines[AUTH_NUM_CODES];
    uint64_t suppressed[AUTH_NUM_CODES];
} auth_log_limiter_t;

void auth_log_limiter_init(auth_log_limiter_t *l, int max_per_second);

/* true: the caller should print `line` (one line, no newline, "auth: " +
 * reason, plus "(N similar suppressed)" when lines were dropped since the
 * last printed one of this code). now_us is CLOCK_MONOTONIC. */
bool auth_log_allow(auth_log_limiter_t *l, const auth_result_t *why, int64_t now_us, char *line,
                    size_t linelen);

#ifdef __cplusplus
}
#endif

#endif
