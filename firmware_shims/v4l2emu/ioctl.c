/* The ioctl choke point of an emulated device, and the parts of the V4L2 API
 * that are about what the device is rather than its buffers: capabilities,
 * formats, sizes, frame rates and the (single) input. Behaviour follows the
 * V4L2 spec and, where it leaves a choice, uvcvideo/vb2 (the driver the
 * server meets on real cameras). */
#include "emu.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <linux/version.h>
#include <linux/videodev2.h>

#define CAPTURE V4L2_BUF_TYPE_VIDEO_CAPTURE

void emu_device_init(struct emu_device *d, const struct emu_dev_cfg *cfg, const char *scope)
{
    pthread_condattr_t ca;
    memset(d, 0, sizeof *d);
    d->cfg = cfg;
    d->owner_lock_fd = -1;
    pthread_mutex_init(&d->mu, NULL);
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&d->cv, &ca);
    pthread_cond_init(&d->prod_cv, &ca);
    pthread_condattr_destroy(&ca);
    /* Abstract socket name: leading NUL, released by the kernel when the
     * holder exits. Long paths are cut; the scope keeps unrelated
     * configurations apart (docs/v4l2emu.md, "Ownership"). */
    char *n = d->lock_name + 1;
    size_t cap = sizeof d->lock_name - 1, ls = strlen(scope), lp = strlen(cfg->path);
    d->lock_name[0] = '\0';
    if (13 + ls + 1 + lp < cap) {
        memcpy(n, "tars-v4l2emu/", 13);
        memcpy(n + 13, scope, ls);
        n[13 + ls] = '/';
        memcpy(n + 14 + ls, cfg->path, lp + 1);
    } else { /* too long for sun_path: name the path by its hash */
        uint64_t h = 14695981039346656037ULL;
        for (const char *c = cfg->path; *c; c++)
            h = (h ^ (unsigned char)*c) * 1099511628211ULL;
        snprintf(n, cap, "tars-v4l2emu/%.40s/#%016llx", scope, (unsigned long long)h);
    }
    if (cfg->ok) {
        emu_adjust_format(cfg, cfg->formats[0], cfg->width, cfg->height, &d->fmt);
        d->interval = cfg->interval;
    }
}

static int has_format(const struct emu_dev_cfg *cfg, uint32_t fourcc)
{
    for (int i = 0; i < cfg->nformats; i++)
        if (cfg->formats[i] == fourcc)
            return 1;
    return 0;
}

static int has_size(const struct emu_dev_cfg *cfg, uint32_t w, uint32_t h)
{
    for (int i = 0; i < cfg->nsizes; i++)
        if (cfg->sizes[i].width == w && cfg->sizes[i].height == h)
            return 1;
    return 0;
}

void emu_adjust_format(const struct emu_dev_cfg *cfg, uint32_t pixelformat, uint32_t width,
                       uint32_t height, struct emu_format *out)
{
    /* An unsupported fourcc is not an error in V4L2: the driver picks one. */
    out->pixelformat = has_format(cfg, pixelformat) ? pixelformat : cfg->formats[0];
    /* Nearest frame size by uvcvideo's metric: the area of the symmetric
     * difference of the two rectangles (uvc_v4l2_try_format). */
    uint64_t best = UINT64_MAX;
    for (int i = 0; i < cfg->nsizes; i++) {
        uint64_t w = cfg->sizes[i].width, h = cfg->sizes[i].height;
        uint64_t mw = w < width ? w : width, mh = h < height ? h : height;
        uint64_t d = (uint64_t)width * height + w * h - 2 * mw * mh;
        if (d < best) {
            best = d;
            out->width = (uint32_t)w;
            out->height = (uint32_t)h;
        }
    }
    emu_pixfmt_sizes(out->pixelformat, out->width, out->height, &out->bytesperline,
                     &out->sizeimage);
}

static void fill_pix(const struct emu_format *f, struct v4l2_pix_format *pix)
{
    memset(pix, 0, sizeof *pix);
    pix->width = f->width;
    pix->height = f->height;
    pix->pixelformat = f->pixelformat;
    pix->field = V4L2_FIELD_NONE;
    pix->bytesperline = f->bytesperline;
    pix->sizeimage = f->sizeimage;
    pix->colorspace = V4L2_COLORSPACE_SRGB;
    pix->priv = V4L2_PIX_FMT_PRIV_MAGIC; /* the ext fields below are valid */
    pix->ycbcr_enc = V4L2_YCBCR_ENC_601;
    pix->quantization = f->pixelformat == V4L2_PIX_FMT_YUYV ? V4L2_QUANTIZATION_LIM_RANGE
                                                            : V4L2_QUANTIZATION_FULL_RANGE;
    pix->xfer_func = V4L2_XFER_FUNC_SRGB;
}

static int querycap(struct emu_device *d, struct v4l2_capability *cap)
{
    memset(cap, 0, sizeof *cap);
    snprintf((char *)cap->driver, sizeof cap->driver, "tars-v4l2emu");
    snprintf((char *)cap->card, sizeof cap->card, "%s", d->cfg->name);
    snprintf((char *)cap->bus_info, sizeof cap->bus_info, "platform:tars-emu-%d", d->cfg->index);
    cap->version = LINUX_VERSION_CODE;
    switch (d->cfg->kind) {
    case EMU_KIND_OUTPUT:
        cap->device_caps = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING;
        break;
    case EMU_KIND_M2M:
        cap->device_caps = V4L2_CAP_VIDEO_M2M | V4L2_CAP_STREAMING;
        break;
    case EMU_KIND_META: /* UVC's second node: metadata, no video */
        cap->device_caps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
        break;
    default:
        cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        break;
    }
    /* capabilities is the whole physical device: a UVC camera's metadata
     * node belongs to a device that also captures video. */
    cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS |
                        (d->cfg->kind == EMU_KIND_META ? V4L2_CAP_VIDEO_CAPTURE : 0);
    return 0;
}

static const char *format_description(uint32_t fourcc)
{
    switch (fourcc) { /* the kernel's names (v4l_fill_fmtdesc) */
    case V4L2_PIX_FMT_YUYV:
        return "YUYV 4:2:2";
    case V4L2_PIX_FMT_RGB24:
        return "24-bit RGB 8-8-8";
    case V4L2_PIX_FMT_GREY:
        return "8-bit Greyscale";
    case V4L2_PIX_FMT_MJPEG:
        return "Motion-JPEG";
    default:
        return "?";
    }
}

static int enum_fmt(struct emu_device *d, struct v4l2_fmtdesc *f)
{
    uint32_t index = f->index;
    if (f->type != CAPTURE || index >= (uint32_t)d->cfg->nformats)
        return -EINVAL;
    uint32_t fourcc = d->cfg->formats[index];
    memset(f, 0, sizeof *f);
    f->index = index;
    f->type = CAPTURE;
    f->pixelformat = fourcc;
    f->flags = fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
    snprintf((char *)f->description, sizeof f->description, "%s", format_description(fourcc));
    return 0;
}

static int enum_framesizes(struct emu_device *d, struct v4l2_frmsizeenum *s)
{
    if (!has_format(d->cfg, s->pixel_format) || s->index >= (uint32_t)d->cfg->nsizes)
        return -EINVAL;
    uint32_t index = s->index, fourcc = s->pixel_format;
    memset(s, 0, sizeof *s);
    s->index = index;
    s->pixel_format = fourcc;
    s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
    s->discrete.width = d->cfg->sizes[index].width;
    s->discrete.height = d->cfg->sizes[index].height;
    return 0;
}

static int enum_frameintervals(struct emu_device *d, struct v4l2_frmivalenum *iv)
{
    if (!has_format(d->cfg, iv->pixel_format) || !has_size(d->cfg, iv->width, iv->height) ||
        iv->index >= (uint32_t)d->cfg->nrates)
        return -EINVAL;
    struct v4l2_frmivalenum r = {0};
    r.index = iv->index;
    r.pixel_format = iv->pixel_format;
    r.width = iv->width;
    r.height = iv->height;
    r.type = V4L2_FRMIVAL_TYPE_DISCRETE;
    r.discrete.numerator = d->cfg->rates[iv->index].num;
    r.discrete.denominator = d->cfg->rates[iv->index].den;
    *iv = r;
    return 0;
}

static int g_fmt(struct emu_device *d, struct v4l2_format *f)
{
    if (f->type != CAPTURE)
        return -EINVAL;
    fill_pix(&d->fmt, &f->fmt.pix);
    return 0;
}

static int try_fmt(struct emu_device *d, struct v4l2_format *f, int set)
{
    if (f->type != CAPTURE)
        return -EINVAL;
    struct emu_format nf;
    emu_adjust_format(d->cfg, f->fmt.pix.pixelformat, f->fmt.pix.width, f->fmt.pix.height, &nf);
    if (set) {
        /* uvcvideo: no format change once buffers exist (any fd) */
        if (d->nbufs || d->streaming)
            return -EBUSY;
        d->fmt = nf;
    }
    fill_pix(&nf, &f->fmt.pix);
    return 0;
}

static void fill_parm(struct emu_device *d, struct v4l2_streamparm *p)
{
    memset(&p->parm, 0, sizeof p->parm);
    p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
    p->parm.capture.timeperframe.numerator = d->interval.num;
    p->parm.capture.timeperframe.denominator = d->interval.den;
}

static int s_parm(struct emu_device *d, struct v4l2_streamparm *p)
{
    if (p->type != CAPTURE)
        return -EINVAL;
    if (d->streaming)
        return -EBUSY; /* uvcvideo: the rate is part of the streaming commit */
    struct v4l2_fract want = p->parm.capture.timeperframe;
    if (want.numerator == 0 || want.denominator == 0) {
        d->interval = d->cfg->interval; /* spec: zero resets to the nominal rate */
    } else {
        double w = (double)want.numerator / want.denominator, best = 1e300;
        for (int i = 0; i < d->cfg->nrates; i++) {
            double v = (double)d->cfg->rates[i].num / d->cfg->rates[i].den;
            double diff = v > w ? v - w : w - v;
            if (diff < best) {
                best = diff;
                d->interval = d->cfg->rates[i];
            }
        }
    }
    fill_parm(d, p);
    return 0;
}

static int enuminput(struct v4l2_input *in)
{
    if (in->index != 0)
        return -EINVAL;
    memset(in, 0, sizeof *in);
    snprintf((char *)in->name, sizeof in->name, "Camera 1"); /* as uvcvideo */
    in->type = V4L2_INPUT_TYPE_CAMERA;
    return 0;
}

static int known_request(unsigned long r)
{
    switch (r) {
    case VIDIOC_QUERYCAP:
    case VIDIOC_ENUM_FMT:
    case VIDIOC_ENUM_FRAMESIZES:
    case VIDIOC_ENUM_FRAMEINTERVALS:
    case VIDIOC_G_FMT:
    case VIDIOC_TRY_FMT:
    case VIDIOC_S_FMT:
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM:
    case VIDIOC_ENUMINPUT:
    case VIDIOC_G_INPUT:
    case VIDIOC_S_INPUT:
    case VIDIOC_REQBUFS:
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF:
    case VIDIOC_DQBUF:
    case VIDIOC_STREAMON:
    case VIDIOC_STREAMOFF:
        return 1;
    default:
        return 0;
    }
}

int emu_ioctl(struct emu_open *o, unsigned long request, void *arg)
{
    struct emu_device *d = o->dev;
    int rc;
    if (!arg) /* every ioctl we implement takes a pointer */
        return known_request(request) ? -EFAULT : -ENOTTY;
    pthread_mutex_lock(&d->mu);
    if (o->stale || emu_open_dead(o))
        rc = -ENODEV; /* a fork child's copy, or the device was unplugged */
    else if (o->closed)
        rc = -EBADF;
    else if (d->cfg->kind != EMU_KIND_CAPTURE && request != VIDIOC_QUERYCAP)
        /* Not a camera: the capture buffer type every other call names is
         * not supported (the calls the server makes all name it). */
        rc = known_request(request) ? -EINVAL : -ENOTTY;
    else
        switch (request) {
        case VIDIOC_QUERYCAP:
            rc = querycap(d, arg);
            break;
        case VIDIOC_ENUM_FMT:
            rc = enum_fmt(d, arg);
            break;
        case VIDIOC_ENUM_FRAMESIZES:
            rc = enum_framesizes(d, arg);
            break;
        case VIDIOC_ENUM_FRAMEINTERVALS:
            rc = enum_frameintervals(d, arg);
            break;
        case VIDIOC_G_FMT:
            rc = g_fmt(d, arg);
            break;
        case VIDIOC_TRY_FMT:
            rc = try_fmt(d, arg, 0);
            break;
        case VIDIOC_S_FMT:
            rc = try_fmt(d, arg, 1);
            break;
        case VIDIOC_G_PARM:
            rc = ((struct v4l2_streamparm *)arg)->type == CAPTURE ? 0 : -EINVAL;
            if (rc == 0)
                fill_parm(d, arg);
            break;
        case VIDIOC_S_PARM:
            rc = s_parm(d, arg);
            break;
        case VIDIOC_ENUMINPUT:
            rc = enuminput(arg);
            break;
        case VIDIOC_G_INPUT:
            *(int *)arg = 0;
            rc = 0;
            break;
        case VIDIOC_S_INPUT:
            rc = *(int *)arg == 0 ? 0 : -EINVAL;
            break;
        case VIDIOC_REQBUFS:
            rc = emu_reqbufs(o, arg);
            break;
        case VIDIOC_QUERYBUF:
            rc = emu_querybuf(o, arg);
            break;
        case VIDIOC_QBUF:
            rc = emu_qbuf(o, arg);
            break;
        case VIDIOC_DQBUF:
            rc = emu_dqbuf(o, arg);
            break;
        case VIDIOC_STREAMON:
            rc = emu_streamon(o, arg);
            break;
        case VIDIOC_STREAMOFF:
            rc = emu_streamoff(o, arg);
            break;
        default:
            rc = -ENOTTY;
            break;
        }
    pthread_mutex_unlock(&d->mu);
    return rc;
}
