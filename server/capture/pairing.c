/* pairing.c — the pure stereo matching decision; see pairing.h. */
#include "pairing.h"

#include <string.h>

void pairer_init(pairer_t *p, int64_t tolerance_us)
{
    memset(p, 0, sizeof *p);
    p->tolerance_us = tolerance_us < 0 ? 0 : tolerance_us;
}

/* Removes the first k pending frames of eye; counted unpaired if `lost`. */
static void drop_first(pairer_t *p, int eye, int k, bool lost)
{
    if (lost)
        p->unpaired[eye] += k;
    p->n[eye] -= k;
    memmove(p->pending_us[eye], p->pending_us[eye] + k, sizeof(int64_t) * (size_t)p->n[eye]);
    memmove(p->pending_slot[eye], p->pending_slot[eye] + k, sizeof(int) * (size_t)p->n[eye]);
}

/* A buffer of eye that no pending frame uses. */
static int free_slot(const pairer_t *p, int eye)
{
    for (int s = 0; s < PAIR_WINDOW; s++) {
        bool used = false;
        for (int i = 0; i < p->n[eye] && !used; i++)
            used = p->pending_slot[eye][i] == s;
        if (!used)
            return s;
    }
    return 0; /* not reached: at most PAIR_WINDOW - 1 are pending here */
}

pair_verdict_t pairer_offer(pairer_t *p, int eye, int64_t capture_us, int64_t *skew_us)
{
    eye = eye == PAIR_RIGHT ? PAIR_RIGHT : PAIR_LEFT;
    const int other = !eye;
    const int64_t tol = p->tolerance_us;

    /* Frames of the other eye older than this one by more than the
     * tolerance: this camera only gets later, and none of its pending
     * frames matched them when they came, so nothing ever will. */
    int k = 0;
    while (k < p->n[other] && p->pending_us[other][k] < capture_us - tol)
        k++;
    drop_first(p, other, k, true);

    /* The closest partner within the tolerance. */
    int best = -1;
    int64_t best_d = 0;
    for (int i = 0; i < p->n[other]; i++) {
        int64_t d = capture_us - p->pending_us[other][i];
        int64_t a = d < 0 ? -d : d;
        if (a <= tol && (best < 0 || a < best_d)) {
            best = i;
            best_d = a;
        }
    }
    p->have_last[eye] = true;
    p->last_us[eye] = capture_us;
    if (best >= 0) {
        int64_t d = capture_us - p->pending_us[other][best]; /* new - partner */
        if (skew_us)
            *skew_us = eye == PAIR_RIGHT ? d : -d; /* right - left */
        p->slot = p->pending_slot[other][best];
        /* Older frames of the other eye than the partner lost their chance:
         * this eye is past them now. The partner leaves without counting. */
        drop_first(p, other, best, true);
        drop_first(p, other, 1, false);
        p->pairs++;
        return PAIR_MATCH;
    }
    /* No partner now, and none can come: the other camera is past it. */
    if (p->have_last[other] && p->last_us[other] > capture_us + tol) {
        p->unpaired[eye]++;
        return PAIR_DISCARD;
    }
    if (p->n[eye] == PAIR_WINDOW)
        drop_first(p, eye, 1, true); /* the window is full: the oldest goes */
    p->slot = free_slot(p, eye);
    p->pending_us[eye][p->n[eye]] = capture_us;
    p->pending_slot[eye][p->n[eye]] = p->slot;
    p->n[eye]++;
    return PAIR_KEEP;
}

int pairer_pending(const pairer_t *p)
{
    return p->n[0] + p->n[1];
}

void pairer_flush(pairer_t *p)
{
    for (int e = 0; e < 2; e++)
        drop_first(p, e, p->n[e], true);
}

int64_t pairer_default_tolerance_us(double fps_left, double fps_right)
{
    double fps = 30.0;
    if (fps_left > 0 && fps_right > 0)
        fps = fps_left < fps_right ? fps_left : fps_right;
    else if (fps_left > 0)
        fps = fps_left;
    else if (fps_right > 0)
        fps = fps_right;
    return (int64_t)(1e6 / fps / 2.0);
}
