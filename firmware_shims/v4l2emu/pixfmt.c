/* Pixel formats: the sizes a driver reports and the conversion of a source's
 * RGB24 picture into what the application negotiated. */
#include "emu.h"

#include <stdlib.h>
#include <string.h>
#include <linux/videodev2.h>
#include <turbojpeg.h>

#define JPEG_QUALITY 85
#define JPEG_SUBSAMP TJSAMP_422 /* what UVC cameras send */

struct emu_encoder {
    tjhandle tj; /* created on first MJPEG frame */
};

void emu_pixfmt_sizes(uint32_t fourcc, uint32_t w, uint32_t h, uint32_t *bpl, uint32_t *size)
{
    switch (fourcc) {
    case V4L2_PIX_FMT_YUYV:
        *bpl = w * 2;
        *size = *bpl * h;
        break;
    case V4L2_PIX_FMT_RGB24:
        *bpl = w * 3;
        *size = *bpl * h;
        break;
    case V4L2_PIX_FMT_GREY:
        *bpl = w;
        *size = w * h;
        break;
    case V4L2_PIX_FMT_MJPEG:
    default:
        /* compressed: no line pitch; worst case so a frame always fits */
        *bpl = 0;
        *size = (uint32_t)tjBufSize((int)w, (int)h, JPEG_SUBSAMP);
        break;
    }
}

struct emu_encoder *emu_encoder_create(void)
{
    return calloc(1, sizeof(struct emu_encoder));
}

void emu_encoder_destroy(struct emu_encoder *e)
{
    if (!e)
        return;
    if (e->tj)
        tjDestroy(e->tj);
    free(e);
}

/* BT.601 limited range ("studio swing"), what UVC YUYV cameras send and what
 * OpenCV's COLOR_YUV2RGB_YUYV expects. */
static inline uint8_t rgb_y(int r, int g, int b)
{
    return (uint8_t)(((66 * r + 129 * g + 25 * b + 128) >> 8) + 16);
}

static void to_yuyv(const uint8_t *rgb, uint32_t w, uint32_t h, uint8_t *dst)
{
    for (uint32_t y = 0; y < h; y++) {
        const uint8_t *s = rgb + (size_t)y * w * 3;
        uint8_t *d = dst + (size_t)y * w * 2;
        for (uint32_t x = 0; x + 1 < w; x += 2, s += 6, d += 4) {
            int r0 = s[0], g0 = s[1], b0 = s[2], r1 = s[3], g1 = s[4], b1 = s[5];
            int r = r0 + r1, g = g0 + g1, b = b0 + b1; /* pair sums for chroma */
            d[0] = rgb_y(r0, g0, b0);
            d[1] = (uint8_t)(((-38 * r - 74 * g + 112 * b + 256) >> 9) + 128);
            d[2] = rgb_y(r1, g1, b1);
            d[3] = (uint8_t)(((112 * r - 94 * g - 18 * b + 256) >> 9) + 128);
        }
    }
}

static void to_grey(const uint8_t *rgb, uint32_t w, uint32_t h, uint8_t *dst)
{
    size_t n = (size_t)w * h;
    for (size_t i = 0; i < n; i++, rgb += 3)
        dst[i] = (uint8_t)((77 * rgb[0] + 150 * rgb[1] + 29 * rgb[2] + 128) >> 8);
}

uint32_t emu_encode(struct emu_encoder *e, uint32_t fourcc, const uint8_t *rgb, uint32_t w,
                    uint32_t h, uint8_t *dst, size_t cap)
{
    uint32_t bpl, size;
    emu_pixfmt_sizes(fourcc, w, h, &bpl, &size);
    if (cap < size)
        return 0;
    switch (fourcc) {
    case V4L2_PIX_FMT_YUYV:
        to_yuyv(rgb, w, h, dst);
        return size;
    case V4L2_PIX_FMT_RGB24:
        memcpy(dst, rgb, size);
        return size;
    case V4L2_PIX_FMT_GREY:
        to_grey(rgb, w, h, dst);
        return size;
    case V4L2_PIX_FMT_MJPEG: {
        if (!e->tj && !(e->tj = tjInitCompress()))
            return 0;
        unsigned char *out = dst;
        unsigned long len = cap;
        /* NOREALLOC: dst is the mmap'ed buffer, sized by tjBufSize() */
        if (tjCompress2(e->tj, rgb, (int)w, (int)w * 3, (int)h, TJPF_RGB, &out, &len, JPEG_SUBSAMP,
                        JPEG_QUALITY, TJFLAG_NOREALLOC | TJFLAG_FASTDCT) != 0)
            return 0;
        return (uint32_t)len;
    }
    default:
        return 0;
    }
}
