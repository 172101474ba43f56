/* pairing.h — the stereo matching decision, pure (no devices, no clock).
 *
 * Frames of the two cameras are offered one at a time, in capture-timestamp
 * order where both are at hand. The pairer holds at most one pending
 * (unmatched) frame and decides, for each new frame, whether it completes a
 * pair, waits for its partner, or is too old to ever be paired. Everything
 * that is decided is also counted, so unit tests can feed synthetic
 * timestamps (skewed, missing, out-of-tolerance) and check each decision.
 *
 * Rule: a left frame at tl and a right frame at tr pair when
 * |tr - tl| <= tolerance. Each camera's timestamps increase, so when the new
 * frame is later than the pending one of the other eye by more than the
 * tolerance, the pending one can never be paired (its partner would have to
 * come from the past) and is discarded; when it is earlier by more than the
 * tolerance, the new frame itself is discarded. A tolerance below one frame
 * period (the default is half of it) makes the partner unique.
 */
#ifndef TARS_CAPTURE_PAIRING_H
#define TARS_CAPTURE_PAIRING_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { PAIR_LEFT = 0, PAIR_RIGHT = 1 };

typedef enum pair_verdict {
    PAIR_KEEP,     /* new frame becomes the pending one: keep its image, wait for a partner */
    PAIR_MATCH,    /* new frame pairs with the pending one of the other eye: emit the pair */
    PAIR_DISCARD,  /* new frame is too old to pair with anything still to come */
} pair_verdict_t;

typedef struct pairer {
    int64_t tolerance_us;
    bool have;          /* a frame is pending */
    int eye;            /* PAIR_LEFT / PAIR_RIGHT of the pending frame */
    int64_t pending_us; /* its capture timestamp */
    /* counters */
    int64_t pairs;
    int64_t unpaired[2]; /* frames per eye discarded without a partner */
} pairer_t;

void pairer_init(pairer_t *p, int64_t tolerance_us);

/* Offers a frame of eye (PAIR_LEFT/PAIR_RIGHT) captured at capture_us.
 * On PAIR_MATCH, *skew_us (if not NULL) is right - left and the pairer is
 * empty again. A pending frame replaced or made hopeless by this one is
 * counted in unpaired[] of its eye. */
pair_verdict_t pairer_offer(pairer_t *p, int eye, int64_t capture_us, int64_t *skew_us);

/* Forget the pending frame (e.g. a camera stopped); it counts as unpaired. */
void pairer_flush(pairer_t *p);

/* Default tolerance: half the frame period of the slower camera, in µs.
 * fps <= 0 (unknown) counts as 30 fps. */
int64_t pairer_default_tolerance_us(double fps_left, double fps_right);

#ifdef __cplusplus
}
#endif
#endif
