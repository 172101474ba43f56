/* The emulated DAQ board: packet schedule, motion and fault injection. */
#include "emu_board.h"
#include "tars_time.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct emu_board {
    pthread_mutex_t mu;
    emu_board_config_t cfg;
    char model[9];
    int64_t period_us;
    int64_t t0_us;           /* host time of packet k = 0 */
    uint64_t k;              /* packets handed out in this session */
    uint16_t seq;
    uint32_t device_us0;     /* device clock at k = 0: an arbitrary boot offset */
    int32_t counts[MASTER_JOINTS];
    int32_t jump_offset;
    uint16_t buttons;
    bool stalled, unplugged;
    bool corrupt_next, range_next, encoder_next;
};

void emu_board_config_default(emu_board_config_t *c)
{
    memset(c, 0, sizeof(*c));
    c->rate_hz = 250;
    c->jump_counts = 1000;
    c->seq_gap = 10;
    c->firmware = 0x0100;
    c->model = "TARSDAQ";
}

/* A new session starts at power-up and at every replug: the board's clock
 * and sequence restart, as they would on a real board that lost power. */
static void start_session(emu_board_t *b)
{
    b->t0_us = tars_mono_us();
    b->k = 0;
    b->seq = (uint16_t)(rand() & 0xffff);
    b->device_us0 = (uint32_t)rand();
}

emu_board_t *emu_board_create(const emu_board_config_t *c)
{
    if (!c->rate_hz || c->rate_hz > 8000)
        return NULL;
    emu_board_t *b = calloc(1, sizeof(*b));
    if (!b)
        return NULL;
    pthread_mutex_init(&b->mu, NULL);
    b->cfg = *c;
    strncpy(b->model, c->model ? c->model : "TARSDAQ", 8);
    b->cfg.model = b->model;
    b->period_us = 1000000 / c->rate_hz;
    memcpy(b->counts, c->counts0, sizeof(b->counts));
    b->buttons = c->buttons;
    start_session(b);
    return b;
}

void emu_board_destroy(emu_board_t *b)
{
    if (!b)
        return;
    pthread_mutex_destroy(&b->mu);
    free(b);
}

int emu_board_next(emu_board_t *b, int64_t now_us, uint8_t out[MASTER_PKT_LEN])
{
    pthread_mutex_lock(&b->mu);
    int64_t due = b->t0_us + (int64_t)b->k * b->period_us;
    if (b->stalled || b->unplugged || now_us < due) {
        pthread_mutex_unlock(&b->mu);
        return 0;
    }
    master_packet_t p = {.seq = b->seq, .buttons = b->buttons};
    int64_t dev_us = (int64_t)b->k * b->period_us;
    p.device_us = b->device_us0 + (uint32_t)dev_us;
    double sway = b->cfg.sway_counts * sin(2 * M_PI * 0.5 * (double)dev_us / 1e6);
    for (int j = 0; j < MASTER_JOINTS; j++)
        p.counts[j] = b->counts[j] + (int32_t)lround(sway);
    p.counts[0] += b->jump_offset;
    if (b->range_next)
        p.counts[0] = INT32_MAX / 2;
    if (b->encoder_next)
        p.flags |= MASTER_PKT_FLAG_ENCODER_FAULT;
    master_packet_encode(&p, out);
    if (b->corrupt_next)
        out[12] ^= 0x10; /* a bit error in a count: only the CRC can tell */
    b->range_next = b->corrupt_next = b->encoder_next = false;
    b->k++;
    b->seq++;
    pthread_mutex_unlock(&b->mu);
    return 1;
}

int64_t emu_board_due_us(emu_board_t *b)
{
    pthread_mutex_lock(&b->mu);
    int64_t due = b->t0_us + (int64_t)b->k * b->period_us;
    pthread_mutex_unlock(&b->mu);
    return due;
}

int emu_board_inject(emu_board_t *b, emu_fault_t f)
{
    int rc = 0;
    pthread_mutex_lock(&b->mu);
    switch (f) {
    case EMU_FAULT_STALL: b->stalled = true; break;
    case EMU_FAULT_RESUME:
        /* The board kept sampling while silent: skip the packets it could
         * not send, so the host sees a sequence gap, like real firmware that
         * overwrote its endpoint buffer. */
        if (b->stalled) {
            int64_t now = tars_mono_us();
            uint64_t k_now = (uint64_t)((now - b->t0_us) / b->period_us);
            if (k_now > b->k) {
                b->seq = (uint16_t)(b->seq + (k_now - b->k));
                b->k = k_now;
            }
        }
        b->stalled = false;
        break;
    case EMU_FAULT_CORRUPT_CRC: b->corrupt_next = true; break;
    case EMU_FAULT_OUT_OF_RANGE: b->range_next = true; break;
    case EMU_FAULT_JUMP: b->jump_offset += b->cfg.jump_counts; break;
    case EMU_FAULT_SEQ_GAP: b->seq = (uint16_t)(b->seq + b->cfg.seq_gap); break;
    case EMU_FAULT_ENCODER: b->encoder_next = true; break;
    case EMU_FAULT_DEADMAN_RELEASE: b->buttons &= (uint16_t)~MASTER_BTN_ENABLE; break;
    case EMU_FAULT_DEADMAN_PRESS: b->buttons |= MASTER_BTN_ENABLE; break;
    case EMU_FAULT_UNPLUG: b->unplugged = true; break;
    case EMU_FAULT_REPLUG:
        if (b->unplugged)
            start_session(b);
        b->unplugged = false;
        break;
    default: rc = -EINVAL; break;
    }
    pthread_mutex_unlock(&b->mu);
    return rc;
}

int emu_fault_parse(const char *word, emu_fault_t *out)
{
    static const struct {
        const char *w;
        emu_fault_t f;
    } names[] = {
        {"stall", EMU_FAULT_STALL},     {"resume", EMU_FAULT_RESUME},
        {"crc", EMU_FAULT_CORRUPT_CRC}, {"range", EMU_FAULT_OUT_OF_RANGE},
        {"jump", EMU_FAULT_JUMP},       {"gap", EMU_FAULT_SEQ_GAP},
        {"encoder", EMU_FAULT_ENCODER}, {"release", EMU_FAULT_DEADMAN_RELEASE},
        {"press", EMU_FAULT_DEADMAN_PRESS}, {"unplug", EMU_FAULT_UNPLUG},
        {"replug", EMU_FAULT_REPLUG},
    };
    for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++)
        if (strcmp(word, names[i].w) == 0) {
            *out = names[i].f;
            return 0;
        }
    return -EINVAL;
}

void emu_board_set_counts(emu_board_t *b, const int32_t counts[MASTER_JOINTS])
{
    pthread_mutex_lock(&b->mu);
    memcpy(b->counts, counts, sizeof(b->counts));
    pthread_mutex_unlock(&b->mu);
}

bool emu_board_unplugged(emu_board_t *b)
{
    pthread_mutex_lock(&b->mu);
    bool u = b->unplugged;
    pthread_mutex_unlock(&b->mu);
    return u;
}

void emu_board_identity(emu_board_t *b, master_identity_t *id)
{
    pthread_mutex_lock(&b->mu);
    id->version = MASTER_PKT_VERSION;
    id->num_joints = MASTER_JOINTS;
    id->firmware = b->cfg.firmware;
    id->rate_hz = (uint16_t)b->cfg.rate_hz;
    memcpy(id->model, b->model, sizeof(id->model));
    pthread_mutex_unlock(&b->mu);
}
