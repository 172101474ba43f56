/* Encoding of camera images for the wire: raw pass-through, JPEG through
 * TurboJPEG, and camera MJPEG passed through untouched. Runs on the
 * publisher thread (and, for a pair's right eye, the encoder's own worker),
 * never on the capture path. */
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

/* One eye's image, as encoder_encode takes it. */
typedef struct encoder_input {
    const uint8_t *data;
    size_t size;
    uint32_t width, height, stride, fourcc;
} encoder_input_t;

/* Both eyes of a pair, into slots 0 and 1: with JPEG the right eye is
 * compressed on the encoder's own thread while the caller compresses the
 * left (both done on return). 0, or the first eye's -errno. Not to be
 * called from two threads at once on one encoder. */
int encoder_encode_pair(encoder_t *e, const encoder_input_t in[2], encoded_image_t out[2]);

#endif
