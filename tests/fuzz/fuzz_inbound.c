/* libFuzzer target for what the server's inbound socket takes apart before
 * anything is verified (server/app/lcm_frag.c, clock_pong.c; make fuzz).
 *
 * The first input byte picks the mode, the rest is the data:
 *   0     one TARS_CLOCK_PING payload (clock_pong_on_bytes, answered on a
 *         memq:// handle);
 *   else  a run of LC03 datagrams, each [length: 2 bytes][sender: 1 byte, 0-7]
 *         [bytes], through lcm_frag_parse and lcm_frag_add as cmd_rx.c does
 *         (fragment 0 of "TARS_PLAN" followed, any other name not), into a
 *         reassembler of 4 slots and a 200,000-byte limit.
 *
 * Properties (abort() on violation, so libFuzzer keeps the input):
 *  - no out-of-bounds access or UB (ASan/UBSan): LCM 1.3.1's fragment-offset
 *    overflow was one;
 *  - a message handed over is no longer than the limit, is on the followed
 *    channel, and its bytes are those its fragments carried, in number
 *    order (kept here on the side);
 *  - the counts add up: every message begun is completed, abandoned or
 *    still open in one of the 4 slots. */
#include <lcm/lcm.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "clock_pong.h"
#include "lcm_frag.h"

#define LIMIT 200000
#define SLOTS 4

/* What each sender's followed message carried, fragment by fragment. */
static struct {
    uint32_t seqno;
    int open;
    uint8_t bytes[LIMIT];
    uint8_t have[LIMIT];
} side[8];

static void clock_mode(const uint8_t *d, size_t n)
{
    static lcm_t *lcm;
    static clock_pong_t *p;
    if (!lcm) {
        lcm = lcm_create("memq://");
        p = lcm ? clock_pong_create(lcm, NULL) : NULL;
        if (!p)
            abort();
    }
    clock_pong_on_bytes(p, d, n);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    if (data[0] == 0) {
        clock_mode(data + 1, size - 1);
        return 0;
    }
    lcm_frag_t *f = lcm_frag_create(LIMIT, SLOTS);
    if (!f)
        abort();
    for (int s = 0; s < 8; s++)
        side[s].open = 0;
    size_t at = 1;
    while (size - at >= 3) {
        size_t len = (size_t)data[at] << 8 | data[at + 1];
        uint8_t sender = data[at + 2] & 7;
        at += 3;
        if (len > size - at)
            len = size - at;
        const uint8_t *d = data + at;
        at += len;
        lcm_frag_piece_t p;
        if (lcm_frag_parse(d, len, &p) < 0)
            continue;
        int tag = p.name && strcmp(p.name, "TARS_PLAN") == 0 ? 7 : -1;
        if (tag >= 0 && p.offset == 0 && p.msg_size <= LIMIT) {
            side[sender].open = 1;
            side[sender].seqno = p.seqno;
            memset(side[sender].have, 0, sizeof side[sender].have);
        }
        if (side[sender].open && p.seqno == side[sender].seqno && (uint64_t)p.offset + p.len <= LIMIT) {
            memcpy(side[sender].bytes + p.offset, p.data, p.len);
            memset(side[sender].have + p.offset, 1, p.len);
        }
        lcm_frag_msg_t m;
        int rc = lcm_frag_add(f, sender, tag, &p, &m);
        if (rc == LCM_FRAG_DONE) {
            if (m.tag != 7 || m.len > LIMIT || !side[sender].open)
                abort();
            if (memcmp(m.data, side[sender].bytes, m.len) != 0)
                abort();
            for (size_t i = 0; i < m.len; i++)
                if (!side[sender].have[i])
                    abort();
            side[sender].open = 0;
        }
    }
    lcm_frag_stats_t st;
    lcm_frag_stats(f, &st);
    if (st.completed + st.abandoned > st.started || st.started - st.completed - st.abandoned > SLOTS)
        abort();
    lcm_frag_destroy(f);
    return 0;
}
