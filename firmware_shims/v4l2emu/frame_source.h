/* Frame sources: what a camera "sees". The producer thread asks its source
 * for one packed RGB24 picture per frame, then stamps the machine-readable
 * code (pattern_code.h) over the top 16 rows and converts to the negotiated
 * pixel format. A source never sees V4L2: new kinds (an image file, a scene
 * rendered with OSMesa) are a new table here plus a `source=` value in the
 * spec parser.
 *
 * Sources run on the device's producer thread only; they may allocate. */
#ifndef TARS_V4L2EMU_FRAME_SOURCE_H
#define TARS_V4L2EMU_FRAME_SOURCE_H

#include <stdint.h>

#include "emu_config.h"

struct emu_frame_info {
    uint32_t width, height; /* negotiated size; RGB stride is width * 3 */
    uint32_t sequence;      /* V4L2 sequence of this frame */
    int64_t timestamp_us;   /* its CLOCK_MONOTONIC capture time */
};

struct emu_source_ops {
    const char *name; /* the `source=` value (up to a ':' for arguments) */
    /* Prepares a stream at width x height. Returns 0 or -errno; *self is the
     * source's state, passed to render and stop. */
    int (*start)(void **self, const struct emu_dev_cfg *cfg, uint32_t width, uint32_t height);
    /* Draws one frame into rgb (width * height * 3 bytes). */
    void (*render)(void *self, const struct emu_frame_info *fi, uint8_t *rgb);
    /* Ends the stream; accepts NULL. */
    void (*stop)(void *self);
};

extern const struct emu_source_ops emu_source_pattern;
extern const struct emu_source_ops emu_source_image; /* image_source.c: "image:PATH" */
extern const struct emu_source_ops emu_source_scene; /* scene_source.c: "scene" */

/* The source for a `source=` value, or NULL. */
const struct emu_source_ops *emu_source_lookup(const char *spec);

#endif
