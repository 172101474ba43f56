/* The server's log of refused TARS_PLAN / TARS_COMMAND messages, rate-
 * limited per sender and reason: at most one line a second for each pair,
 * and the lines that were held back are counted in the next one (or in a
 * closing "N more" line once the flood stops). A client that heartbeats
 * with a key the server does not know (20 Hz) thus costs one line a
 * second, which still says who and why (docs/server.md). */
#ifndef TARS_SERVER_AUTH_LOG_H
#define TARS_SERVER_AUTH_LOG_H

#include <stddef.h>
#include <stdint.h>

#include "auth.h"

#define AUTH_LOG_SLOTS 32

typedef struct {
    char sender[AUTH_SENDER_MAX + 1];
    auth_code_t code;
    int64_t printed_us; /* last line printed for this pair */
    uint64_t held;      /* refusals since then, not printed */
    int used;
} auth_log_slot_t;

typedef struct {
    auth_log_slot_t slot[AUTH_LOG_SLOTS];
} auth_log_t;

void auth_log_init(auth_log_t *l);

/* A refusal at now_us (CLOCK_MONOTONIC). 1 and a line (no newline) to print,
 * or 0 when it is held back and counted. */
int auth_log_refused(auth_log_t *l, const auth_result_t *why, int64_t now_us, char *line,
                     size_t linelen);

/* Once a second or more often: a closing line for the first pair whose
 * held refusals are a second old ("auth: 24 more UNKNOWN_KEY from 'x' in
 * the last 1.0 s"). 1 and the line, or 0 when nothing is due; call until 0. */
int auth_log_flush(auth_log_t *l, int64_t now_us, char *line, size_t linelen);

#endif
