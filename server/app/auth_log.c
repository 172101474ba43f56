/* Refusal log rate-limited per (sender, reason): auth_log.h. */
#include "auth_log.h"

#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#define PERIOD_US 1000000

void auth_log_init(auth_log_t *l)
{
    memset(l, 0, sizeof *l);
}

/* The pair's slot; a new pair takes a free slot or the one printed longest
 * ago (its held count is then lost: only with > 32 pairs active at once). */
static auth_log_slot_t *slot_for(auth_log_t *l, const auth_result_t *why)
{
    auth_log_slot_t *oldest = &l->slot[0];
    for (int i = 0; i < AUTH_LOG_SLOTS; i++) {
        auth_log_slot_t *s = &l->slot[i];
        if (s->used && s->code == why->code && !strcmp(s->sender, why->sender))
            return s;
        if (!s->used || (oldest->used && s->printed_us < oldest->printed_us))
            oldest = s;
    }
    memset(oldest, 0, sizeof *oldest);
    oldest->used = 1;
    oldest->code = why->code;
    snprintf(oldest->sender, sizeof oldest->sender, "%s", why->sender);
    oldest->printed_us = INT64_MIN;
    return oldest;
}

int auth_log_refused(auth_log_t *l, const auth_result_t *why, int64_t now_us, char *line,
                     size_t linelen)
{
    auth_log_slot_t *s = slot_for(l, why);
    if (s->printed_us != INT64_MIN && now_us - s->printed_us < PERIOD_US) {
        s->held++;
        return 0;
    }
    if (s->held)
        snprintf(line, linelen,
                 "auth: %s (and %" PRIu64 " more like it from '%s' in the "
                 "last %.1f s)",
                 why->reason, s->held, s->sender, (double)(now_us - s->printed_us) / 1e6);
    else
        snprintf(line, linelen, "auth: %s", why->reason);
    s->held = 0;
    s->printed_us = now_us;
    return 1;
}

int auth_log_flush(auth_log_t *l, int64_t now_us, char *line, size_t linelen)
{
    for (int i = 0; i < AUTH_LOG_SLOTS; i++) {
        auth_log_slot_t *s = &l->slot[i];
        if (!s->used || !s->held || now_us - s->printed_us < PERIOD_US)
            continue;
        snprintf(line, linelen, "auth: %" PRIu64 " more %s from '%s' in the last %.1f s", s->held,
                 auth_code_name(s->code), s->sender, (double)(now_us - s->printed_us) / 1e6);
        s->held = 0;
        s->printed_us = now_us;
        return 1;
    }
    return 0;
}
