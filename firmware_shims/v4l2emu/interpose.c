/* libc entry points of libtars_v4l2emu.so (loaded with LD_PRELOAD).
 *
 * open()/openat() (and their 64-bit and _FORTIFY_SOURCE variants) of a
 * configured path return one end of a socket pair that stands for the device;
 * close(), ioctl() and mmap() on such an fd go to the emulator, on any other
 * fd straight to the next definition (libc), found with dlsym(RTLD_NEXT).
 * Nothing else is intercepted: poll/select/epoll see the socket, which holds
 * one byte per done buffer, and munmap works on the memfd mappings as is.
 *
 * Early process start: nothing runs at load time. The configuration is read
 * on the first open() of an absolute path, under pthread_once, and uses only
 * the real libc functions (reading the config file with the real open, not
 * fopen, so it cannot recurse into this hook). The fast path for fds that
 * are not ours is one relaxed atomic load from the fd table. */
#undef _FORTIFY_SOURCE /* we define open() etc. ourselves */

#include "emu.h"

#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#define EXPORT __attribute__((visibility("default")))

/* Emulated fds above this fail with EMFILE. 512 KiB of zero pages. */
#define EMU_MAX_FD 65536
#define EMU_CONFIG_FILE_MAX 65536

/* glibc's _FORTIFY_SOURCE entry points (declared only under fortify). */
int __open_2(const char *path, int flags);
int __open64_2(const char *path, int flags);
int __openat_2(int dirfd, const char *path, int flags);
int __openat64_2(int dirfd, const char *path, int flags);

/* The emulator's process-wide state. An LD_PRELOAD shim has no caller to
 * hand a handle to, so this is the one global object; everything per device
 * lives in g.dev[] and is reached through the fd table. */
static struct {
    pthread_once_t once;
    pthread_mutex_t mu; /* writers of fdtab, nopen */
    struct emu_config cfg;
    struct emu_device dev[EMU_MAX_DEVICES];
    int nopen;
    char scope[40];
    char file_text[EMU_CONFIG_FILE_MAX];
} g = {.once = PTHREAD_ONCE_INIT, .mu = PTHREAD_MUTEX_INITIALIZER};

/* fd -> open emulated device (or NULL). Read without the lock on the fast path. */
static struct emu_open *fdtab[EMU_MAX_FD];

/* An emulated open also remembers its sockets' identities, so an fd number that
 * the application reused behind our back (dup2() onto it, close_range())
 * is recognised as no longer ours. */
struct emu_open_id {
    struct emu_open o;
    dev_t st_dev;
    ino_t st_ino;
    dev_t wr_dev; /* the same for our end, pipe_wr */
    ino_t wr_ino;
};

/* ---- the real functions ---------------------------------------------------- */

static void *real_sym(const char *name, void **slot)
{
    void *p = __atomic_load_n(slot, __ATOMIC_ACQUIRE);
    if (!p) {
        p = dlsym(RTLD_NEXT, name); /* races are benign: same answer */
        __atomic_store_n(slot, p, __ATOMIC_RELEASE);
    }
    return p;
}

#define DECLARE_REAL(fn) static void *real_##fn##_slot
#define REAL(fn) ((__typeof__(&fn))real_sym(#fn, &real_##fn##_slot))
DECLARE_REAL(open);
DECLARE_REAL(open64);
DECLARE_REAL(openat);
DECLARE_REAL(openat64);
DECLARE_REAL(__open_2);
DECLARE_REAL(__open64_2);
DECLARE_REAL(__openat_2);
DECLARE_REAL(__openat64_2);
DECLARE_REAL(close);
DECLARE_REAL(ioctl);
DECLARE_REAL(mmap);
DECLARE_REAL(mmap64);

int emu_real_close(int fd)
{
    return REAL(close)(fd);
}

void *emu_real_mmap(void *addr, size_t len, int prot, int flags, int fd, off_t off)
{
    return REAL(mmap)(addr, len, prot, flags, fd, off);
}

/* ---- configuration --------------------------------------------------------- */

static void report_stderr(void *ctx, const char *line)
{
    char buf[600];
    int n = snprintf(buf, sizeof buf, "%s\n", line);
    if (n > (int)sizeof buf)
        n = (int)sizeof buf;
    (void)!write(2, buf, (size_t)n);
}

static const char *read_config_file(const char *name)
{
    char line[EMU_PATH_MAX + 100];
    int fd = REAL(open)(name, O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        snprintf(line, sizeof line, "tars-v4l2emu: TARS_V4L2EMU_CONFIG=%s: open: %s", name,
                 strerror(errno));
        report_stderr(NULL, line);
        return NULL;
    }
    size_t n = 0;
    for (;;) {
        ssize_t r = read(fd, g.file_text + n, sizeof g.file_text - 1 - n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            break;
        n += (size_t)r;
        if (n == sizeof g.file_text - 1) {
            snprintf(line, sizeof line,
                     "tars-v4l2emu: TARS_V4L2EMU_CONFIG=%s: larger than %d bytes, rest ignored",
                     name, EMU_CONFIG_FILE_MAX - 1);
            report_stderr(NULL, line);
            break;
        }
    }
    REAL(close)(fd);
    g.file_text[n] = '\0';
    return g.file_text;
}

static void fork_prepare(void)
{
    pthread_mutex_lock(&g.mu);
    for (int i = 0; i < g.cfg.ndev; i++)
        pthread_mutex_lock(&g.dev[i].mu);
}

static void fork_parent(void)
{
    for (int i = g.cfg.ndev - 1; i >= 0; i--)
        pthread_mutex_unlock(&g.dev[i].mu);
    pthread_mutex_unlock(&g.mu);
}

/* The child has copies of our fds but none of our threads: its emulated fds
 * are dead (ENODEV, close still works) and each device starts afresh. */
static void fork_child(void)
{
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    for (int i = 0; i < g.cfg.ndev; i++) {
        struct emu_device *d = &g.dev[i];
        emu_queue_forget(d);
        /* the parent's waiters are not here: start the condvars clean */
        pthread_cond_init(&d->cv, &ca);
        pthread_cond_init(&d->prod_cv, &ca);
        pthread_mutex_unlock(&d->mu);
    }
    pthread_condattr_destroy(&ca);
    for (int fd = 0; g.nopen && fd < EMU_MAX_FD; fd++)
        if (fdtab[fd])
            fdtab[fd]->stale = 1;
    pthread_mutex_unlock(&g.mu);
}

static void init(void)
{
    const char *env = getenv("TARS_V4L2EMU");
    const char *file = getenv("TARS_V4L2EMU_CONFIG");
    const char *text = (file && *file) ? read_config_file(file) : NULL;
    emu_config_load(&g.cfg, env, file, text, report_stderr, NULL);
    const char *scope = getenv("TARS_V4L2EMU_SCOPE");
    if (scope && *scope)
        snprintf(g.scope, sizeof g.scope, "%s", scope);
    else
        snprintf(g.scope, sizeof g.scope, "%016" PRIx64, g.cfg.scope_hash);
    for (int i = 0; i < g.cfg.ndev; i++)
        emu_device_init(&g.dev[i], &g.cfg.dev[i], g.scope);
    if (g.cfg.ndev)
        pthread_atfork(fork_prepare, fork_parent, fork_child);
}

/* ---- fd table ---------------------------------------------------------------- */

static int same_file(int fd, const struct emu_open_id *id)
{
    struct stat st;
    return fstat(fd, &st) == 0 && st.st_ino == id->st_ino && st.st_dev == id->st_dev;
}

static int same_writer(int fd, const struct emu_open_id *id)
{
    struct stat st;
    return fd >= 0 && fstat(fd, &st) == 0 && st.st_ino == id->wr_ino && st.st_dev == id->wr_dev;
}

static void unref(struct emu_open *o)
{
    if (__atomic_sub_fetch(&o->refs, 1, __ATOMIC_ACQ_REL) == 0)
        free(o);
}

/* Removes fd's entry and returns it (with the table's reference), or NULL. */
static struct emu_open *detach(int fd)
{
    struct emu_open *o = NULL;
    if (fd < 0 || fd >= EMU_MAX_FD || !__atomic_load_n(&fdtab[fd], __ATOMIC_RELAXED))
        return NULL;
    pthread_mutex_lock(&g.mu);
    o = fdtab[fd];
    if (o) {
        __atomic_store_n(&fdtab[fd], NULL, __ATOMIC_RELEASE);
        g.nopen--;
    }
    pthread_mutex_unlock(&g.mu);
    return o;
}

/* Ends an open: stops what it owns, closes our end of the socket pair. Returns close()'s result
 * for the application's fd, or 0 when close_app_fd is 0. */
static int release(struct emu_open *o, int close_app_fd)
{
    const struct emu_open_id *id = (const struct emu_open_id *)o;
    int rc = 0;
    emu_queue_release(o);
    /* -1 when an unplug closed it already; another file when the application
     * closed our fd behind our back (close_range) and the number was reused */
    if (same_writer(o->pipe_wr, id))
        REAL(close)(o->pipe_wr);
    if (close_app_fd)
        rc = REAL(close)(o->fd);
    unref(o);
    return rc;
}

/* fd's open with a reference for the caller, or NULL if fd is not ours. */
static struct emu_open *lookup(int fd)
{
    struct emu_open *o, *gone = NULL;
    if (fd < 0 || fd >= EMU_MAX_FD || !__atomic_load_n(&fdtab[fd], __ATOMIC_RELAXED))
        return NULL;
    pthread_mutex_lock(&g.mu);
    o = fdtab[fd];
    if (o && !same_file(fd, (const struct emu_open_id *)o)) {
        gone = o; /* the number now names something else */
        fdtab[fd] = NULL;
        g.nopen--;
        o = NULL;
    }
    if (o)
        __atomic_add_fetch(&o->refs, 1, __ATOMIC_ACQ_REL);
    pthread_mutex_unlock(&g.mu);
    if (gone)
        release(gone, 0);
    return o;
}

/* Unplugged (unplug_after): ENOENT, as the node is gone from /dev, until
 * the replug time; then the device is back, fresh. Mutex held. */
static int plugged_in(struct emu_device *d)
{
    if (!d->unplugged)
        return 1;
    if (emu_now_ns() < d->replug_ns)
        return 0;
    d->unplugged = 0;
    return 1;
}

static int open_device(struct emu_device *d, int flags)
{
    int p[2];
    if (!d->cfg->ok)
        return -ENODEV; /* malformed spec: reported once on stderr */
    struct emu_open_id *id = calloc(1, sizeof *id);
    if (!id)
        return -ENOMEM;
    /* p[0] is the application's fd, p[1] ours (see struct emu_open) */
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, p) < 0) {
        int e = errno;
        free(id);
        return -e;
    }
    /* the application's end gets the application's flags */
    fcntl(p[0], F_SETFL, flags & O_NONBLOCK);
    if (!(flags & O_CLOEXEC))
        fcntl(p[0], F_SETFD, 0);
    fcntl(p[1], F_SETFL, O_NONBLOCK);
    struct stat st, wst;
    if (p[0] >= EMU_MAX_FD || fstat(p[0], &st) != 0 || fstat(p[1], &wst) != 0 ||
        send(p[0], "", 1, MSG_DONTWAIT | MSG_NOSIGNAL) != 1) {
        REAL(close)(p[0]);
        REAL(close)(p[1]);
        free(id);
        return -EMFILE;
    }
    id->st_dev = st.st_dev;
    id->st_ino = st.st_ino;
    id->wr_dev = wst.st_dev;
    id->wr_ino = wst.st_ino;
    id->o.dev = d;
    id->o.fd = p[0];
    id->o.pipe_wr = p[1];
    id->o.refs = 1;
    pthread_mutex_lock(&d->mu);
    if (!plugged_in(d)) {
        pthread_mutex_unlock(&d->mu);
        REAL(close)(p[0]);
        REAL(close)(p[1]);
        free(id);
        return -ENOENT;
    }
    id->o.plug_gen = d->plug_gen;
    id->o.next = d->opens;
    d->opens = &id->o;
    pthread_mutex_unlock(&d->mu);
    pthread_mutex_lock(&g.mu);
    struct emu_open *old = fdtab[p[0]]; /* closed behind our back */
    __atomic_store_n(&fdtab[p[0]], &id->o, __ATOMIC_RELEASE);
    if (!old)
        g.nopen++;
    pthread_mutex_unlock(&g.mu);
    if (old)
        release(old, 0);
    return p[0];
}

/* 1 if path is emulated (result in *ret, errno set), 0 to pass it through. */
static int emu_path_open(const char *path, int flags, int *ret)
{
    if (!path || path[0] != '/')
        return 0;
    pthread_once(&g.once, init);
    if (g.cfg.ndev == 0)
        return 0;
    const struct emu_dev_cfg *c = emu_config_find(&g.cfg, path);
    if (!c)
        return 0;
    int r = open_device(&g.dev[c - g.cfg.dev], flags);
    if (r < 0) {
        errno = -r;
        r = -1;
    }
    *ret = r;
    return 1;
}

static mode_t mode_arg(int flags, va_list ap)
{
    if ((flags & O_CREAT) || (flags & O_TMPFILE) == O_TMPFILE)
        return (mode_t)va_arg(ap, unsigned int);
    return 0;
}

/* ---- the interposed functions --------------------------------------------- */

EXPORT const char *tars_v4l2emu_version(void)
{
    return "tars-v4l2emu 1";
}

EXPORT int open(const char *path, int flags, ...)
{
    va_list ap;
    va_start(ap, flags);
    mode_t mode = mode_arg(flags, ap);
    va_end(ap);
    int r;
    if (emu_path_open(path, flags, &r))
        return r;
    return REAL(open)(path, flags, mode);
}

EXPORT int open64(const char *path, int flags, ...)
{
    va_list ap;
    va_start(ap, flags);
    mode_t mode = mode_arg(flags, ap);
    va_end(ap);
    int r;
    if (emu_path_open(path, flags, &r))
        return r;
    return REAL(open64)(path, flags, mode);
}

EXPORT int openat(int dirfd, const char *path, int flags, ...)
{
    va_list ap;
    va_start(ap, flags);
    mode_t mode = mode_arg(flags, ap);
    va_end(ap);
    int r;
    if (emu_path_open(path, flags, &r))
        return r;
    return REAL(openat)(dirfd, path, flags, mode);
}

EXPORT int openat64(int dirfd, const char *path, int flags, ...)
{
    va_list ap;
    va_start(ap, flags);
    mode_t mode = mode_arg(flags, ap);
    va_end(ap);
    int r;
    if (emu_path_open(path, flags, &r))
        return r;
    return REAL(openat64)(dirfd, path, flags, mode);
}

EXPORT int __open_2(const char *path, int flags)
{
    int r;
    if (emu_path_open(path, flags, &r))
        return r;
    return REAL(__open_2)(path, flags);
}

EXPORT int __open64_2(const char *path, int flags)
{
    int r;
    if (emu_path_open(path, flags, &r))
        return r;
    return REAL(__open64_2)(path, flags);
}

EXPORT int __openat_2(int dirfd, const char *path, int flags)
{
    int r;
    if (emu_path_open(path, flags, &r))
        return r;
    return REAL(__openat_2)(dirfd, path, flags);
}

EXPORT int __openat64_2(int dirfd, const char *path, int flags)
{
    int r;
    if (emu_path_open(path, flags, &r))
        return r;
    return REAL(__openat64_2)(dirfd, path, flags);
}

EXPORT int close(int fd)
{
    struct emu_open *o = detach(fd);
    if (!o)
        return REAL(close)(fd);
    if (!same_file(fd, (const struct emu_open_id *)o)) {
        release(o, 0); /* stale entry: fd is something else now */
        return REAL(close)(fd);
    }
    return release(o, 1);
}

EXPORT int ioctl(int fd, unsigned long request, ...)
{
    va_list ap;
    va_start(ap, request);
    void *arg = va_arg(ap, void *);
    va_end(ap);
    struct emu_open *o = lookup(fd);
    if (!o)
        return REAL(ioctl)(fd, request, arg);
    int rc = emu_ioctl(o, request, arg);
    unref(o);
    if (rc < 0) {
        errno = -rc;
        return -1;
    }
    return rc;
}

EXPORT void *mmap(void *addr, size_t len, int prot, int flags, int fd, off_t off)
{
    struct emu_open *o = lookup(fd);
    if (!o)
        return REAL(mmap)(addr, len, prot, flags, fd, off);
    int err = 0;
    void *p = emu_queue_mmap(o, addr, len, prot, flags, off, &err);
    unref(o);
    if (p == MAP_FAILED)
        errno = err;
    return p;
}

EXPORT void *mmap64(void *addr, size_t len, int prot, int flags, int fd, off64_t off)
{
    struct emu_open *o = lookup(fd);
    if (!o)
        return REAL(mmap64)(addr, len, prot, flags, fd, off);
    int err = 0;
    void *p = emu_queue_mmap(o, addr, len, prot, flags, (off_t)off, &err);
    unref(o);
    if (p == MAP_FAILED)
        errno = err;
    return p;
}
