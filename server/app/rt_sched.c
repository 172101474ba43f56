/* SCHED_FIFO for the calling thread: rt_sched.h. */
#include "rt_sched.h"

#include <pthread.h>
#include <sched.h>

int tars_thread_rt(int prio)
{
    struct sched_param sp = {.sched_priority = prio};
    int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
    if (prio < lo)
        sp.sched_priority = lo;
    if (prio > hi)
        sp.sched_priority = hi;
    int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    return rc ? -rc : 0;
}
