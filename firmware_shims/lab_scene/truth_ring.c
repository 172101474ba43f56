/* Shared-memory ring of ground-truth joint samples (truth_ring.h).
 *
 * Layout of the shared object (all fields naturally aligned, one writer):
 *   header: magic, version, slot count, slot size, sample counter
 *   slots:  per slot a seqlock word and one tars_truth_sample
 * Sample n lives in slot n % SLOTS. Its seqlock word is 2n+1 while the writer
 * fills it and 2n+2 once it is complete, so a reader can tell both "being
 * written" (odd) and "already overwritten by a later lap" (another n). */
#include "truth_ring.h"

#include <errno.h>
#include <fcntl.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#define RING_MAGIC 0x54525554u /* "TURT" */
#define RING_VERSION 1u
/* A reader retries a slot that is being rewritten at most this often before
 * treating it as lost; the writer holds a slot for well under a microsecond. */
#define READ_RETRIES 64

struct slot {
    _Atomic uint64_t seq;
    struct tars_truth_sample s;
};

struct shared {
    uint32_t magic, version, slots, slot_size;
    _Atomic uint64_t count; /* samples ever written; slot of sample n = n % slots */
    uint64_t reserved[3];
    struct slot slot[];
};

struct tars_truth_ring {
    struct shared *sh;
    size_t map_len;
    int writer;
    char name[256];
};

static size_t ring_bytes(uint32_t slots)
{
    return sizeof(struct shared) + (size_t)slots * sizeof(struct slot);
}

static int check_name(const char *name, char *err, size_t errlen)
{
    /* shm_open wants "/name" with no further slash; anything else is a
     * path under /dev/shm that glibc would reject with a vaguer EINVAL. */
    if (!name || name[0] != '/' || !name[1] || strchr(name + 1, '/') || strlen(name) >= 256) {
        snprintf(err, errlen, "truth ring \"%s\": expected a name like /tars-truth (one leading slash)",
                 name ? name : "(null)");
        return -EINVAL;
    }
    return 0;
}

struct tars_truth_ring *tars_truth_ring_create(const char *name, char *err, size_t errlen)
{
    if (check_name(name, err, errlen))
        return NULL;
    struct tars_truth_ring *r = calloc(1, sizeof *r);
    if (!r) {
        snprintf(err, errlen, "truth ring %s: %s", name, strerror(ENOMEM));
        return NULL;
    }
    snprintf(r->name, sizeof r->name, "%s", name);
    r->writer = 1;
    r->map_len = ring_bytes(TARS_TRUTH_RING_SLOTS);
    /* A ring left by a crashed writer is replaced, not reused: readers that
     * still map the old object see it go stale and reopen by name. */
    shm_unlink(name);
    int fd = shm_open(name, O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    const char *op = "shm_open";
    if (fd < 0)
        goto fail;
    op = "ftruncate";
    if (ftruncate(fd, (off_t)r->map_len) < 0)
        goto fail_fd;
    op = "mmap";
    r->sh = mmap(NULL, r->map_len, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (r->sh == MAP_FAILED)
        goto fail_fd;
    close(fd);
    r->sh->slots = TARS_TRUTH_RING_SLOTS;
    r->sh->slot_size = sizeof(struct slot);
    r->sh->version = RING_VERSION;
    atomic_store_explicit(&r->sh->count, 0, memory_order_relaxed);
    /* The magic last: a reader that opens a half-initialised object rejects it. */
    atomic_thread_fence(memory_order_release);
    r->sh->magic = RING_MAGIC;
    return r;

fail_fd: {
    int e = errno;
    close(fd);
    shm_unlink(name);
    errno = e;
}
fail:
    snprintf(err, errlen, "truth ring %s: %s: %s", name, op, strerror(errno));
    free(r);
    return NULL;
}

int tars_truth_ring_write(struct tars_truth_ring *r, const struct tars_truth_sample *s)
{
    if (!r || !r->writer || !s)
        return -EINVAL;
    struct shared *sh = r->sh;
    uint64_t n = atomic_load_explicit(&sh->count, memory_order_relaxed);
    if (n > 0 && s->t_us < sh->slot[(n - 1) % sh->slots].s.t_us)
        return -EINVAL;
    struct slot *sl = &sh->slot[n % sh->slots];
    atomic_store_explicit(&sl->seq, 2 * n + 1, memory_order_relaxed);
    atomic_thread_fence(memory_order_release); /* odd before the data */
    sl->s = *s;
    atomic_store_explicit(&sl->seq, 2 * n + 2, memory_order_release);
    atomic_store_explicit(&sh->count, n + 1, memory_order_release);
    return 0;
}

struct tars_truth_ring *tars_truth_ring_open(const char *name, char *err, size_t errlen)
{
    if (check_name(name, err, errlen))
        return NULL;
    int fd = shm_open(name, O_RDONLY | O_CLOEXEC, 0);
    if (fd < 0) {
        if (errno == ENOENT)
            snprintf(err, errlen,
                     "truth ring %s: no such ring (is the controller emulator writing it?)", name);
        else
            snprintf(err, errlen, "truth ring %s: shm_open: %s", name, strerror(errno));
        return NULL;
    }
    struct stat st;
    struct tars_truth_ring *r = NULL;
    if (fstat(fd, &st) < 0 || (size_t)st.st_size < sizeof(struct shared)) {
        snprintf(err, errlen, "truth ring %s: too small to be a ring (%lld bytes)", name,
                 (long long)st.st_size);
        goto out;
    }
    r = calloc(1, sizeof *r);
    if (!r) {
        snprintf(err, errlen, "truth ring %s: %s", name, strerror(ENOMEM));
        goto out;
    }
    snprintf(r->name, sizeof r->name, "%s", name);
    r->map_len = (size_t)st.st_size;
    r->sh = mmap(NULL, r->map_len, PROT_READ, MAP_SHARED, fd, 0);
    if (r->sh == MAP_FAILED) {
        snprintf(err, errlen, "truth ring %s: mmap: %s", name, strerror(errno));
        free(r);
        r = NULL;
        goto out;
    }
    const struct shared *sh = r->sh;
    atomic_thread_fence(memory_order_acquire);
    if (sh->magic != RING_MAGIC || sh->version != RING_VERSION ||
        sh->slot_size != sizeof(struct slot) || sh->slots == 0 ||
        ring_bytes(sh->slots) > r->map_len) {
        snprintf(err, errlen, "truth ring %s: not a version %u ring (magic %08x, version %u)", name,
                 RING_VERSION, sh->magic, sh->version);
        munmap(r->sh, r->map_len);
        free(r);
        r = NULL;
    }
out:
    close(fd);
    return r;
}

/* Copies sample n. 0, or -ESTALE when the slot no longer (or not yet)
 * holds it. */
static int read_sample(const struct shared *sh, uint64_t n, struct tars_truth_sample *out)
{
    const struct slot *sl = &sh->slot[n % sh->slots];
    for (int i = 0; i < READ_RETRIES; i++) {
        uint64_t s1 = atomic_load_explicit(&sl->seq, memory_order_acquire);
        if (s1 == 2 * n + 1)
            continue; /* the writer is in this slot right now */
        if (s1 != 2 * n + 2)
            return -ESTALE;
        memcpy(out, (const void *)&sl->s, sizeof *out);
        atomic_thread_fence(memory_order_acquire); /* the copy before the re-check */
        if (atomic_load_explicit(&sl->seq, memory_order_relaxed) == s1)
            return 0;
    }
    return -ESTALE;
}

int tars_truth_ring_latest(struct tars_truth_ring *r, struct tars_truth_sample *out)
{
    const struct shared *sh = r->sh;
    for (int i = 0; i < READ_RETRIES; i++) {
        uint64_t c = atomic_load_explicit(&((struct shared *)sh)->count, memory_order_acquire);
        if (c == 0)
            return -ENODATA;
        if (read_sample(sh, c - 1, out) == 0)
            return 0;
    }
    return -ENODATA;
}

static void lerp(const struct tars_truth_sample *a, const struct tars_truth_sample *b, int64_t t,
                 struct tars_truth_sample *out)
{
    double span = (double)(b->t_us - a->t_us);
    double w = span > 0 ? (double)(t - a->t_us) / span : 0.0;
    out->t_us = t;
    for (int j = 0; j < TARS_TRUTH_JOINTS; j++)
        out->q[j] = a->q[j] + w * (b->q[j] - a->q[j]);
    out->gripper = a->gripper + w * (b->gripper - a->gripper);
}

int tars_truth_ring_at(struct tars_truth_ring *r, int64_t t_us, struct tars_truth_sample *out)
{
    const struct shared *sh = r->sh;
    uint64_t c = atomic_load_explicit(&((struct shared *)sh)->count, memory_order_acquire);
    if (c == 0)
        return -ENODATA;
    struct tars_truth_sample hi_s, lo_s;
    if (read_sample(sh, c - 1, &hi_s))
        return tars_truth_ring_latest(r, out) == 0 ? -EAGAIN : -ENODATA;
    if (t_us >= hi_s.t_us) {
        *out = hi_s;
        return t_us == hi_s.t_us ? 0 : -EAGAIN;
    }
    /* Keep a quarter lap of margin from the writer: those slots may be
     * overwritten while we search. */
    uint64_t keep = sh->slots - sh->slots / 4;
    uint64_t lo = c > keep ? c - keep : 0, hi = c - 1;
    if (read_sample(sh, lo, &lo_s))
        return -ESTALE;
    if (t_us < lo_s.t_us) {
        *out = lo_s;
        return -ERANGE;
    }
    /* Invariant: t(lo) <= t_us < t(hi). */
    while (hi - lo > 1) {
        uint64_t mid = lo + (hi - lo) / 2;
        struct tars_truth_sample m;
        if (read_sample(sh, mid, &m))
            return -ESTALE;
        if (m.t_us <= t_us) {
            lo = mid;
            lo_s = m;
        } else {
            hi = mid;
            hi_s = m;
        }
    }
    lerp(&lo_s, &hi_s, t_us, out);
    return 0;
}

void tars_truth_ring_destroy(struct tars_truth_ring *r)
{
    if (!r)
        return;
    munmap(r->sh, r->map_len);
    if (r->writer)
        shm_unlink(r->name);
    free(r);
}
