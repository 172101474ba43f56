/* master_t: spec parsing, the reader thread, reconnect with backoff, and
 * the sample queue behind master_fd() / master_read().
 *
 * Why a thread and not libusb's pollfd API in the caller's loop: the
 * fault deadline (one cycle) must hold however long the caller's loop is
 * busy (publishing, other devices), and a blocking libusb transfer with a
 * timeout is the simplest correct way to get "no packet within T" from
 * libusb; the serial variant then shares the same loop. The thread hands
 * samples over through a bounded queue and an eventfd, so the caller still
 * polls one fd. */
#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include "master_internal.h"
#include "tars_time.h"

#define QUEUE_LEN 512
#define BACKOFF_MIN_MS 20
#define BACKOFF_MAX_MS 1000

struct master {
    char spec[192];
    master_transport_t *t;
    pthread_t thread;
    bool started;
    atomic_bool stop;
    int efd;     /* readable while the queue is not empty */
    int wake_fd; /* eventfd: wakes the thread's backoff sleep on destroy */

    pthread_mutex_t mu; /* guards everything below */
    master_sample_t q[QUEUE_LEN];
    unsigned head, count;
    master_sample_t latest;
    bool have_latest;
    master_stats_t st;

    master_sm_t sm; /* thread only */
};

const char *master_fault_name(master_fault_t f)
{
    static const char *const names[MASTER_FAULT_COUNT_] = {"none",    "timeout",  "unplug", "io",
                                                           "crc",     "protocol", "range",  "jump",
                                                           "seq_gap", "encoder"};
    return (unsigned)f < MASTER_FAULT_COUNT_ ? names[f] : "?";
}

static void push(master_t *m, const master_sample_t *s)
{
    pthread_mutex_lock(&m->mu);
    if (m->count == QUEUE_LEN) { /* the reader lags: drop the oldest */
        m->head = (m->head + 1) % QUEUE_LEN;
        m->count--;
        m->st.dropped++;
    }
    m->q[(m->head + m->count) % QUEUE_LEN] = *s;
    m->count++;
    m->latest = *s;
    m->have_latest = true;
    m->st.samples++;
    if (s->fault != MASTER_FAULT_NONE)
        m->st.faults[s->fault]++;
    pthread_mutex_unlock(&m->mu);
    uint64_t one = 1;
    ssize_t w = write(m->efd, &one, sizeof(one)); /* only fails when the counter is saturated */
    (void)w;
}

/* Sleeps up to ms, returning early (true) when destroy asks to stop. */
static bool sleep_or_stop(master_t *m, int ms)
{
    struct pollfd p = {.fd = m->wake_fd, .events = POLLIN};
    while (poll(&p, 1, ms) < 0 && errno == EINTR)
        ;
    return atomic_load(&m->stop);
}

static master_fault_t fault_of(int rc)
{
    switch (rc) {
    case -ETIMEDOUT:
        return MASTER_FAULT_TIMEOUT;
    case -ENODEV:
        return MASTER_FAULT_UNPLUG;
    case -EBADMSG:
        return MASTER_FAULT_CRC;
    case -EPROTO:
    case -EMSGSIZE:
        return MASTER_FAULT_PROTOCOL;
    default:
        return MASTER_FAULT_IO;
    }
}

/* Errors after which the connection is dead and must be reopened. A
 * timeout or a bad packet is not one of them: the board may recover. */
static bool connection_lost(int rc)
{
    return rc == -ENODEV || rc == -EIO || rc == -EPIPE || rc == -EACCES || rc == -ENOENT;
}

static void *reader(void *arg)
{
    master_t *m = arg;
    const int timeout_ms = m->sm.cal.timeout_ms;
    int backoff = BACKOFF_MIN_MS;
    bool open_ = false, ever_opened = false;
    master_sample_t s;
    char err[256];

    while (!atomic_load(&m->stop)) {
        if (!open_) {
            int rc = m->t->open(m->t, err, sizeof(err));
            if (rc) {
                /* Keep the consumer's stream of held samples going at the
                 * cycle rate while the device is away, and retry the open
                 * with exponential backoff. */
                master_sm_on_fault(&m->sm, fault_of(rc == -ENOENT ? -ENODEV : rc), tars_mono_us(),
                                   &s);
                push(m, &s);
                for (int slept = 0; slept < backoff && !atomic_load(&m->stop);
                     slept += timeout_ms) {
                    if (sleep_or_stop(m, timeout_ms))
                        break;
                    master_sm_on_fault(&m->sm, s.fault, tars_mono_us(), &s);
                    push(m, &s);
                }
                backoff = backoff * 2 > BACKOFF_MAX_MS ? BACKOFF_MAX_MS : backoff * 2;
                continue;
            }
            open_ = true;
            pthread_mutex_lock(&m->mu);
            if (ever_opened)
                m->st.reconnects++;
            m->st.have_identity = m->t->have_identity;
            m->st.identity = m->t->identity;
            pthread_mutex_unlock(&m->mu);
            ever_opened = true;
            master_sm_new_session(&m->sm);
        }
        uint8_t buf[64];
        size_t len = 0;
        int rc = m->t->read(m->t, buf, sizeof(buf), &len, timeout_ms);
        int64_t now = tars_mono_us();
        master_packet_t p;
        if (rc == 0)
            rc = master_packet_decode(buf, len, &p);
        if (rc == 0) {
            backoff = BACKOFF_MIN_MS;
            pthread_mutex_lock(&m->mu);
            m->st.packets++;
            pthread_mutex_unlock(&m->mu);
            master_sm_on_packet(&m->sm, &p, now, &s);
        } else {
            master_sm_on_fault(&m->sm, fault_of(rc), now, &s);
            if (connection_lost(rc)) {
                m->t->close(m->t);
                open_ = false;
            }
        }
        push(m, &s);
    }
    if (open_)
        m->t->close(m->t);
    return NULL;
}

master_t *master_create(const char *spec, const master_calib_t *cal, char *err, size_t errlen)
{
    char why[200];
    if (!spec || !cal) {
        snprintf(err, errlen, "master: no device spec or calibration");
        return NULL;
    }
    if (master_calib_validate(cal, why, sizeof(why)) != 0) {
        snprintf(err, errlen, "%s: calibration: %s", spec, why);
        return NULL;
    }
    master_t *m = calloc(1, sizeof(*m));
    if (!m) {
        snprintf(err, errlen, "%s: out of memory", spec);
        return NULL;
    }
    m->efd = m->wake_fd = -1;
    pthread_mutex_init(&m->mu, NULL);
    snprintf(m->spec, sizeof(m->spec), "%s", spec);
    master_sm_init(&m->sm, cal);

    if (strncmp(spec, "usb:", 4) == 0)
        m->t = master_usb_create(spec + 4, err, errlen);
    else if (strncmp(spec, "serial:", 7) == 0)
        m->t = master_serial_create(spec + 7, err, errlen);
    else
        snprintf(err, errlen, "%s: unknown device (expected usb:VVVV:PPPP or serial:PATH)", spec);
    if (!m->t)
        goto fail;

    m->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    m->wake_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (m->efd < 0 || m->wake_fd < 0) {
        snprintf(err, errlen, "%s: eventfd: %s", spec, strerror(errno));
        goto fail;
    }
    int rc = pthread_create(&m->thread, NULL, reader, m);
    if (rc) {
        snprintf(err, errlen, "%s: pthread_create: %s", spec, strerror(rc));
        goto fail;
    }
    m->started = true;
    return m;
fail:
    master_destroy(m);
    return NULL;
}

void master_destroy(master_t *m)
{
    if (!m)
        return;
    if (m->started) {
        atomic_store(&m->stop, true);
        uint64_t one = 1;
        ssize_t w = write(m->wake_fd, &one, sizeof(one));
        (void)w;
        pthread_join(m->thread, NULL);
    }
    if (m->t)
        m->t->destroy(m->t);
    if (m->efd >= 0)
        close(m->efd);
    if (m->wake_fd >= 0)
        close(m->wake_fd);
    pthread_mutex_destroy(&m->mu);
    free(m);
}

int master_fd(const master_t *m)
{
    return m->efd;
}

const char *master_name(const master_t *m)
{
    return m->spec;
}

int master_read(master_t *m, master_sample_t *out)
{
    pthread_mutex_lock(&m->mu);
    if (!m->count) {
        /* Reset the eventfd under the lock so a concurrent push re-arms it. */
        uint64_t v;
        ssize_t r = read(m->efd, &v, sizeof(v));
        (void)r;
        pthread_mutex_unlock(&m->mu);
        return -EAGAIN;
    }
    *out = m->q[m->head];
    m->head = (m->head + 1) % QUEUE_LEN;
    m->count--;
    if (!m->count) {
        uint64_t v;
        ssize_t r = read(m->efd, &v, sizeof(v));
        (void)r;
    }
    pthread_mutex_unlock(&m->mu);
    return 0;
}

void master_stats(master_t *m, master_stats_t *out)
{
    pthread_mutex_lock(&m->mu);
    *out = m->st;
    pthread_mutex_unlock(&m->mu);
}
