/* libFuzzer target for server/auth: auth_open_plan and auth_open_command on
 * arbitrary bytes, the way tars-server's raw handlers call them (make fuzz).
 *
 * Each input is tried twice on both channels: as it came (an attacker
 * without the key: everything up to the MAC check is exposed), and
 * re-signed (key id, counter and time rewritten, the HMAC computed with the
 * fuzzer's key): the payload's structural checks and the generated decoder
 * run only behind a valid MAC, so only a re-signed input reaches them.
 *
 * Properties (abort() on violation, so libFuzzer keeps the input):
 *  - no out-of-bounds access or UB (ASan/UBSan);
 *  - AUTH_OK only for a message of the channel's own type, with sizes that
 *    fit the limits the server documents (points, joints). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "auth.h"
#include "auth_internal.h"

static auth_verifier_t *ver;
static auth_key_t key = {.id = 1};
static int64_t counter = 1;

static void put_be(uint8_t *p, uint64_t v, int n)
{
    for (int i = n - 1; i >= 0; i--, v >>= 8)
        p[i] = (uint8_t)v;
}

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* Rewrites the header of a copy and signs it; 0 if the header does not
 * even hold a sender and a MAC. Layout: docs/protocol.md, "Signing". */
static int resign(uint8_t *b, size_t len, const char *channel)
{
    if (len < 32)
        return 0;
    uint32_t slen = (uint32_t)b[28] << 24 | (uint32_t)b[29] << 16 | (uint32_t)b[30] << 8 | b[31];
    if (slen > AUTH_SENDER_MAX + 1 || 32 + (size_t)slen + AUTH_MAC_BYTES > len)
        return 0;
    put_be(b + 8, (uint64_t)key.id, 4);
    put_be(b + 12, (uint64_t)counter++, 8);
    put_be(b + 20, (uint64_t)wall_us(), 8);
    uint8_t mac[AUTH_MAC_BYTES];
    auth_compute_mac(key.bytes, channel, b, len, 32 + slen, mac);
    memcpy(b + 32 + slen, mac, sizeof mac);
    return 1;
}

static void open_both(const uint8_t *b, size_t len)
{
    static const char *const ch[2] = {"TARS_PLAN", "TARS_COMMAND"};
    for (int i = 0; i < 2; i++) {
        auth_result_t why;
        tars_plan_t plan;
        if (auth_open_plan(ver, ch[i], b, len, &plan, &why) == AUTH_OK) {
            if (i != 0 || plan.num_points < 0 || plan.num_points > AUTH_PLAN_MAX_POINTS ||
                plan.num_joints < 0 || !plan.sender || !plan.robot)
                abort();
            tars_plan_t_decode_cleanup(&plan);
        }
        tars_command_t cmd;
        if (auth_open_command(ver, ch[i], b, len, &cmd, &why) == AUTH_OK) {
            if (i != 1 || !cmd.sender)
                abort();
            tars_command_t_decode_cleanup(&cmd);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    /* A fresh verifier now and then: its replay table holds 64 senders, and
     * a full one would refuse re-signed inputs before their payload. */
    static unsigned uses;
    if (ver && ++uses % 32 == 0) {
        auth_verifier_destroy(ver);
        ver = NULL;
    }
    if (!ver) {
        memset(key.bytes, 0x5a, sizeof key.bytes);
        ver = auth_verifier_create(NULL);
        if (!ver || auth_verifier_add_key(ver, &key) < 0 ||
            auth_verifier_add_channel(ver, "TARS_PLAN", auth_fingerprint_plan()) < 0 ||
            auth_verifier_add_channel(ver, "TARS_COMMAND", auth_fingerprint_command()) < 0)
            abort();
    }
    open_both(data, len);
    if (len > 1 << 20)
        return 0;
    uint8_t *b = malloc(len ? len : 1);
    if (!b)
        return 0;
    static const char *const ch[2] = {"TARS_PLAN", "TARS_COMMAND"};
    for (int i = 0; i < 2; i++) {
        memcpy(b, data, len);
        if (resign(b, len, ch[i]))
            open_both(b, len);
    }
    free(b);
    return 0;
}
