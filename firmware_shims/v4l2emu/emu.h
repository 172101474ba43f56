/* Internal interfaces of libtars_v4l2emu (not installed, not for users).
 *
 *   interpose.c  libc entry points (open/close/ioctl/mmap), fd table, init
 *   ioctl.c      the ioctl choke point: caps, formats, rates, inputs
 *   queue.c      buffers and streaming: REQBUFS..STREAMOFF, mmap, ownership
 *   producer.c   one frame thread per device on an absolute monotonic grid
 *   pixfmt.c     RGB24 -> YUYV / RGB24 / GREY / MJPEG, sizes per format
 *   pattern.c    the built-in frame source (colour bars, counter, name)
 *   font5x7.c    digits and capitals for the pattern
 *   emu_config.c the spec parser
 *
 * Locking: one mutex per device (emu_device.mu) guards all of its state and
 * is held for the whole of every ioctl; a blocking DQBUF and STREAMOFF wait
 * on emu_device.cv with it released. The fd table has its own mutex, never
 * held together with a device mutex except in the fork handlers (table
 * first, then devices in index order). */
#ifndef TARS_V4L2EMU_EMU_H
#define TARS_V4L2EMU_EMU_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/time.h>
#include <sys/types.h>

#include "emu_config.h"

#define EMU_MIN_BUFFERS 2
#define EMU_MAX_BUFFERS 8

enum emu_buf_state {
    EMU_BUF_DEQUEUED, /* owned by the application */
    EMU_BUF_QUEUED,   /* waiting for a frame */
    EMU_BUF_ACTIVE,   /* being drawn by the producer (device mutex released) */
    EMU_BUF_DONE,     /* holds a frame, waiting for DQBUF */
};

struct emu_buffer {
    int memfd;       /* the buffer's memory; mmap() maps this */
    uint8_t *map;    /* the emulator's own mapping, for the producer */
    size_t maplen;   /* page-rounded size */
    uint32_t offset; /* QUERYBUF m.offset cookie */
    enum emu_buf_state state;
    uint64_t order; /* FIFO position in the queued or done list */
    uint32_t bytesused;
    uint32_t sequence;
    uint32_t flags; /* V4L2_BUF_FLAG_ERROR etc. from the last frame */
    struct timeval timestamp;
};

/* Negotiated format (device state, shared by all fds as in a real driver). */
struct emu_format {
    uint32_t pixelformat;
    uint32_t width, height;
    uint32_t bytesperline, sizeimage;
};

struct emu_open;

struct emu_device {
    const struct emu_dev_cfg *cfg;
    char lock_name[108]; /* abstract AF_UNIX name: buffer ownership across processes */

    pthread_mutex_t mu;
    pthread_cond_t cv;      /* a buffer is done, rendering ended, stream stopped */
    pthread_cond_t prod_cv; /* wakes the producer: stream started or stopped */

    struct emu_format fmt;
    struct emu_interval interval;

    struct emu_open *owner; /* the fd whose REQBUFS allocated the buffers */
    int owner_lock_fd;      /* bound socket holding lock_name, or -1 */
    struct emu_buffer bufs[EMU_MAX_BUFFERS];
    uint32_t nbufs;
    uint64_t order_next;
    uint32_t ndone; /* DONE buffers == bytes waiting in the owner's pipe */

    int streaming;
    uint64_t gen;         /* bumped by every STREAMON/STREAMOFF */
    int rendering;        /* the producer holds an ACTIVE buffer */
    int waiting_in_dqbuf; /* as vb2: one blocking DQBUF at a time */
    int thread_started;

    /* Faults (docs/v4l2emu.md, "Faults"). */
    struct emu_open *opens; /* every open of this device, for unplug */
    uint64_t plug_gen;      /* bumped by an unplug: opens of an older generation are dead */
    int unplugged;          /* gone: opens fail with ENOENT until replug_ns */
    int unplug_done;        /* unplug_after acts once per process */
    int64_t replug_ns;      /* CLOCK_MONOTONIC ns when opens work again; INT64_MAX never */
    uint64_t buffers_done;  /* buffers handed out since STREAMON, for error_every */
};

/* One open() of an emulated path. fd is one end of a connected AF_UNIX
 * stream socket pair whose other end (pipe_wr) writes one byte per done
 * buffer, so poll/select/epoll work on it natively. A socket pair rather than
 * a pipe because its end can also report what an unplugged V4L2 node
 * reports: closing pipe_wr while it holds unread data (the sentinel byte
 * sent from fd at open) gives fd POLLERR | POLLHUP. */
struct emu_open {
    struct emu_device *dev;
    struct emu_open *next; /* in dev->opens (device mutex) */
    uint64_t plug_gen;     /* dev->plug_gen at open(): older means unplugged */
    int fd;      /* handed to the application */
    int pipe_wr; /* producer side; -1 once an unplug closed it */
    int closed;  /* close() called (device mutex) */
    int stale;   /* inherited across fork(): every call fails with ENODEV */
    int refs;    /* table reference + calls in flight (atomic builtins) */
};

/* ---- interpose.c: the real libc functions, resolved with RTLD_NEXT ---- */
int emu_real_close(int fd);
void *emu_real_mmap(void *addr, size_t len, int prot, int flags, int fd, off_t off);

/* ---- ioctl.c ---- */
void emu_device_init(struct emu_device *d, const struct emu_dev_cfg *cfg, const char *scope);
/* The choke point: every ioctl on an emulated fd. Returns 0 or -errno. */
int emu_ioctl(struct emu_open *o, unsigned long request, void *arg);
/* Nearest supported format, as TRY_FMT (pure). */
void emu_adjust_format(const struct emu_dev_cfg *cfg, uint32_t pixelformat, uint32_t width,
                       uint32_t height, struct emu_format *out);

/* ---- queue.c (device mutex held by the caller unless noted) ---- */
int emu_reqbufs(struct emu_open *o, void *arg);
int emu_querybuf(struct emu_open *o, void *arg);
int emu_qbuf(struct emu_open *o, void *arg);
int emu_dqbuf(struct emu_open *o, void *arg);
int emu_streamon(struct emu_open *o, void *arg);
int emu_streamoff(struct emu_open *o, void *arg);
/* close(): stops and frees what o owns. Takes the device mutex itself. */
void emu_queue_release(struct emu_open *o);
/* mmap() of a QUERYBUF offset. Takes the device mutex itself. Returns the
 * mapping or MAP_FAILED with *err set. */
void *emu_queue_mmap(struct emu_open *o, void *addr, size_t len, int prot, int flags, off_t off,
                     int *err);
/* In a fork child: forget buffers, ownership and the producer (mutex held). */
void emu_queue_forget(struct emu_device *d);

/* The device is gone (unplug_after): stops the stream, frees the buffers
 * (mappings stay valid, orphaned), makes every open dead (ENODEV, POLLHUP)
 * and opens fail with ENOENT until the replug time. Mutex held. */
void emu_queue_unplug(struct emu_device *d);
/* 1 if o belongs to an unplugged generation of its device (mutex held). */
int emu_open_dead(const struct emu_open *o);

/* ---- producer.c ---- */
/* Starts the device's frame thread if it is not running (mutex held). */
int emu_producer_ensure(struct emu_device *d);

/* ---- pixfmt.c ---- */
void emu_pixfmt_sizes(uint32_t fourcc, uint32_t width, uint32_t height, uint32_t *bytesperline,
                      uint32_t *sizeimage);
struct emu_encoder;
struct emu_encoder *emu_encoder_create(void);
void emu_encoder_destroy(struct emu_encoder *e);
/* Converts a packed RGB24 frame into fourcc at dst. Returns bytes used, or 0
 * on failure (the caller flags the buffer V4L2_BUF_FLAG_ERROR). */
uint32_t emu_encode(struct emu_encoder *e, uint32_t fourcc, const uint8_t *rgb, uint32_t width,
                    uint32_t height, uint8_t *dst, size_t cap);

/* ---- font5x7.c ---- */
/* Draws text (digits, A-Z, a few signs; others as '?') into a packed RGB24
 * image at (x, y), each font pixel a scale x scale square. */
void emu_font_draw(uint8_t *rgb, uint32_t width, uint32_t height, int x, int y, int scale,
                   const char *text, uint8_t r, uint8_t g, uint8_t b);
int emu_font_text_width(const char *text, int scale); /* pixels */
#define EMU_FONT_H 7

/* Monotonic clock in nanoseconds. */
int64_t emu_now_ns(void);

#endif
