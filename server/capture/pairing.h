/* pairing.h — the stereo matching decision, pure (no devices, no clock).
 *
 * Frames of the two cameras are offered one at a time, in arrival order.
 * Each camera's own timestamps increase, but the two cameras need not arrive
 * in timestamp order: one camera may deliver each frame later than a frame
 * period after its exposure (a slow USB bus, a camera's own latency; the
 * emulator's late_us), so its frame t arrives after the other camera's t+P.
 * The pairer therefore keeps a window of up to PAIR_WINDOW unmatched frames
 * per eye and pairs by timestamp, whatever the arrival order. Everything it
 * decides is counted, so unit tests can feed synthetic timestamps (skewed,
 * late, missing, out-of-tolerance) and check each decision.
 *
 * Rule: a left frame at tl and a right frame at tr pair when
 * |tr - tl| <= tolerance (the closest one when several do). A pending frame
 * of one eye is given up (unpaired) when the other eye has delivered a
 * frame later than it by more than the tolerance: that camera only gets
 * later. A new frame with no partner pending and none possible (the other
 * camera is already past it) is discarded. A tolerance below one frame
 * period (the default is half of it) makes the partner unique.
 *
 * Storage: the caller keeps PAIR_WINDOW image buffers per eye; pairer.slot
 * says, after each verdict, which one (KEEP: where to store the new frame;
 * MATCH: where the partner is). A slot is free again once its frame paired
 * or was given up.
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
    PAIR_KEEP,    /* new frame becomes the pending one: keep its image, wait for a partner */
    PAIR_MATCH,   /* new frame pairs with the pending one of the other eye: emit the pair */
    PAIR_DISCARD, /* new frame is too old to pair with anything still to come */
} pair_verdict_t;

/* Frames kept per eye while waiting for a partner: 8 periods of lateness at
 * the same rate (265 ms at 30 fps, 33 ms at 240 fps). */
#define PAIR_WINDOW 8

typedef struct pairer {
    int64_t tolerance_us;
    int n[2];                           /* pending frames per eye */
    int64_t pending_us[2][PAIR_WINDOW]; /* their capture timestamps, oldest first */
    int pending_slot[2][PAIR_WINDOW];   /* the caller's buffer holding each */
    bool have_last[2];
    int64_t last_us[2]; /* newest timestamp offered per eye */
    int slot;           /* of the last verdict (see above) */
    /* counters */
    int64_t pairs;
    int64_t unpaired[2]; /* frames per eye discarded without a partner */
} pairer_t;

void pairer_init(pairer_t *p, int64_t tolerance_us);

/* Offers a frame of eye (PAIR_LEFT/PAIR_RIGHT) captured at capture_us.
 * On PAIR_MATCH, *skew_us (if not NULL) is right - left and p->slot is the
 * partner's buffer; on PAIR_KEEP p->slot is the buffer to store the new
 * frame in. Pending frames made hopeless by this one (or pushed out of a
 * full window) are counted in unpaired[] of their eye. */
pair_verdict_t pairer_offer(pairer_t *p, int eye, int64_t capture_us, int64_t *skew_us);

/* Frames pending for both eyes. */
int pairer_pending(const pairer_t *p);

/* Forget the pending frames (e.g. a camera stopped); they count as unpaired. */
void pairer_flush(pairer_t *p);

/* Default tolerance: half the frame period of the slower camera, in µs.
 * fps <= 0 (unknown) counts as 30 fps. */
int64_t pairer_default_tolerance_us(double fps_left, double fps_right);

#ifdef __cplusplus
}
#endif
#endif
