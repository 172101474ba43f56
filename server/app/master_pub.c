#include "master_pub.h"
#include "tars_time.h"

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

#include "master/master.h"
#include "tars_master_arm_t.h"

struct master_pub {
    lcm_t *lcm;
    master_t *dev;
    int stop_fd;
    atomic_int link;
    pthread_t thread;
    int started;
};

static void publish(lcm_t *lcm, const master_sample_t *m)
{
    tars_master_arm_t msg;
    int32_t counts[MASTER_JOINTS];
    double q[MASTER_JOINTS];
    memset(&msg, 0, sizeof msg);
    msg.utime = tars_wall_us();
    msg.sample_us = m->sample_us;
    msg.seq = (int32_t)m->seq;
    msg.link_state = (int8_t)m->link_state; /* same numbering as master_arm_t.LINK_* */
    msg.holding = m->holding;
    msg.buttons = (int32_t)m->buttons;
    msg.num_joints = (int8_t)m->num_joints;
    memcpy(counts, m->counts, sizeof counts);
    memcpy(q, m->q, sizeof q);
    msg.counts = counts;
    msg.q = q;
    tars_master_arm_t_publish(lcm, TARS_CHANNEL_MASTER_ARM, &msg);
}

static void *master_main(void *arg)
{
    master_pub_t *mp = arg;
    pthread_setname_np(pthread_self(), "tars-master");
    struct pollfd fds[2] = {{.fd = master_fd(mp->dev), .events = POLLIN},
                            {.fd = mp->stop_fd, .events = POLLIN}};
    for (;;) {
        if (poll(fds, 2, 100) < 0 && errno != EINTR)
            break;
        if (fds[1].revents)
            break;
        master_sample_t m;
        /* Every sample goes out, held ones too: a client that sees
         * holding=true stops following, and silence would look like a
         * dead server rather than a faulty arm. */
        while (master_read(mp->dev, &m) == 0) {
            atomic_store(&mp->link, m.link_state);
            publish(mp->lcm, &m);
        }
    }
    return NULL;
}

master_pub_t *master_pub_start(lcm_t *lcm, const char *spec, const char *calib_path, char *err,
                               size_t errlen)
{
    master_calib_t cal;
    master_calib_default(&cal);
    if (calib_path[0] && master_calib_load(calib_path, &cal, err, errlen) < 0)
        return NULL;
    master_pub_t *mp = calloc(1, sizeof *mp);
    if (!mp) {
        snprintf(err, errlen, "master arm: out of memory");
        return NULL;
    }
    mp->lcm = lcm;
    mp->stop_fd = eventfd(0, EFD_CLOEXEC);
    atomic_store(&mp->link, TARS_MASTER_ARM_T_LINK_CONNECTING);
    char why[256];
    mp->dev = mp->stop_fd >= 0 ? master_create(spec, &cal, why, sizeof why) : NULL;
    if (!mp->dev) {
        snprintf(err, errlen, "master arm %s: %s", spec, mp->stop_fd < 0 ? strerror(errno) : why);
        master_pub_destroy(mp);
        return NULL;
    }
    int rc = pthread_create(&mp->thread, NULL, master_main, mp);
    if (rc) {
        snprintf(err, errlen, "master arm %s: pthread_create: %s", spec, strerror(rc));
        master_pub_destroy(mp);
        return NULL;
    }
    mp->started = 1;
    return mp;
}

int master_pub_link(const master_pub_t *mp)
{
    return atomic_load(&mp->link);
}

void master_pub_destroy(master_pub_t *mp)
{
    if (!mp)
        return;
    if (mp->started) {
        uint64_t one = 1;
        if (write(mp->stop_fd, &one, sizeof one) < 0) { /* the thread also times out */
        }
        pthread_join(mp->thread, NULL);
    }
    master_destroy(mp->dev);
    if (mp->stop_fd >= 0)
        close(mp->stop_fd);
    free(mp);
}
