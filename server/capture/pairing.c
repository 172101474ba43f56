/* pairing.c — the pure stereo matching decision; see pairing.h. */
#include "pairing.h"

#include <string.h>

void pairer_init(pairer_t *p, int64_t tolerance_us)
{
    memset(p, 0, sizeof *p);
    p->tolerance_us = tolerance_us < 0 ? 0 : tolerance_us;
}

pair_verdict_t pairer_offer(pairer_t *p, int eye, int64_t capture_us, int64_t *skew_us)
{
    eye = eye == PAIR_RIGHT ? PAIR_RIGHT : PAIR_LEFT;
    if (p->have && p->eye == eye) {
        /* A second frame of the same eye before any partner: the older one
         * lost its chance (the capture loop offers frames in timestamp order,
         * so its partner would have been offered before this frame). */
        p->unpaired[eye]++;
        p->have = false;
    }
    if (!p->have) {
        p->have = true;
        p->eye = eye;
        p->pending_us = capture_us;
        return PAIR_KEEP;
    }

    int64_t d = capture_us - p->pending_us; /* new - pending */
    if (d <= p->tolerance_us && d >= -p->tolerance_us) {
        if (skew_us)
            *skew_us = eye == PAIR_RIGHT ? d : -d; /* right - left */
        p->have = false;
        p->pairs++;
        return PAIR_MATCH;
    }
    if (d > p->tolerance_us) {
        /* The pending frame is older than anything the new frame's camera
         * will still deliver: drop it, keep the new one. */
        p->unpaired[p->eye]++;
        p->eye = eye;
        p->pending_us = capture_us;
        return PAIR_KEEP;
    }
    /* d < -tolerance: the new frame predates the pending one beyond the
     * tolerance; the pending one's camera will only get later. */
    p->unpaired[eye]++;
    return PAIR_DISCARD;
}

void pairer_flush(pairer_t *p)
{
    if (p->have)
        p->unpaired[p->eye]++;
    p->have = false;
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
