/* Master-arm calibration: encoder counts -> joint angles, plus the limits
 * the link enforces (docs/master_arm.md, "Calibration file").
 *
 *   master_calib_t cal;
 *   char err[256];
 *   if (master_calib_load("master.cal", &cal, err, sizeof err) != 0)
 *       fprintf(stderr, "tars-server: master calibration %s\n", err);
 *   double q = master_counts_to_rad(&cal.joint[0], counts);
 *
 * Functions return 0 or -errno with a one-line reason naming file:line:field
 * (docs/conventions.md). */
#ifndef TARS_MASTER_CALIB_H
#define TARS_MASTER_CALIB_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define MASTER_CALIB_JOINTS 6

typedef struct {
    int32_t counts_per_rev;  /* encoder counts per joint revolution, > 0 */
    int32_t zero;            /* counts at q = 0 */
    int direction;           /* +1, or -1 when the encoder counts against the joint */
    double min_rad, max_rad; /* valid range; a sample outside it is a fault */
    /* Single-turn absolute encoder: counts repeat every revolution, so the
     * angle is taken within one turn centred on the range (max - min must
     * not exceed one turn). false: multi-turn / incremental counts. */
    bool wrap;
} master_joint_calib_t;

typedef struct {
    int num_joints; /* MASTER_CALIB_JOINTS */
    master_joint_calib_t joint[MASTER_CALIB_JOINTS];
    double max_step_rad; /* largest plausible change of any joint between two samples */
    int max_seq_gap;     /* lost samples tolerated between two received ones */
    int timeout_ms;      /* no sample for this long: fault (one 100 Hz cycle by default) */
} master_calib_t;

/* 16384 counts/rev, zero 0, direction +1, the PUMA 560 joint limits of
 * DESIGN.md, no wrap, 5 deg/sample, gap 2, 10 ms. */
void master_calib_default(master_calib_t *c);

/* Parses a `key = value` file on top of master_calib_default(). -ENOENT etc.
 * from fopen, -EINVAL for a bad line/field/value (err: "PATH:LINE: FIELD:
 * reason"). Validates the result. */
int master_calib_load(const char *path, master_calib_t *c, char *err, size_t errlen);

/* Checks every field; -EINVAL with "FIELD: reason" in err. */
int master_calib_validate(const master_calib_t *c, char *err, size_t errlen);

double master_counts_to_rad(const master_joint_calib_t *j, int32_t counts);
bool master_angle_in_range(const master_joint_calib_t *j, double rad);

#endif
