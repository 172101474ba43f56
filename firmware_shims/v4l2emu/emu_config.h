/* Configuration of the emulated cameras: one spec per device,
 * `PATH?key=value&key=value`, from TARS_V4L2EMU (`;`-separated) and/or the file
 * named by TARS_V4L2EMU_CONFIG (one spec a line, `#` comments).
 *
 * Pure code: no I/O, no globals, no allocation, so the test suite links it
 * directly and the preload library can run it in early process start.
 * New keys (fault injection, image sources) are one row in the key table of
 * emu_config.c plus a field here. */
#ifndef TARS_V4L2EMU_CONFIG_H
#define TARS_V4L2EMU_CONFIG_H

#include <stddef.h>
#include <stdint.h>

#define EMU_MAX_DEVICES 16
#define EMU_MAX_FORMATS 8
#define EMU_MAX_SIZES 8
#define EMU_MAX_RATES 8
#define EMU_PATH_MAX 256
#define EMU_NAME_MAX 32 /* v4l2_capability.card is 32 bytes */
#define EMU_SOURCE_MAX 256 /* "image:" + an absolute file path */

/* A frame interval (seconds per frame), as V4L2's struct v4l2_fract. */
struct emu_interval {
    uint32_t num;
    uint32_t den;
};

/* What the node is, as QUERYCAP reports it (caps=). Only CAPTURE streams;
 * the others exist so that users' "not a camera" errors can be tested. */
enum emu_kind {
    EMU_KIND_CAPTURE = 0, /* caps=capture (default): a camera */
    EMU_KIND_OUTPUT,      /* caps=output: a video output device */
    EMU_KIND_M2M,         /* caps=m2m: a memory-to-memory codec */
    EMU_KIND_META,        /* caps=meta: a metadata capture node, as UVC's second node */
};

struct emu_size {
    uint32_t width;
    uint32_t height;
};

struct emu_dev_cfg {
    char path[EMU_PATH_MAX];
    int index; /* position among all specs: bus_info "platform:tars-emu-N" */
    int ok;    /* 0: malformed, opens of path fail with ENODEV */

    uint32_t width, height;            /* default format */
    struct emu_interval interval;      /* default frame interval */
    uint32_t formats[EMU_MAX_FORMATS]; /* fourccs, first is the default */
    int nformats;
    char name[EMU_NAME_MAX];     /* card name */
    int64_t phase_us;            /* offset of the frame grid on CLOCK_MONOTONIC */
    int hue;                     /* 0..359: background hue of the test pattern */
    char source[EMU_SOURCE_MAX]; /* frame source: "pattern", "image:PATH" or "scene" */
    /* source=scene (scene_source.c, docs/lab_scene.md): ground-truth camera_info
     * and pose files, the controller's truth ring, an optional scene objects
     * file (each "" when not given) and the sensor noise (grey levels). */
    char calib[EMU_SOURCE_MAX], pose[EMU_SOURCE_MAX], truth[EMU_SOURCE_MAX], scene[EMU_SOURCE_MAX];
    double noise;
    int marker;                  /* marker=1: the flange marker plate is filmed */
    enum emu_kind kind;          /* what QUERYCAP says the node is (caps=) */

    /* Fault injection (docs/v4l2emu.md, "Faults"); 0 = off unless noted. */
    uint32_t drop_ppm;        /* drop=P: probability per frame, in parts per million */
    uint32_t drop_every;      /* drop_every=N: frames N-1, 2N-1, ... of a stream are dropped */
    int64_t late_us;          /* late_us=U: each frame is done U us after its timestamp */
    int64_t jitter_us;        /* jitter_us=J: timestamp and delivery moved by uniform [-J, J] */
    uint64_t seed;            /* seed=S: the random draws of drop and jitter */
    uint32_t error_every;     /* error_every=N: every Nth buffer comes back V4L2_BUF_FLAG_ERROR */
    int64_t unplug_after;     /* unplug_after=N: the device disappears instead of frame N; -1 never */
    int64_t replug_after_ms;  /* replug_after_ms=M: opens work again M ms after the unplug; -1 never */
    int64_t slow_dqbuf_us;    /* slow_dqbuf_us=U: a DQBUF that returns a buffer takes U us more */

    /* What ENUM_FRAMESIZES / ENUM_FRAMEINTERVALS list (filled by the parser:
     * the standard set plus the configured one, sorted). */
    struct emu_size sizes[EMU_MAX_SIZES];
    int nsizes;
    struct emu_interval rates[EMU_MAX_RATES]; /* shortest interval first */
    int nrates;
};

struct emu_config {
    struct emu_dev_cfg dev[EMU_MAX_DEVICES];
    int ndev;
    uint64_t scope_hash; /* FNV-1a of the configuration text (see docs) */
};

/* Parses one spec into *out (index is stored as given). Returns 0, or
 * -EINVAL with a reason naming the key at fault in err ("key \"fps\": ...").
 * Even on error out->path holds the path when one could be read, so the
 * caller can make that path fail with ENODEV. */
int emu_config_parse_spec(const char *spec, size_t len, int index, struct emu_dev_cfg *out,
                          char *err, size_t errlen);

/* Line sink for problems found while loading: one line, no newline. */
typedef void (*emu_config_report_fn)(void *ctx, const char *line);

/* Builds the configuration from the two sources (either may be NULL):
 * env_specs is the value of TARS_V4L2EMU, file_text the contents of the file
 * named file_name. Every malformed spec is reported as one line naming the
 * variable, the spec and the key, and kept with ok = 0. */
void emu_config_load(struct emu_config *cfg, const char *env_specs, const char *file_name,
                     const char *file_text, emu_config_report_fn report, void *ctx);

/* The entry for path, or NULL if path is not emulated. */
const struct emu_dev_cfg *emu_config_find(const struct emu_config *cfg, const char *path);

/* Format names as written in specs: YUYV, RGB24 (or RGB3), GREY, MJPG (or MJPEG).
 * Returns the fourcc, or 0 if unknown. */
uint32_t emu_config_format_from_name(const char *name, size_t len);

#endif
