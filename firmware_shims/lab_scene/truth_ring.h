/* The emulated robot's ground truth, shared between processes: a ring of
 * timestamped joint samples in POSIX shared memory, written by the PUMA
 * controller emulator at its servo rate and read by the filmed-lab camera
 * source (scene_source.c / lab_scene.cpp), which draws the arm where it
 * really was at each frame's V4L2 timestamp.
 *
 * One writer, any number of readers, no locks: every slot is a seqlock
 * (odd sequence while it is written), and the header's sample counter is
 * published after the slot. A reader never blocks the writer, and a reader
 * that loses a race with the writer retries or skips that slot.
 *
 * Plain C11, no dependencies beyond libc (librt is in glibc 2.34+), so the
 * controller emulator can compile truth_ring.c into its own binary.
 *
 * Writer:  r = tars_truth_ring_create("/tars-truth", err, sizeof err);
 *          tars_truth_ring_write(r, &(struct tars_truth_sample){t_us, {q..}, g});
 *          tars_truth_ring_destroy(r);   (unlinks the name)
 * Reader:  r = tars_truth_ring_open("/tars-truth", err, sizeof err);
 *          rc = tars_truth_ring_at(r, t_us, &s);   (interpolated at t_us)
 */
#ifndef TARS_TRUTH_RING_H
#define TARS_TRUTH_RING_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TARS_TRUTH_JOINTS 6
/* 8192 samples: 8 s at the emulator's 1 kHz, far more than the few frame
 * periods a camera source ever looks back. */
#define TARS_TRUTH_RING_SLOTS 8192u

struct tars_truth_sample {
    int64_t t_us;                   /* CLOCK_MONOTONIC, microseconds */
    double q[TARS_TRUTH_JOINTS];    /* joint angles, rad (the servo's measured q) */
    double gripper;                 /* 0 closed .. 1 open */
};

struct tars_truth_ring;

/* Writer side. Creates (or takes over, from a crashed run) the shared
 * memory object `name` ("/something", as shm_open wants it) and starts an
 * empty ring in it. NULL + a one-line reason in err on failure. */
struct tars_truth_ring *tars_truth_ring_create(const char *name, char *err, size_t errlen);

/* Appends one sample. Timestamps must not decrease (the reader
 * binary-searches them): returns -EINVAL for one older than the last. */
int tars_truth_ring_write(struct tars_truth_ring *r, const struct tars_truth_sample *s);

/* Reader side: maps an existing ring read-only. NULL + reason (e.g. "no
 * such ring: is the controller emulator running with --truth?") in err. */
struct tars_truth_ring *tars_truth_ring_open(const char *name, char *err, size_t errlen);

/* The state at t_us, linearly interpolated between the two samples around
 * it. Returns
 *   0          t_us lies within the ring's samples; *out is interpolated;
 *   -EAGAIN    t_us is newer than the newest sample; *out is the newest
 *              (the caller may wait for the writer's next tick);
 *   -ERANGE    t_us is older than the oldest sample kept; *out is the oldest;
 *   -ENODATA   no sample yet; *out untouched.
 * out->t_us is always the time the state belongs to (t_us when 0). */
int tars_truth_ring_at(struct tars_truth_ring *r, int64_t t_us, struct tars_truth_sample *out);

/* The newest sample: 0, or -ENODATA. */
int tars_truth_ring_latest(struct tars_truth_ring *r, struct tars_truth_sample *out);

/* Unmaps; the writer's destroy also unlinks the name. Accepts NULL. */
void tars_truth_ring_destroy(struct tars_truth_ring *r);

#ifdef __cplusplus
}
#endif

#endif
