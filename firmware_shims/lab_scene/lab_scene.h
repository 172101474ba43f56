/* libtars_lab_scene.so: the emulated lab as one camera films it. C ABI over
 * C++ (tars_render, tars_kin, OSMesa), so the V4L2 emulator, which is plain C
 * and preloaded into C programs, can dlopen it for `source=scene`
 * (firmware_shims/v4l2emu/scene_source.c) without linking C++ itself.
 *
 * A frame shows the PUMA 560 at its ground-truth joint state at the frame's
 * timestamp (read from a truth ring, truth_ring.h), the scene objects of a
 * scene file, a textured floor and walls, through a ground-truth calibration
 * (ROS camera_info + T_camera_base, distortion included), with vignetting
 * and seeded Gaussian sensor noise. It deliberately does not look like the
 * client's overlay (shaded grey metal, not the blue/orange roles), so the
 * overlay can be seen, and measured, sitting on it. See docs/lab_scene.md.
 *
 * Threads: a scene owns one GL context; create, render and destroy must be
 * called from one thread (the camera's producer thread). */
#ifndef TARS_LAB_SCENE_H
#define TARS_LAB_SCENE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

struct tars_lab_scene_cfg {
    const char *calib;      /* ROS camera_info YAML (required) */
    const char *pose;       /* T_camera_base YAML (required) */
    const char *truth;      /* truth ring name, "/tars-truth" (required) */
    const char *scene;      /* scene objects YAML, or NULL/"" for none */
    uint32_t width, height; /* output size; the calibration is scaled to it */
    double noise_sigma; /* sensor noise, grey levels (std dev); 0 = none */
    uint64_t seed;      /* noise seed: same seed + sequence = same noise */
    int marker;         /* 1: the registration marker plate on the gripper
                         * (client/calib/flange_marker.hpp), a chessboard */
};

struct tars_lab_scene;

/* Loads calibration and scene, makes the GL context and precomputes the
 * static background. NULL + a one-line reason naming the file/field in err.
 * A truth ring that does not exist yet is not an error: it is looked for
 * again while streaming, and until then the lab is filmed without the arm. */
struct tars_lab_scene *tars_lab_scene_create(const struct tars_lab_scene_cfg *cfg, char *err,
                                             size_t errlen);

/* Draws the frame exposed at t_us (CLOCK_MONOTONIC) with V4L2 sequence
 * `sequence` into rgb (width * height * 3, packed RGB24). Waits up to 3 ms
 * for the truth ring to reach t_us, then extrapolates its last 10 ms (up to
 * 60 ms ahead, for slow writers). Returns 0 when the arm was drawn at its
 * state at t_us (interpolated or extrapolated), 1 when it was drawn at the
 * nearest state the ring had (ring too far behind or ahead), 2 when no arm
 * was drawn (no ring yet), or -errno when drawing failed (rgb then holds
 * the background). */
int tars_lab_scene_render(struct tars_lab_scene *s, int64_t t_us, uint32_t sequence, uint8_t *rgb);

/* The ground truth of a frame: per pixel (width * height, row-major, pixel
 * centres, the calibrated lens) the camera-frame z in metres of the nearest
 * surface, +inf where the ray leaves the room (z may be NULL), and what it
 * is (id may be NULL): 0 the room, 1..7 the arm's links and gripper, the
 * scene file's ids for objects. _truth uses the truth ring's state at t_us
 * as render() does (same return codes); _truth_at_pose takes the joints
 * (rad; q NULL: no arm) and returns 0 or -errno. */
int tars_lab_scene_truth(struct tars_lab_scene *s, int64_t t_us, float *z, uint8_t *id);
int tars_lab_scene_truth_at_pose(struct tars_lab_scene *s, const double q[6], double gripper,
                                 float *z, uint8_t *id);

void tars_lab_scene_destroy(struct tars_lab_scene *s);

/* The three entry points by name, for dlopen users. */
typedef struct tars_lab_scene *(*tars_lab_scene_create_fn)(const struct tars_lab_scene_cfg *,
                                                           char *, size_t);
typedef int (*tars_lab_scene_render_fn)(struct tars_lab_scene *, int64_t, uint32_t, uint8_t *);
typedef void (*tars_lab_scene_destroy_fn)(struct tars_lab_scene *);

#ifdef __cplusplus
}
#endif

#endif
