/* JPEG encoding with TurboJPEG. YUYV is compressed straight from its planes
 * (4:2:2 subsampling, no colour conversion), RGB24 and GREY directly. */
#include "encode.h"

#include <errno.h>
#include <linux/videodev2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <turbojpeg.h>

struct encoder {
    encoding_t enc;
    int quality;
    tjhandle tj;
    unsigned char *out[2]; /* tjAlloc'd for the worst case of the image size */
    unsigned long out_cap[2];
    unsigned long out_size[2];
    uint8_t *planes; /* Y, U, V planes for YUYV input */
    size_t planes_size;
};

encoder_t *encoder_create(encoding_t enc, int quality, char *err, size_t errlen)
{
    if (enc == ENCODING_JPEG && (quality < 1 || quality > 100)) {
        snprintf(err, errlen, "jpeg_quality: %d is not 1..100", quality);
        return NULL;
    }
    encoder_t *e = calloc(1, sizeof *e);
    if (!e) {
        snprintf(err, errlen, "encoder: out of memory");
        return NULL;
    }
    e->enc = enc;
    e->quality = quality;
    if (enc == ENCODING_JPEG) {
        e->tj = tjInitCompress();
        if (!e->tj) {
            snprintf(err, errlen, "TurboJPEG: %s", tjGetErrorStr2(NULL));
            free(e);
            return NULL;
        }
    }
    return e;
}

void encoder_destroy(encoder_t *e)
{
    if (!e)
        return;
    if (e->tj)
        tjDestroy(e->tj);
    for (int i = 0; i < 2; i++)
        tjFree(e->out[i]);
    free(e->planes);
    free(e);
}

/* YUYV (Y0 U Y1 V) -> planar Y (w*h), U and V (w/2*h each). */
static int split_yuyv(encoder_t *e, const uint8_t *src, uint32_t w, uint32_t h, uint32_t stride)
{
    size_t need = (size_t)w * h * 2;
    if (need > e->planes_size) {
        uint8_t *p = realloc(e->planes, need);
        if (!p)
            return -ENOMEM;
        e->planes = p;
        e->planes_size = need;
    }
    uint8_t *y = e->planes, *u = y + (size_t)w * h, *v = u + (size_t)w / 2 * h;
    for (uint32_t r = 0; r < h; r++) {
        const uint8_t *s = src + (size_t)r * stride;
        for (uint32_t c = 0; c < w / 2; c++, s += 4) {
            *y++ = s[0];
            *u++ = s[1];
            *y++ = s[2];
            *v++ = s[3];
        }
    }
    return 0;
}

int encoder_encode(encoder_t *e, int slot, const uint8_t *src, size_t size, uint32_t width,
                   uint32_t height, uint32_t stride, uint32_t fourcc, encoded_image_t *out)
{
    int compressed = fourcc == V4L2_PIX_FMT_MJPEG || fourcc == V4L2_PIX_FMT_JPEG;
    if (e->enc == ENCODING_RAW || compressed) {
        /* Camera MJPEG goes out as the camera made it: re-encoding would cost
         * time and quality for nothing. */
        out->data = src;
        out->size = size;
        out->jpeg = compressed;
        return 0;
    }
    if (slot < 0 || slot > 1)
        return -EINVAL;
    int rc;
    /* Worst-case output buffers, allocated once per size: TurboJPEG never
     * reallocates them (TJFLAG_NOREALLOC), so nothing is allocated per frame. */
    unsigned long cap = tjBufSize((int)width, (int)height, TJSAMP_422);
    if (cap == (unsigned long)-1)
        return -EINVAL;
    if (e->out_cap[slot] < cap) {
        tjFree(e->out[slot]);
        e->out[slot] = tjAlloc((int)cap);
        e->out_cap[slot] = e->out[slot] ? cap : 0;
        if (!e->out[slot])
            return -ENOMEM;
    }
    e->out_size[slot] = e->out_cap[slot];
    const int flags = TJFLAG_FASTDCT | TJFLAG_NOREALLOC;
    if (fourcc == V4L2_PIX_FMT_YUYV) {
        if (width % 2 || (size_t)stride * height > size)
            return -EINVAL;
        if ((rc = split_yuyv(e, src, width, height, stride)) < 0)
            return rc;
        const unsigned char *planes[3] = {e->planes, e->planes + (size_t)width * height,
                                          e->planes + (size_t)width * height * 3 / 2};
        int strides[3] = {(int)width, (int)width / 2, (int)width / 2};
        rc = tjCompressFromYUVPlanes(e->tj, planes, (int)width, strides, (int)height, TJSAMP_422,
                                     &e->out[slot], &e->out_size[slot], e->quality, flags);
    } else if (fourcc == V4L2_PIX_FMT_RGB24 || fourcc == V4L2_PIX_FMT_GREY) {
        int grey = fourcc == V4L2_PIX_FMT_GREY;
        if ((size_t)stride * height > size)
            return -EINVAL;
        rc = tjCompress2(e->tj, src, (int)width, (int)stride, (int)height,
                         grey ? TJPF_GRAY : TJPF_RGB, &e->out[slot], &e->out_size[slot],
                         grey ? TJSAMP_GRAY : TJSAMP_420, e->quality, flags);
    } else {
        return -ENOTSUP;
    }
    if (rc != 0)
        return -EIO;
    out->data = e->out[slot];
    out->size = e->out_size[slot];
    out->jpeg = 1;
    return 0;
}
