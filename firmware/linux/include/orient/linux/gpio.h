/* SPDX-License-Identifier: MIT */
/*
 * gpio.h - the IMU's data-ready signal: GPIO edge events with kernel timestamps (libgpiod), or a timer at the
 * sample rate when no GPIO line is configured.
 *
 * libgpiod API chosen at build time (CMake option ORIENT_GPIOD_API=auto|1|2|off, detected with pkg-config):
 *  - 2.x (Debian 13): line requests with GPIOD_LINE_CLOCK_MONOTONIC event timestamps; missed edges are the gaps in
 *    the kernel's per-line event sequence numbers (line_seqno).
 *  - 1.6 (Debian 12): line event requests; the kernel timestamps events with CLOCK_MONOTONIC since Linux 5.7 and
 *    CLOCK_REALTIME before (converted here when detected); missed edges are inferred from the time between events
 *    against the sample period (round(dt / period) - 1 when dt exceeds 1.5 periods).
 *  - off: only the timer fallback.
 * Timer fallback: a CLOCK_MONOTONIC timerfd at the rate; expirations beyond one per read are timer overruns,
 * counted as missed; each tick's timestamp is its nominal time on the grid start + k * period.
 */
#ifndef ORIENT_LINUX_GPIO_H
#define ORIENT_LINUX_GPIO_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { ORIENT_DRDY_CLOSED = 0, ORIENT_DRDY_GPIO, ORIENT_DRDY_TIMER } orient_drdy_kind;

typedef struct {
    orient_drdy_kind kind;
    int fd;                 /* poll() this for POLLIN; -1 when closed */
    void *chip, *line, *buf; /* libgpiod objects (1.6: chip, line; 2.x: chip, request, event buffer) */
    uint64_t period_ns;
    uint64_t t0_ns;         /* timer: time of tick 0 */
    uint64_t ticks;         /* timer: ticks so far */
    uint64_t last_ns;       /* time of the last event */
    unsigned long last_seqno;
    bool have_last;
    int64_t clock_offset_ns; /* 1.6 on kernels < 5.7: CLOCK_REALTIME - CLOCK_MONOTONIC, subtracted */
    uint64_t events;        /* edges / ticks seen */
    uint64_t missed;        /* edges / ticks missed */
    char error[512];
} orient_drdy;

/* Which data-ready implementation this build has: "libgpiod 1.6 API", "libgpiod 2.x API" or "none". */
const char *orient_drdy_api(void);

/* Request line `line` of chip (a name like "gpiochip0", a path "/dev/gpiochip0", or, with 1.6, a label or number)
 * for rising (or falling) edge events. rate_hz is the expected edge rate (for missed-edge inference).
 * Returns ORIENT_OK, ORIENT_EIO (message in d->error) or ORIENT_ENOTSUP (built without libgpiod). */
int orient_drdy_open_gpio(orient_drdy *d, const char *chip, unsigned line, double rate_hz, bool falling_edge);

/* Start a periodic CLOCK_MONOTONIC timer at rate_hz. */
int orient_drdy_open_timer(orient_drdy *d, double rate_hz);

/* Take every pending event without blocking: returns how many (0: none yet), *ts_ns = CLOCK_MONOTONIC time of the
 * latest one; or a negative ORIENT_E* code (message in d->error). */
int orient_drdy_read(orient_drdy *d, uint64_t *ts_ns);

/* Wait up to timeout_ms (-1: no limit) for events, then orient_drdy_read. Returns 0 on timeout or EINTR. */
int orient_drdy_wait(orient_drdy *d, int timeout_ms, uint64_t *ts_ns);

/* Release the line (or the timer). Safe to call twice. */
void orient_drdy_close(orient_drdy *d);

#ifdef __cplusplus
}
#endif

#endif
