/* Reassembly of fragmented LCM messages (LC03) for the server's inbound
 * socket (cmd_rx.h), with every size bounded before it is used.
 *
 * LCM sends a message longer than one datagram (~64 KB: a plan of more
 * than ~800 points) as LC03 fragments: a 20-byte header (magic, sequence
 * number, the message's size, this fragment's offset in it, fragment
 * number, fragment count), the channel name in fragment 0 only, then the
 * bytes. One sender's fragments of one message are sent back to back (its
 * handle holds a lock for all of them). This is where Debian's LCM 1.3.1
 * wrote attacker bytes outside its buffer (offset + size wrapping in 32
 * bits, issue 14), so here:
 *
 *   - a message is followed only from its fragment 0 on a channel the
 *     caller follows (it says which, by a tag), and only up to max_msg bytes;
 *   - offset + length is compared with the message's size in 64 bits, the
 *     fragment number with the count, and size and count with fragment 0's;
 *   - each fragment number is taken once (a bitmap), and a message is done
 *     when every number came and, in number order, the fragments cover it
 *     end to end with no gap or overlap (as LCM cuts a message);
 *   - at most `slots` messages are followed at once, one per sender (its
 *     address and port); a sender's next message ends its unfinished one,
 *     and when every slot is taken the one touched longest ago gives way.
 *     A message ended unfinished is counted (`abandoned`), never handed over.
 *
 * The bytes handed over are not trusted: the caller authenticates them.
 * One thread uses an lcm_frag_t. */
#ifndef TARS_SERVER_LCM_FRAG_H
#define TARS_SERVER_LCM_FRAG_H

#include <stddef.h>
#include <stdint.h>

typedef struct lcm_frag lcm_frag_t;

#define LCM_FRAG_MAX_FRAGMENTS 1024 /* per message; LCM's fragments are ~64 KB */

/* One LC03 datagram, its header read (lcm_frag_parse). */
typedef struct {
    uint32_t seqno;
    uint32_t msg_size;
    uint32_t offset;
    uint16_t frag_no;
    uint16_t n_frags;
    const char *name;    /* fragment 0: the channel (NUL-terminated in the datagram); else NULL */
    const uint8_t *data; /* the message's bytes this fragment carries */
    size_t len;
} lcm_frag_piece_t;

typedef struct {
    uint64_t started;   /* fragment 0s followed */
    uint64_t completed; /* messages handed over */
    uint64_t abandoned; /* followed, never completed (the sender moved on, or its slot was taken) */
    uint64_t bad;       /* fragments refused: sizes, numbers, counts, duplicates */
} lcm_frag_stats_t;

enum {
    LCM_FRAG_BAD = -1,    /* refused (counted in bad); any message it belonged to is abandoned */
    LCM_FRAG_IGNORED = 0, /* not of a message being followed */
    LCM_FRAG_PENDING = 1, /* taken; the message is not complete yet */
    LCM_FRAG_DONE = 2,    /* taken, and it completed a message (*out) */
};

/* A whole message: valid until the next lcm_frag_add. */
typedef struct {
    int tag;
    const uint8_t *data;
    size_t len;
} lcm_frag_msg_t;

/* Reads the LC03 header of d[0..n). 0, or -1 when it is not an LC03
 * datagram, is shorter than its header, or fragment 0 has no NUL-ended
 * channel name of at most 63 bytes. Nothing about the sizes is checked. */
int lcm_frag_parse(const uint8_t *d, size_t n, lcm_frag_piece_t *out);

/* max_msg: the longest message followed (1..64 MiB); slots: 1..64. NULL on
 * a bad argument or no memory. */
lcm_frag_t *lcm_frag_create(size_t max_msg, int slots);
void lcm_frag_destroy(lcm_frag_t *f); /* NULL ok */

/* One fragment from `sender` (its address and port, any unique key).
 * tag >= 0: fragment 0 of a message to follow (on a channel the caller
 * wants); tag < 0: anything else (a fragment 0 on another channel ends the
 * sender's unfinished message; a later fragment is matched to the sender's
 * followed message by sequence number). Returns an LCM_FRAG_ value. */
int lcm_frag_add(lcm_frag_t *f, uint64_t sender, int tag, const lcm_frag_piece_t *p,
                 lcm_frag_msg_t *out);

void lcm_frag_stats(const lcm_frag_t *f, lcm_frag_stats_t *out);

#endif
