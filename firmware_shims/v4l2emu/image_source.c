/* The image-file frame source (`source=image:PATH`): the camera "sees" one
 * still picture, e.g. a photo of the lab, so consumers can be tested on
 * real image content rather than colour bars.
 *
 * Formats: binary PPM (P6, maxval 255) by a small reader here, and JPEG
 * through TurboJPEG, which the emulator links already for MJPEG. PNG is not
 * read: libpng is no dependency of the project and one lossless format
 * (PPM, `convert x.png x.ppm`) is enough for fixtures.
 *
 * The picture is fitted to the negotiated size once per stream as a camera
 * lens would frame it: scaled to cover the whole frame (aspect ratio kept,
 * bilinear), then centred and cropped. At the picture's own size the frame
 * is its pixels exactly. The producer stamps the frame code over the top 16
 * rows afterwards, as for every source. */
#include "emu.h"
#include "frame_source.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <turbojpeg.h>

#define IMAGE_FILE_MAX (64u << 20)
#define IMAGE_DIM_MAX 16384

struct image {
    uint32_t w, h;
    uint8_t *frame; /* the fitted picture, w * h * 3 */
};

/* Whole file into a malloc'ed buffer. Returns 0 or -errno. */
static int read_file(const char *path, uint8_t **out, size_t *len)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return -errno;
    size_t cap = 1 << 16, n = 0;
    uint8_t *buf = malloc(cap);
    int rc = buf ? 0 : -ENOMEM;
    while (rc == 0) {
        if (n == cap) {
            if (cap >= IMAGE_FILE_MAX) {
                rc = -EFBIG;
                break;
            }
            uint8_t *nb = realloc(buf, cap * 2);
            if (!nb) {
                rc = -ENOMEM;
                break;
            }
            buf = nb;
            cap *= 2;
        }
        ssize_t r = read(fd, buf + n, cap - n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            rc = -errno;
        else if (r == 0)
            break;
        else
            n += (size_t)r;
    }
    close(fd);
    if (rc) {
        free(buf);
        return rc;
    }
    *out = buf;
    *len = n;
    return 0;
}

/* Next header token of a PPM (numbers separated by blanks, # comments). */
static int ppm_number(const uint8_t *p, size_t len, size_t *pos, uint32_t *out)
{
    size_t i = *pos;
    for (;;) {
        while (i < len && (p[i] == ' ' || p[i] == '\t' || p[i] == '\r' || p[i] == '\n'))
            i++;
        if (i < len && p[i] == '#') {
            while (i < len && p[i] != '\n')
                i++;
            continue;
        }
        break;
    }
    uint32_t v = 0;
    size_t start = i;
    while (i < len && p[i] >= '0' && p[i] <= '9' && v < 1000000)
        v = v * 10 + (uint32_t)(p[i++] - '0');
    if (i == start)
        return -EINVAL;
    *pos = i;
    *out = v;
    return 0;
}

/* P6 with maxval 255 into packed RGB24. */
static int decode_ppm(const uint8_t *p, size_t len, uint8_t **rgb, uint32_t *w, uint32_t *h)
{
    size_t pos = 2;
    uint32_t maxval;
    if (ppm_number(p, len, &pos, w) || ppm_number(p, len, &pos, h) ||
        ppm_number(p, len, &pos, &maxval))
        return -EINVAL;
    pos++; /* the single blank after maxval */
    if (maxval != 255 || *w == 0 || *h == 0 || *w > IMAGE_DIM_MAX || *h > IMAGE_DIM_MAX)
        return -ENOTSUP;
    size_t n = (size_t)*w * *h * 3;
    if (pos > len || len - pos < n)
        return -EINVAL; /* truncated */
    *rgb = malloc(n);
    if (!*rgb)
        return -ENOMEM;
    memcpy(*rgb, p + pos, n);
    return 0;
}

static int decode_jpeg(const uint8_t *p, size_t len, uint8_t **rgb, uint32_t *w, uint32_t *h)
{
    tjhandle tj = tjInitDecompress();
    int iw, ih, sub, cs, rc = -EINVAL;
    if (!tj)
        return -ENOMEM;
    if (tjDecompressHeader3(tj, p, (unsigned long)len, &iw, &ih, &sub, &cs) == 0 && iw > 0 &&
        ih > 0 && iw <= IMAGE_DIM_MAX && ih <= IMAGE_DIM_MAX) {
        *rgb = malloc((size_t)iw * ih * 3);
        rc = -ENOMEM;
        if (*rgb) {
            rc = 0;
            if (tjDecompress2(tj, p, (unsigned long)len, *rgb, iw, iw * 3, ih, TJPF_RGB, 0) != 0) {
                free(*rgb);
                *rgb = NULL;
                rc = -EINVAL;
            }
        }
    }
    tjDestroy(tj);
    *w = (uint32_t)iw;
    *h = (uint32_t)ih;
    return rc;
}

/* Scale src (sw x sh) to cover dst (dw x dh), centred, bilinear. At equal
 * sizes every sample falls on a pixel centre, so the copy is exact. */
static void fit_cover(const uint8_t *src, uint32_t sw, uint32_t sh, uint8_t *dst, uint32_t dw,
                      uint32_t dh)
{
    double sx = (double)sw / dw, sy = (double)sh / dh;
    double s = sx < sy ? sx : sy; /* source pixels per frame pixel */
    double ox = (sw - s * dw) / 2, oy = (sh - s * dh) / 2;
    for (uint32_t y = 0; y < dh; y++) {
        double fy = oy + (y + 0.5) * s - 0.5;
        if (fy < 0)
            fy = 0;
        uint32_t y0 = (uint32_t)fy, y1 = y0 + 1 < sh ? y0 + 1 : y0;
        double wy = fy - y0;
        for (uint32_t x = 0; x < dw; x++) {
            double fx = ox + (x + 0.5) * s - 0.5;
            if (fx < 0)
                fx = 0;
            uint32_t x0 = (uint32_t)fx, x1 = x0 + 1 < sw ? x0 + 1 : x0;
            double wx = fx - x0;
            const uint8_t *a = src + ((size_t)y0 * sw + x0) * 3, *b = src + ((size_t)y0 * sw + x1) * 3;
            const uint8_t *c = src + ((size_t)y1 * sw + x0) * 3, *e = src + ((size_t)y1 * sw + x1) * 3;
            uint8_t *o = dst + ((size_t)y * dw + x) * 3;
            for (int k = 0; k < 3; k++) {
                double top = a[k] + (b[k] - a[k]) * wx, bot = c[k] + (e[k] - c[k]) * wx;
                o[k] = (uint8_t)(top + (bot - top) * wy + 0.5);
            }
        }
    }
}

static int image_start(void **self, const struct emu_dev_cfg *cfg, uint32_t width, uint32_t height)
{
    const char *path = cfg->source + strlen("image:");
    uint8_t *file = NULL, *pic = NULL;
    size_t len = 0;
    uint32_t pw = 0, ph = 0;
    int rc = read_file(path, &file, &len);
    if (rc)
        return rc;
    if (len >= 2 && file[0] == 'P' && file[1] == '6')
        rc = decode_ppm(file, len, &pic, &pw, &ph);
    else if (len >= 3 && file[0] == 0xFF && file[1] == 0xD8 && file[2] == 0xFF)
        rc = decode_jpeg(file, len, &pic, &pw, &ph);
    else
        rc = -ENOTSUP; /* neither binary PPM nor JPEG */
    free(file);
    if (rc)
        return rc;
    struct image *im = calloc(1, sizeof *im);
    if (im)
        im->frame = malloc((size_t)width * height * 3);
    if (!im || !im->frame) {
        free(im);
        free(pic);
        return -ENOMEM;
    }
    im->w = width;
    im->h = height;
    fit_cover(pic, pw, ph, im->frame, width, height);
    free(pic);
    *self = im;
    return 0;
}

static void image_render(void *self, const struct emu_frame_info *fi, uint8_t *rgb)
{
    const struct image *im = self;
    (void)fi; /* a still picture: only the frame code changes */
    memcpy(rgb, im->frame, (size_t)im->w * im->h * 3);
}

static void image_stop(void *self)
{
    struct image *im = self;
    if (!im)
        return;
    free(im->frame);
    free(im);
}

const struct emu_source_ops emu_source_image = {
    .name = "image",
    .start = image_start,
    .render = image_render,
    .stop = image_stop,
};
