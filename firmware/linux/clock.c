/* SPDX-License-Identifier: MIT */
/*
 * clock.c - CLOCK_MONOTONIC helpers (see clock.h).
 */
#include "orient/linux/clock.h"

#include <errno.h>
#include <time.h>

uint64_t orient_clock_ns(void)
{
    struct timespec ts;
    /* CLOCK_MONOTONIC cannot fail with a valid timespec pointer (clock_gettime(2)). */
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

uint64_t orient_clock_us(void)
{
    return orient_clock_ns() / 1000u;
}

void orient_clock_sleep_until_us(uint64_t t_us, volatile int *stop)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(t_us / 1000000u);
    ts.tv_nsec = (long)((t_us % 1000000u) * 1000u);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
        if (stop && *stop) return;
    }
}
