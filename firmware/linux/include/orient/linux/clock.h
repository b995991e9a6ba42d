/* SPDX-License-Identifier: MIT */
/*
 * clock.h - monotonic time for the board port (CLOCK_MONOTONIC: never steps, unaffected by NTP/date changes).
 */
#ifndef ORIENT_LINUX_CLOCK_H
#define ORIENT_LINUX_CLOCK_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Microseconds of CLOCK_MONOTONIC. */
uint64_t orient_clock_us(void);
/* Nanoseconds of CLOCK_MONOTONIC. */
uint64_t orient_clock_ns(void);
/* Sleep until CLOCK_MONOTONIC reaches t_us (absolute; returns at once if it has passed; restarts on EINTR unless
 * *stop becomes non-zero; stop may be NULL). */
void orient_clock_sleep_until_us(uint64_t t_us, volatile int *stop);

#ifdef __cplusplus
}
#endif

#endif
