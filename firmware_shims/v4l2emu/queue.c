/* Buffers and streaming: REQBUFS, QUERYBUF, QBUF, DQBUF, STREAMON, STREAMOFF,
 * mmap() of the buffers, and who owns them. Semantics follow videobuf2
 * (drivers/media/common/videobuf2), which uvcvideo uses:
 *  - the fd whose REQBUFS allocated buffers owns the queue; other fds get
 *    EBUSY for REQBUFS/QBUF/DQBUF/STREAMON/STREAMOFF until it frees them
 *    (REQBUFS count=0) or closes. Across processes the same holds through an
 *    abstract AF_UNIX socket bound per device (released if the owner dies).
 *  - buffers are memfds; freeing them only closes ours, so the application's
 *    mappings stay valid ("orphaned", V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS).
 *  - STREAMOFF returns every buffer to the dequeued state; DQBUF when not
 *    streaming is EINVAL, with nothing done and O_NONBLOCK it is EAGAIN.
 * Every function here runs with the device mutex held (see emu.h). */
#include "emu.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stddef.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>
#include <linux/videodev2.h>

#define CAPTURE V4L2_BUF_TYPE_VIDEO_CAPTURE

static size_t page_round(size_t n)
{
    size_t pg = (size_t)sysconf(_SC_PAGESIZE);
    return (n + pg - 1) / pg * pg;
}

/* ---- ownership across processes ---------------------------------------- */

static int owner_lock_acquire(struct emu_device *d)
{
    if (d->owner_lock_fd >= 0)
        return 0;
    int s = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (s < 0)
        return 0; /* no sockets (seccomp?): fall back to in-process exclusivity */
    struct sockaddr_un a;
    memset(&a, 0, sizeof a);
    a.sun_family = AF_UNIX;
    size_t n = 1 + strnlen(d->lock_name + 1, sizeof a.sun_path - 1);
    memcpy(a.sun_path, d->lock_name, n);
    if (bind(s, (struct sockaddr *)&a, (socklen_t)(offsetof(struct sockaddr_un, sun_path) + n))) {
        int e = errno;
        emu_real_close(s);
        return e == EADDRINUSE ? -EBUSY : 0;
    }
    d->owner_lock_fd = s;
    return 0;
}

static void owner_lock_release(struct emu_device *d)
{
    if (d->owner_lock_fd >= 0)
        emu_real_close(d->owner_lock_fd);
    d->owner_lock_fd = -1;
}

/* ---- buffer memory --------------------------------------------------------- */

static void free_buffers(struct emu_device *d)
{
    for (uint32_t i = 0; i < d->nbufs; i++) {
        struct emu_buffer *b = &d->bufs[i];
        if (b->map)
            munmap(b->map, b->maplen);
        if (b->memfd >= 0)
            emu_real_close(b->memfd);
        memset(b, 0, sizeof *b);
        b->memfd = -1;
    }
    d->nbufs = 0;
    d->ndone = 0;
}

static int alloc_buffers(struct emu_device *d, uint32_t n)
{
    size_t len = page_round(d->fmt.sizeimage);
    for (uint32_t i = 0; i < n; i++) {
        struct emu_buffer *b = &d->bufs[i];
        memset(b, 0, sizeof *b);
        b->memfd = memfd_create("tars-v4l2emu-buffer", MFD_CLOEXEC);
        d->nbufs = i + 1;
        if (b->memfd < 0 || ftruncate(b->memfd, (off_t)len) != 0)
            goto fail;
        b->map = emu_real_mmap(NULL, len, PROT_READ | PROT_WRITE, MAP_SHARED, b->memfd, 0);
        if (b->map == MAP_FAILED) {
            b->map = NULL;
            goto fail;
        }
        b->maplen = len;
        b->offset = (uint32_t)(i * len); /* distinct, page aligned, as vb2's cookies */
        b->state = EMU_BUF_DEQUEUED;
    }
    return 0;
fail:
    free_buffers(d);
    return -ENOMEM;
}

static void fill_buffer(const struct emu_device *d, uint32_t i, struct v4l2_buffer *vb)
{
    const struct emu_buffer *b = &d->bufs[i];
    memset(vb, 0, sizeof *vb);
    vb->index = i;
    vb->type = CAPTURE;
    vb->memory = V4L2_MEMORY_MMAP;
    vb->bytesused = b->bytesused;
    vb->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF | b->flags;
    if (b->state == EMU_BUF_QUEUED || b->state == EMU_BUF_ACTIVE)
        vb->flags |= V4L2_BUF_FLAG_QUEUED;
    else if (b->state == EMU_BUF_DONE)
        vb->flags |= V4L2_BUF_FLAG_DONE;
    vb->field = V4L2_FIELD_NONE;
    vb->timestamp = b->timestamp;
    vb->sequence = b->sequence;
    vb->m.offset = b->offset;
    vb->length = d->fmt.sizeimage;
}

/* Reads one readiness byte from the owner's pipe. The byte is there (written
 * under this mutex when the buffer became done) unless the application read
 * the fd itself; poll first so that case cannot block us. */
static void take_ready_byte(struct emu_open *o)
{
    struct pollfd p = {.fd = o->fd, .events = POLLIN};
    char c;
    if (poll(&p, 1, 0) == 1 && (p.revents & POLLIN))
        (void)!read(o->fd, &c, 1);
}

/* Stops the producer's use of the queue and returns every buffer to the
 * dequeued state (STREAMOFF semantics). */
static void stop_streaming(struct emu_device *d)
{
    d->streaming = 0;
    d->gen++;
    pthread_cond_broadcast(&d->prod_cv);
    while (d->rendering) /* the producer holds an ACTIVE buffer */
        pthread_cond_wait(&d->cv, &d->mu);
    for (; d->ndone; d->ndone--)
        if (d->owner)
            take_ready_byte(d->owner);
    for (uint32_t i = 0; i < d->nbufs; i++)
        d->bufs[i].state = EMU_BUF_DEQUEUED;
    pthread_cond_broadcast(&d->cv); /* a blocked DQBUF now returns EINVAL */
}

/* ---- ioctls ---------------------------------------------------------------- */

int emu_reqbufs(struct emu_open *o, void *arg)
{
    struct v4l2_requestbuffers *r = arg;
    struct emu_device *d = o->dev;
    if (r->type != CAPTURE || r->memory != V4L2_MEMORY_MMAP)
        return -EINVAL; /* MMAP only: no USERPTR/DMABUF */
    if (d->owner && d->owner != o)
        return -EBUSY;
    if (d->streaming)
        return -EBUSY;
    free_buffers(d);
    r->capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP | V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS;
    r->flags = 0;
    memset(r->reserved, 0, sizeof r->reserved);
    if (r->count == 0) {
        d->owner = NULL;
        owner_lock_release(d);
        return 0;
    }
    int rc = owner_lock_acquire(d);
    if (rc) {
        d->owner = NULL;
        return rc;
    }
    uint32_t n = r->count;
    n = n < EMU_MIN_BUFFERS ? EMU_MIN_BUFFERS : n > EMU_MAX_BUFFERS ? EMU_MAX_BUFFERS : n;
    rc = alloc_buffers(d, n);
    if (rc) {
        d->owner = NULL;
        owner_lock_release(d);
        return rc;
    }
    d->owner = o;
    r->count = n;
    return 0;
}

int emu_querybuf(struct emu_open *o, void *arg)
{
    struct v4l2_buffer *vb = arg;
    struct emu_device *d = o->dev;
    if (vb->type != CAPTURE || vb->index >= d->nbufs)
        return -EINVAL;
    fill_buffer(d, vb->index, vb);
    return 0;
}

int emu_qbuf(struct emu_open *o, void *arg)
{
    struct v4l2_buffer *vb = arg;
    struct emu_device *d = o->dev;
    if (d->owner && d->owner != o)
        return -EBUSY;
    if (vb->type != CAPTURE || vb->memory != V4L2_MEMORY_MMAP || vb->index >= d->nbufs)
        return -EINVAL;
    struct emu_buffer *b = &d->bufs[vb->index];
    if (b->state != EMU_BUF_DEQUEUED)
        return -EINVAL; /* vb2: "buffer is not in dequeued state" */
    b->state = EMU_BUF_QUEUED;
    b->order = d->order_next++;
    b->flags = 0;
    fill_buffer(d, vb->index, vb);
    return 0;
}

static int nonblocking(const struct emu_open *o)
{
    /* the application may have changed it with fcntl() since open() */
    int fl = fcntl(o->fd, F_GETFL);
    return fl >= 0 && (fl & O_NONBLOCK);
}

/* slow_dqbuf_us: the call takes that much longer, as a driver syncing caches
 * of a large buffer does. The mutex is released meanwhile so the producer
 * keeps its schedule; the buffer is already the application's. */
static void slow_dqbuf(struct emu_device *d, int64_t us)
{
    struct timespec dl;
    clock_gettime(CLOCK_MONOTONIC, &dl);
    dl.tv_sec += (time_t)(us / 1000000);
    dl.tv_nsec += (long)(us % 1000000) * 1000;
    if (dl.tv_nsec >= 1000000000L) {
        dl.tv_sec++;
        dl.tv_nsec -= 1000000000L;
    }
    pthread_mutex_unlock(&d->mu);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &dl, NULL) == EINTR)
        ;
    pthread_mutex_lock(&d->mu);
}

int emu_dqbuf(struct emu_open *o, void *arg)
{
    struct v4l2_buffer *vb = arg;
    struct emu_device *d = o->dev;
    if (vb->type != CAPTURE || vb->memory != V4L2_MEMORY_MMAP)
        return -EINVAL;
    for (;;) {
        if (o->stale || emu_open_dead(o))
            return -ENODEV; /* uvcvideo after a disconnect */
        if (o->closed)
            return -EBADF;
        if (d->owner && d->owner != o)
            return -EBUSY;
        if (!d->streaming)
            return -EINVAL; /* vb2: "streaming off, will not wait for buffers" */
        struct emu_buffer *pick = NULL;
        for (uint32_t i = 0; i < d->nbufs; i++) {
            struct emu_buffer *b = &d->bufs[i];
            if (b->state == EMU_BUF_DONE && (!pick || b->order < pick->order))
                pick = b;
        }
        if (pick) {
            pick->state = EMU_BUF_DEQUEUED;
            d->ndone--;
            take_ready_byte(o);
            fill_buffer(d, (uint32_t)(pick - d->bufs), vb);
            if (d->cfg->slow_dqbuf_us > 0)
                slow_dqbuf(d, d->cfg->slow_dqbuf_us);
            return 0;
        }
        if (nonblocking(o))
            return -EAGAIN;
        if (d->waiting_in_dqbuf)
            return -EBUSY; /* vb2 allows one blocked DQBUF per queue */
        d->waiting_in_dqbuf = 1;
        pthread_cond_wait(&d->cv, &d->mu);
        d->waiting_in_dqbuf = 0;
    }
}

int emu_streamon(struct emu_open *o, void *arg)
{
    struct emu_device *d = o->dev;
    if (*(const int *)arg != CAPTURE)
        return -EINVAL;
    if (d->owner && d->owner != o)
        return -EBUSY;
    if (!d->nbufs)
        return -EINVAL; /* vb2: "no buffers have been allocated" */
    if (d->streaming)
        return 0;
    int rc = emu_producer_ensure(d);
    if (rc)
        return rc;
    d->streaming = 1;
    d->gen++;
    d->buffers_done = 0;
    pthread_cond_broadcast(&d->prod_cv);
    return 0;
}

int emu_streamoff(struct emu_open *o, void *arg)
{
    struct emu_device *d = o->dev;
    if (*(const int *)arg != CAPTURE)
        return -EINVAL;
    if (d->owner && d->owner != o)
        return -EBUSY;
    stop_streaming(d);
    return 0;
}

/* ---- close, mmap, fork ---------------------------------------------------- */

void emu_queue_release(struct emu_open *o)
{
    struct emu_device *d = o->dev;
    pthread_mutex_lock(&d->mu);
    o->closed = 1;
    for (struct emu_open **pp = &d->opens; *pp; pp = &(*pp)->next) {
        if (*pp == o) {
            *pp = o->next;
            break;
        }
    }
    if (d->owner == o && !o->stale) {
        stop_streaming(d);
        free_buffers(d);
        d->owner = NULL;
        owner_lock_release(d);
    }
    pthread_cond_broadcast(&d->cv);
    pthread_mutex_unlock(&d->mu);
}

void *emu_queue_mmap(struct emu_open *o, void *addr, size_t len, int prot, int flags, off_t off,
                     int *err)
{
    struct emu_device *d = o->dev;
    void *p = MAP_FAILED;
    pthread_mutex_lock(&d->mu);
    if (o->stale || emu_open_dead(o)) {
        *err = ENODEV;
        goto out;
    }
    /* vb2: "Invalid vma flags, VM_SHARED needed" */
    if ((flags & MAP_TYPE) != MAP_SHARED && (flags & MAP_TYPE) != MAP_SHARED_VALIDATE) {
        *err = EINVAL;
        goto out;
    }
    for (uint32_t i = 0; i < d->nbufs; i++) {
        struct emu_buffer *b = &d->bufs[i];
        if (off < 0 || (uint64_t)off != b->offset)
            continue;
        if (len == 0 || len > b->maplen) {
            *err = EINVAL;
            goto out;
        }
        p = emu_real_mmap(addr, len, prot, flags, b->memfd, 0);
        if (p == MAP_FAILED)
            *err = errno;
        goto out;
    }
    *err = EINVAL; /* no buffer has that offset */
out:
    pthread_mutex_unlock(&d->mu);
    return p;
}

/* ---- unplug ------------------------------------------------------------- */

int emu_open_dead(const struct emu_open *o)
{
    return o->plug_gen != o->dev->plug_gen;
}

void emu_queue_unplug(struct emu_device *d)
{
    struct timespec now;
    stop_streaming(d);
    /* The application's mappings are of the memfds and stay valid
     * (orphaned), as vb2's do after a disconnect until munmap. */
    free_buffers(d);
    d->owner = NULL;
    owner_lock_release(d); /* a replugged device is free for anyone */
    d->unplugged = 1;
    d->unplug_done = 1;
    d->plug_gen++;
    clock_gettime(CLOCK_MONOTONIC, &now);
    d->replug_ns = d->cfg->replug_after_ms < 0
                       ? INT64_MAX
                       : (int64_t)now.tv_sec * 1000000000 + now.tv_nsec +
                             d->cfg->replug_after_ms * 1000000;
    /* Closing our end while it holds the unread sentinel byte makes the
     * application's end report POLLERR | POLLHUP, as v4l2_poll does for an
     * unregistered node. */
    for (struct emu_open *o = d->opens; o; o = o->next) {
        if (o->pipe_wr >= 0)
            emu_real_close(o->pipe_wr);
        o->pipe_wr = -1;
    }
    pthread_cond_broadcast(&d->cv); /* a blocked DQBUF returns ENODEV */
}

void emu_queue_forget(struct emu_device *d)
{
    /* The producer thread did not survive fork(); the buffers' memfds and the
     * ownership socket are copies that would keep the parent's camera
     * "busy" for others. Drop them all. */
    free_buffers(d);
    owner_lock_release(d);
    d->owner = NULL;
    d->streaming = 0;
    d->rendering = 0;
    d->waiting_in_dqbuf = 0;
    d->thread_started = 0;
}
