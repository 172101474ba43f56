/* Encoding of camera images for the wire: raw pass-through, JPEG through
 * TurboJPEG, and camera MJPEG passed through untouched. Runs on the
 * publisher thread, never on the capture path. */
#ifndef TARS_SERVER_ENCODE_H
#define TARS_SERVER_ENCODE_H

#include <stddef.h>
#include <stdint.h>

typedef enum { ENCODING_RAW = 0, ENCODING_JPEG = 1 } encoding_t;

typedef struct encoder encoder_t;

/* quality 1..100 (JPEG only). NULL + err on failure. */
encoder_t *encoder_create(encoding_t enc, int quality, char *err, size_t errlen);
void encoder_destroy(encoder_t *e);

typedef struct encoded_image {
    const uint8_t *data; /* valid until the next encode on this encoder (or the source's life) */
    size_t size;
    int jpeg; /* 1: data is a JPEG image; 0: raw as captured */
} encoded_image_t;

/* Encodes one image (fourcc V4L2_PIX_FMT_*: YUYV, RGB24, GREY, MJPEG/JPEG).
 * With ENCODING_RAW, or a compressed source, returns the source untouched.
 * slot selects one of two output buffers, so both eyes of a pair stay
 * valid together. 0 or -errno (-ENOTSUP for a format JPEG cannot take). */
int encoder_encode(encoder_t *e, int slot, const uint8_t *src, size_t size, uint32_t width,
                   uint32_t height, uint32_t stride, uint32_t fourcc, encoded_image_t *out);

#endif
