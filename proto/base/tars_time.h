/* The one clock helper of TARS (C and C++). Every time in the project is an
 * int64 count of microseconds on one of two clocks:
 *   tars_mono_us()  CLOCK_MONOTONIC: deadlines, watchdogs, rates, ages, the
 *                   executor's and the serial link's time base, V4L2
 *                   capture timestamps (the kernel stamps buffers on it);
 *   tars_wall_us()  CLOCK_REALTIME: what travels between machines (utime
 *                   fields of the LCM types, signing timestamps).
 * docs/conventions.md ("Time"). Header-only: nothing to link. */
#ifndef TARS_TIME_H
#define TARS_TIME_H

#include <stdint.h>
#include <time.h>

static inline int64_t tars_clock_us(clockid_t clock)
{
    struct timespec ts;
    clock_gettime(clock, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static inline int64_t tars_mono_us(void)
{
    return tars_clock_us(CLOCK_MONOTONIC);
}
static inline int64_t tars_wall_us(void)
{
    return tars_clock_us(CLOCK_REALTIME);
}

#endif
