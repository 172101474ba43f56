/* Bounded LC03 reassembly: lcm_frag.h. */
#include "lcm_frag.h"

#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#define LC03 0x4c433033u
#define HEADER 20
#define NAME_MAX_LEN 63 /* LCM_MAX_CHANNEL_NAME_LENGTH */
#define MAX_MSG_LIMIT (64u * 1024u * 1024u)

typedef struct {
    int in_use;
    uint64_t sender;
    uint32_t seqno, msg_size;
    uint16_t n_frags, got_frags;
    uint64_t touched; /* f->clock when last given a fragment */
    int tag;
    uint8_t seen[LCM_FRAG_MAX_FRAGMENTS / 8];
    uint32_t at[LCM_FRAG_MAX_FRAGMENTS], len[LCM_FRAG_MAX_FRAGMENTS]; /* each fragment's bytes */
    uint8_t *buf; /* max_msg bytes once first used, then kept */
} slot_t;

struct lcm_frag {
    size_t max_msg;
    int n_slots;
    uint64_t clock;
    _Atomic uint64_t started, completed, abandoned, bad;
    slot_t slot[];
};

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static uint16_t be16(const uint8_t *p)
{
    return (uint16_t)(p[0] << 8 | p[1]);
}

int lcm_frag_parse(const uint8_t *d, size_t n, lcm_frag_piece_t *out)
{
    if (n < HEADER || be32(d) != LC03)
        return -1;
    out->seqno = be32(d + 4);
    out->msg_size = be32(d + 8);
    out->offset = be32(d + 12);
    out->frag_no = be16(d + 16);
    out->n_frags = be16(d + 18);
    out->name = NULL;
    out->data = d + HEADER;
    out->len = n - HEADER;
    if (out->frag_no == 0) {
        size_t room = n - HEADER < NAME_MAX_LEN + 1 ? n - HEADER : NAME_MAX_LEN + 1;
        const uint8_t *nul = memchr(d + HEADER, 0, room);
        if (!nul || nul == d + HEADER)
            return -1;
        out->name = (const char *)(d + HEADER);
        out->data = nul + 1;
        out->len = n - (size_t)(nul + 1 - d);
    }
    return 0;
}

lcm_frag_t *lcm_frag_create(size_t max_msg, int slots)
{
    if (max_msg < 1 || max_msg > MAX_MSG_LIMIT || slots < 1 || slots > 64)
        return NULL;
    lcm_frag_t *f = calloc(1, sizeof *f + (size_t)slots * sizeof(slot_t));
    if (!f)
        return NULL;
    f->max_msg = max_msg;
    f->n_slots = slots;
    return f;
}

void lcm_frag_destroy(lcm_frag_t *f)
{
    if (!f)
        return;
    for (int i = 0; i < f->n_slots; i++)
        free(f->slot[i].buf);
    free(f);
}

static slot_t *find(lcm_frag_t *f, uint64_t sender)
{
    for (int i = 0; i < f->n_slots; i++)
        if (f->slot[i].in_use && f->slot[i].sender == sender)
            return &f->slot[i];
    return NULL;
}

static void drop(lcm_frag_t *f, slot_t *s, int abandoned)
{
    s->in_use = 0;
    if (abandoned)
        atomic_fetch_add(&f->abandoned, 1);
}

static int refuse(lcm_frag_t *f, slot_t *s)
{
    if (s)
        drop(f, s, 1);
    atomic_fetch_add(&f->bad, 1);
    return LCM_FRAG_BAD;
}

/* A slot for a new message of `sender`: its own, a free one, or the one
 * touched longest ago (whose message is abandoned). */
static slot_t *take(lcm_frag_t *f, uint64_t sender)
{
    slot_t *s = find(f, sender), *oldest = NULL;
    if (s) {
        drop(f, s, 1);
        return s;
    }
    for (int i = 0; i < f->n_slots; i++) {
        if (!f->slot[i].in_use)
            return &f->slot[i];
        if (!oldest || f->slot[i].touched < oldest->touched)
            oldest = &f->slot[i];
    }
    drop(f, oldest, 1);
    return oldest;
}

/* The fragments, in number order, cover the message end to end with no
 * gap or overlap (as LCM cuts it). */
static int tiles(const slot_t *s)
{
    uint64_t end = 0;
    for (int k = 0; k < s->n_frags; k++) {
        if (s->at[k] != end)
            return 0;
        end += s->len[k];
    }
    return end == s->msg_size;
}

int lcm_frag_add(lcm_frag_t *f, uint64_t sender, int tag, const lcm_frag_piece_t *p,
                 lcm_frag_msg_t *out)
{
    slot_t *s = NULL;
    if (p->frag_no == 0) {
        if (tag < 0) {
            /* The sender moved on to a message nobody follows. */
            slot_t *old = find(f, sender);
            if (old)
                drop(f, old, 1);
            return LCM_FRAG_IGNORED;
        }
        if (p->n_frags < 1 || p->n_frags > LCM_FRAG_MAX_FRAGMENTS || p->msg_size < 1 ||
            p->msg_size > f->max_msg || p->offset != 0 || (uint64_t)p->len > p->msg_size)
            return refuse(f, find(f, sender));
        s = take(f, sender);
        if (!s->buf && !(s->buf = malloc(f->max_msg)))
            return refuse(f, NULL);
        s->in_use = 1;
        s->sender = sender;
        s->seqno = p->seqno;
        s->msg_size = p->msg_size;
        s->n_frags = p->n_frags;
        s->got_frags = 0;
        s->tag = tag;
        memset(s->seen, 0, sizeof s->seen);
        atomic_fetch_add(&f->started, 1);
    } else {
        s = find(f, sender);
        if (!s)
            return LCM_FRAG_IGNORED; /* another channel's, or its fragment 0 was missed */
        if (p->seqno != s->seqno) {
            drop(f, s, 1); /* the sender moved on */
            return LCM_FRAG_IGNORED;
        }
        /* 64-bit sums: the 32-bit one wrapped in LCM 1.3.1. */
        if (p->msg_size != s->msg_size || p->n_frags != s->n_frags || p->frag_no >= s->n_frags ||
            (uint64_t)p->offset + (uint64_t)p->len > (uint64_t)s->msg_size)
            return refuse(f, s);
    }
    uint8_t bit = (uint8_t)(1u << (p->frag_no & 7));
    if (s->seen[p->frag_no >> 3] & bit)
        return refuse(f, s);
    s->seen[p->frag_no >> 3] |= bit;
    memcpy(s->buf + p->offset, p->data, p->len);
    s->at[p->frag_no] = p->offset;
    s->len[p->frag_no] = (uint32_t)p->len;
    s->got_frags++;
    s->touched = ++f->clock;
    if (s->got_frags < s->n_frags)
        return LCM_FRAG_PENDING;
    if (!tiles(s))
        return refuse(f, s); /* overlaps or gaps: not the message that was sent */
    drop(f, s, 0);
    atomic_fetch_add(&f->completed, 1);
    out->tag = s->tag;
    out->data = s->buf;
    out->len = s->msg_size;
    return LCM_FRAG_DONE;
}

void lcm_frag_stats(const lcm_frag_t *f, lcm_frag_stats_t *out)
{
    memset(out, 0, sizeof *out);
    if (!f)
        return;
    out->started = atomic_load(&f->started);
    out->completed = atomic_load(&f->completed);
    out->abandoned = atomic_load(&f->abandoned);
    out->bad = atomic_load(&f->bad);
}
