/* Ring of recent controller states with time interpolation; see
 * robot_history.h for the threading contract. */
#include "robot_history.h"

#include <errno.h>
#include <pthread.h>
#include <stdlib.h>

struct robot_history {
    /* mutable: sample() is logically const but must take the lock */
    pthread_mutex_t lock;
    int cap, head, count; /* head: index of the oldest entry */
    robot_state_t ring[];
};

robot_history_t *robot_history_create(int capacity)
{
    robot_history_t *h;
    if (capacity < 1 || capacity > (1 << 20))
        return NULL;
    h = calloc(1, sizeof(*h) + (size_t)capacity * sizeof(robot_state_t));
    if (!h)
        return NULL;
    if (pthread_mutex_init(&h->lock, NULL) != 0) {
        free(h);
        return NULL;
    }
    h->cap = capacity;
    return h;
}

void robot_history_destroy(robot_history_t *h)
{
    if (!h)
        return;
    pthread_mutex_destroy(&h->lock);
    free(h);
}

static const robot_state_t *at(const robot_history_t *h, int i)
{
    return &h->ring[(h->head + i) % h->cap];
}

int robot_history_push(robot_history_t *h, const robot_state_t *s)
{
    int rc = 0;
    pthread_mutex_lock(&h->lock);
    if (h->count > 0 && s->host_us < at(h, h->count - 1)->host_us) {
        rc = -EINVAL;
    } else if (h->count < h->cap) {
        h->ring[(h->head + h->count) % h->cap] = *s;
        h->count++;
    } else {
        h->ring[h->head] = *s; /* overwrite the oldest */
        h->head = (h->head + 1) % h->cap;
    }
    pthread_mutex_unlock(&h->lock);
    return rc;
}

static void interpolate(const robot_state_t *a, const robot_state_t *b, int64_t t,
                        robot_state_t *out)
{
    int64_t span = b->host_us - a->host_us;
    double f = span > 0 ? (double)(t - a->host_us) / (double)span : 0.0;
    /* Discrete fields from the nearer state: a flag must never be "half set". */
    *out = f < 0.5 ? *a : *b;
    for (int j = 0; j < ROBOT_JOINTS; j++) {
        /* Plain linear blend, no angle wrapping: joint angles are not
         * periodic here (joint 6 spans +-266 deg, beyond one turn). */
        out->q[j] = a->q[j] + f * (b->q[j] - a->q[j]);
        out->qd[j] = a->qd[j] + f * (b->qd[j] - a->qd[j]);
    }
    out->gripper = a->gripper + f * (b->gripper - a->gripper);
    out->host_us = t;
}

int robot_history_sample(const robot_history_t *ch, int64_t t_us, robot_state_t *out)
{
    robot_history_t *h = (robot_history_t *)ch;
    int rc = 0;
    pthread_mutex_lock(&h->lock);
    if (h->count == 0) {
        rc = -EAGAIN;
    } else if (t_us <= at(h, 0)->host_us) {
        *out = *at(h, 0);
    } else if (t_us >= at(h, h->count - 1)->host_us) {
        *out = *at(h, h->count - 1);
    } else {
        /* Invariant: at(lo)->host_us < t_us <= at(hi)->host_us */
        int lo = 0, hi = h->count - 1;
        while (hi - lo > 1) {
            int mid = lo + (hi - lo) / 2;
            if (at(h, mid)->host_us < t_us)
                lo = mid;
            else
                hi = mid;
        }
        interpolate(at(h, lo), at(h, hi), t_us, out);
    }
    pthread_mutex_unlock(&h->lock);
    return rc;
}

int robot_history_count(const robot_history_t *ch)
{
    robot_history_t *h = (robot_history_t *)ch;
    pthread_mutex_lock(&h->lock);
    int n = h->count;
    pthread_mutex_unlock(&h->lock);
    return n;
}
