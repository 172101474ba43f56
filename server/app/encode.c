/* JPEG encoding with TurboJPEG. YUYV is compressed straight from its planes
 * (no colour conversion) at 4:2:0, each chroma sample the mean of two rows'
 * (4:2:2 kept every row's: a third more samples to transform and code;
 * 4:2:0 is JPEG's usual choice and what the RGB24 path already used);
 * RGB24 and GREY directly.
 * Each slot (eye) has its own TurboJPEG handle and buffers, so the two eyes
 * of a pair can be compressed at once: encoder_encode_pair gives the right
 * eye to a worker thread of the encoder's own while the caller does the
 * left (a 1080p eye is ~12 ms of TurboJPEG here; one after the other they
 * were most of a pair's capture -> publish time). */
#include "encode.h"

#include <errno.h>
#include <linux/videodev2.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <turbojpeg.h>

typedef struct slot {
    tjhandle tj;
    unsigned char *out; /* tjAlloc'd for the worst case of the image size */
    unsigned long out_cap, out_size;
    uint8_t *planes; /* Y, U, V planes for YUYV input */
    size_t planes_size;
} slot_t;

/* One image to encode on the worker (slot 1). */
typedef struct job {
    const uint8_t *src;
    size_t size;
    uint32_t width, height, stride, fourcc;
    encoded_image_t *out;
    int rc;
} job_t;

struct encoder {
    encoding_t enc;
    int quality;
    slot_t slot[2];
    /* The worker, started at the first pair that needs it. */
    pthread_t thread;
    int started, start_failed; /* publisher thread only */
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int pending, done, quit; /* under mu */
    job_t job;
};

static int encode_slot(encoder_t *e, int slot, const uint8_t *src, size_t size, uint32_t width,
                       uint32_t height, uint32_t stride, uint32_t fourcc, encoded_image_t *out);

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
    pthread_mutex_init(&e->mu, NULL);
    pthread_cond_init(&e->cv, NULL);
    for (int i = 0; enc == ENCODING_JPEG && i < 2; i++) {
        e->slot[i].tj = tjInitCompress();
        if (!e->slot[i].tj) {
            snprintf(err, errlen, "TurboJPEG: %s", tjGetErrorStr2(NULL));
            encoder_destroy(e);
            return NULL;
        }
    }
    return e;
}

void encoder_destroy(encoder_t *e)
{
    if (!e)
        return;
    if (e->started) {
        pthread_mutex_lock(&e->mu);
        e->quit = 1;
        pthread_cond_broadcast(&e->cv);
        pthread_mutex_unlock(&e->mu);
        pthread_join(e->thread, NULL);
    }
    for (int i = 0; i < 2; i++) {
        if (e->slot[i].tj)
            tjDestroy(e->slot[i].tj);
        tjFree(e->slot[i].out);
        free(e->slot[i].planes);
    }
    pthread_cond_destroy(&e->cv);
    pthread_mutex_destroy(&e->mu);
    free(e);
}

static void *worker(void *arg)
{
    encoder_t *e = arg;
    pthread_mutex_lock(&e->mu);
    for (;;) {
        while (!e->pending && !e->quit)
            pthread_cond_wait(&e->cv, &e->mu);
        if (e->quit)
            break;
        e->pending = 0;
        job_t j = e->job;
        pthread_mutex_unlock(&e->mu);
        j.rc = encode_slot(e, 1, j.src, j.size, j.width, j.height, j.stride, j.fourcc, j.out);
        pthread_mutex_lock(&e->mu);
        e->job.rc = j.rc;
        e->done = 1;
        pthread_cond_broadcast(&e->cv);
    }
    pthread_mutex_unlock(&e->mu);
    return NULL;
}

/* YUYV (Y0 U Y1 V) -> planar Y (w*h), U and V (w/2 * ceil(h/2) each):
 * 4:2:0, a chroma sample the rounded mean of rows 2k and 2k+1 (row 2k alone
 * for the last of an odd height, whose Y row is then written twice). The
 * three planes' starts go to planes[]. */
static int split_yuyv(slot_t *e, const uint8_t *src, uint32_t w, uint32_t h, uint32_t stride,
                      const unsigned char *planes[3])
{
    const size_t cw = w / 2, ch = (h + 1) / 2;
    size_t need = (size_t)w * h + 2 * cw * ch;
    if (need > e->planes_size) {
        uint8_t *p = realloc(e->planes, need);
        if (!p)
            return -ENOMEM;
        e->planes = p;
        e->planes_size = need;
    }
    uint8_t *y = e->planes, *u = y + (size_t)w * h, *v = u + cw * ch;
    planes[0] = y, planes[1] = u, planes[2] = v;
    for (uint32_t r = 0; r < h; r += 2) {
        const int pair = r + 1 < h;
        const uint8_t *s0 = src + (size_t)r * stride, *s1 = pair ? s0 + stride : s0;
        uint8_t *y0 = y + (size_t)r * w, *y1 = pair ? y0 + w : y0;
        for (uint32_t c = 0; c < cw; c++, s0 += 4, s1 += 4) {
            y0[2 * c] = s0[0];
            y0[2 * c + 1] = s0[2];
            y1[2 * c] = s1[0];
            y1[2 * c + 1] = s1[2];
            *u++ = (uint8_t)((s0[1] + s1[1] + 1) >> 1);
            *v++ = (uint8_t)((s0[3] + s1[3] + 1) >> 1);
        }
    }
    return 0;
}

int encoder_encode(encoder_t *e, int slot, const uint8_t *src, size_t size, uint32_t width,
                   uint32_t height, uint32_t stride, uint32_t fourcc, encoded_image_t *out)
{
    return encode_slot(e, slot, src, size, width, height, stride, fourcc, out);
}

static int encode_slot(encoder_t *e, int slot, const uint8_t *src, size_t size, uint32_t width,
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
    slot_t *sl = &e->slot[slot];
    int rc;
    /* Worst-case output buffers, allocated once per size: TurboJPEG never
     * reallocates them (TJFLAG_NOREALLOC), so nothing is allocated per frame. */
    unsigned long cap = tjBufSize((int)width, (int)height, TJSAMP_420);
    if (cap == (unsigned long)-1)
        return -EINVAL;
    if (sl->out_cap < cap) {
        tjFree(sl->out);
        sl->out = tjAlloc((int)cap);
        sl->out_cap = sl->out ? cap : 0;
        if (!sl->out)
            return -ENOMEM;
    }
    sl->out_size = sl->out_cap;
    const int flags = TJFLAG_FASTDCT | TJFLAG_NOREALLOC;
    if (fourcc == V4L2_PIX_FMT_YUYV) {
        if (width % 2 || (size_t)stride * height > size)
            return -EINVAL;
        const unsigned char *planes[3];
        if ((rc = split_yuyv(sl, src, width, height, stride, planes)) < 0)
            return rc;
        int strides[3] = {(int)width, (int)width / 2, (int)width / 2};
        rc = tjCompressFromYUVPlanes(sl->tj, planes, (int)width, strides, (int)height, TJSAMP_420,
                                     &sl->out, &sl->out_size, e->quality, flags);
    } else if (fourcc == V4L2_PIX_FMT_RGB24 || fourcc == V4L2_PIX_FMT_GREY) {
        int grey = fourcc == V4L2_PIX_FMT_GREY;
        if ((size_t)stride * height > size)
            return -EINVAL;
        rc = tjCompress2(sl->tj, src, (int)width, (int)stride, (int)height,
                         grey ? TJPF_GRAY : TJPF_RGB, &sl->out, &sl->out_size,
                         grey ? TJSAMP_GRAY : TJSAMP_420, e->quality, flags);
    } else {
        return -ENOTSUP;
    }
    if (rc != 0)
        return -EIO;
    out->data = sl->out;
    out->size = sl->out_size;
    out->jpeg = 1;
    return 0;
}

int encoder_encode_pair(encoder_t *e, const encoder_input_t in[2], encoded_image_t out[2])
{
    const int both = e->enc == ENCODING_JPEG &&
                     !(in[0].fourcc == V4L2_PIX_FMT_MJPEG || in[0].fourcc == V4L2_PIX_FMT_JPEG) &&
                     !(in[1].fourcc == V4L2_PIX_FMT_MJPEG || in[1].fourcc == V4L2_PIX_FMT_JPEG);
    if (both && !e->started && !e->start_failed) {
        /* A worker that cannot start: the two eyes one after the other,
         * from then on (not tried again every pair). */
        e->started = pthread_create(&e->thread, NULL, worker, e) == 0;
        e->start_failed = !e->started;
    }
    if (!both || !e->started) {
        int rc = encode_slot(e, 0, in[0].data, in[0].size, in[0].width, in[0].height, in[0].stride,
                             in[0].fourcc, &out[0]);
        if (rc < 0)
            return rc;
        return encode_slot(e, 1, in[1].data, in[1].size, in[1].width, in[1].height, in[1].stride,
                           in[1].fourcc, &out[1]);
    }
    pthread_mutex_lock(&e->mu);
    e->job = (job_t){in[1].data,   in[1].size,   in[1].width, in[1].height,
                     in[1].stride, in[1].fourcc, &out[1],     0};
    e->done = 0;
    e->pending = 1;
    pthread_cond_broadcast(&e->cv);
    pthread_mutex_unlock(&e->mu);
    const int rc0 = encode_slot(e, 0, in[0].data, in[0].size, in[0].width, in[0].height,
                                in[0].stride, in[0].fourcc, &out[0]);
    pthread_mutex_lock(&e->mu);
    while (!e->done)
        pthread_cond_wait(&e->cv, &e->mu);
    const int rc1 = e->job.rc;
    pthread_mutex_unlock(&e->mu);
    return rc0 < 0 ? rc0 : rc1;
}
