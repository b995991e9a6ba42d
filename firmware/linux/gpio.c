/* SPDX-License-Identifier: MIT */
/*
 * gpio.c - data-ready edges through libgpiod (1.6 or 2.x API, chosen at build time) or a timerfd (see gpio.h).
 */
#include "orient/linux/gpio.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "orient/linux/clock.h"
#include "orient/error.h"
#include "orient/linux/access.h"

#ifndef ORIENT_GPIOD_API
#define ORIENT_GPIOD_API 0
#endif
#if ORIENT_GPIOD_API
#include <gpiod.h>
#endif

#define EVENT_BATCH 64

const char *orient_drdy_api(void)
{
#if ORIENT_GPIOD_API == 2
    return "libgpiod 2.x API";
#elif ORIENT_GPIOD_API == 1
    return "libgpiod 1.6 API";
#else
    return "none";
#endif
}

static void reset(orient_drdy *d)
{
    memset(d, 0, sizeof *d);
    d->fd = -1;
}

static uint64_t period_ns(double rate_hz)
{
    return (uint64_t)(1e9 / rate_hz + 0.5);
}

#if ORIENT_GPIOD_API
/* Account one edge at t_ns: missed edges from the sequence number (seqno > 0) or from the time since the last. */
static void note_edge(orient_drdy *d, uint64_t t_ns, unsigned long seqno)
{
    if (d->have_last) {
        if (seqno > 0) {
            if (seqno > d->last_seqno + 1) d->missed += seqno - d->last_seqno - 1;
        } else if (d->period_ns > 0 && t_ns > d->last_ns) {
            uint64_t dt = t_ns - d->last_ns;
            if (2 * dt > 3 * d->period_ns) d->missed += (dt + d->period_ns / 2) / d->period_ns - 1;
        }
    }
    d->have_last = true;
    d->last_ns = t_ns;
    d->last_seqno = seqno;
    d->events++;
}
#endif

#if ORIENT_GPIOD_API > 0
/* "gpio CHIP: open: ERROR; what to do" (access.h), with the node that CHIP names: a path as given, "gpiochip0" and
 * "0" as /dev/gpiochip0 (a label is named as given). */
static void open_error(orient_drdy *d, const char *chip, const char *step, unsigned line, bool with_line, int err)
{
    char node[128], hint[400];
    size_t k = 0;
    while (chip[k] >= '0' && chip[k] <= '9') k++;
    if (strchr(chip, '/'))
        snprintf(node, sizeof node, "%s", chip);
    else if (k > 0 && chip[k] == '\0')
        snprintf(node, sizeof node, "/dev/gpiochip%s", chip);
    else
        snprintf(node, sizeof node, "/dev/%s", chip);
    (void)orient_access_hint(ORIENT_NODE_GPIO, node, err, hint, sizeof hint);
    if (with_line)
        snprintf(d->error, sizeof d->error, "gpio %s line %u: %s: %s%s%s", chip, line, step, strerror(err),
                 hint[0] ? "; " : "", hint);
    else
        snprintf(d->error, sizeof d->error, "gpio %s: %s: %s%s%s", chip, step, strerror(err), hint[0] ? "; " : "",
                 hint);
}
#endif

#if ORIENT_GPIOD_API == 2
/* "gpiochip0" -> "/dev/gpiochip0"; paths stay as given. */
static void chip_path(char *out, size_t cap, const char *chip)
{
    if (strchr(chip, '/'))
        snprintf(out, cap, "%s", chip);
    else
        snprintf(out, cap, "/dev/%s", chip);
}
#endif

#if ORIENT_GPIOD_API == 2
int orient_drdy_open_gpio(orient_drdy *d, const char *chip, unsigned line, double rate_hz, bool falling_edge)
{
    char path[128];
    struct gpiod_chip *c;
    struct gpiod_line_settings *ls = NULL;
    struct gpiod_line_config *lc = NULL;
    struct gpiod_request_config *rc = NULL;
    struct gpiod_line_request *req = NULL;
    const char *step = "";

    reset(d);
    if (!(rate_hz > 0.0)) {
        snprintf(d->error, sizeof d->error, "gpio: rate must be > 0");
        return ORIENT_EINVAL;
    }
    chip_path(path, sizeof path, chip);
    c = gpiod_chip_open(path);
    if (!c) {
        open_error(d, path, "open", 0, false, errno);
        return ORIENT_EIO;
    }
    step = "line settings";
    ls = gpiod_line_settings_new();
    lc = gpiod_line_config_new();
    rc = gpiod_request_config_new();
    if (!ls || !lc || !rc) goto fail;
    step = "configure line";
    if (gpiod_line_settings_set_direction(ls, GPIOD_LINE_DIRECTION_INPUT) < 0 ||
        gpiod_line_settings_set_edge_detection(ls, falling_edge ? GPIOD_LINE_EDGE_FALLING : GPIOD_LINE_EDGE_RISING) <
            0 ||
        gpiod_line_settings_set_event_clock(ls, GPIOD_LINE_CLOCK_MONOTONIC) < 0)
        goto fail;
    if (gpiod_line_config_add_line_settings(lc, &line, 1, ls) < 0) goto fail;
    gpiod_request_config_set_consumer(rc, "orientd");
    gpiod_request_config_set_event_buffer_size(rc, EVENT_BATCH);
    step = "request line";
    req = gpiod_chip_request_lines(c, rc, lc);
    if (!req) goto fail;
    step = "event buffer";
    d->buf = gpiod_edge_event_buffer_new(EVENT_BATCH);
    if (!d->buf) goto fail;
    gpiod_line_settings_free(ls);
    gpiod_line_config_free(lc);
    gpiod_request_config_free(rc);
    d->chip = c;
    d->line = req;
    d->fd = gpiod_line_request_get_fd(req);
    d->period_ns = period_ns(rate_hz);
    d->kind = ORIENT_DRDY_GPIO;
    return ORIENT_OK;
fail:
    open_error(d, path, step, line, true, errno);
    if (req) gpiod_line_request_release(req);
    gpiod_line_settings_free(ls);
    gpiod_line_config_free(lc);
    gpiod_request_config_free(rc);
    gpiod_chip_close(c);
    d->buf = NULL;
    return ORIENT_EIO;
}

static int gpio_read(orient_drdy *d, uint64_t *ts_ns)
{
    int got = 0;
    for (;;) {
        struct pollfd p = {d->fd, POLLIN, 0};
        int n, r = poll(&p, 1, 0);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        n = gpiod_line_request_read_edge_events(d->line, d->buf, EVENT_BATCH);
        if (n < 0) {
            snprintf(d->error, sizeof d->error, "gpio: read edge events: %s", strerror(errno));
            return ORIENT_EIO;
        }
        for (int i = 0; i < n; i++) {
            struct gpiod_edge_event *ev = gpiod_edge_event_buffer_get_event(d->buf, (unsigned long)i);
            uint64_t t = gpiod_edge_event_get_timestamp_ns(ev);
            /* line_seqno counts from 1 for the first event of the request. */
            note_edge(d, t, gpiod_edge_event_get_line_seqno(ev));
            *ts_ns = t;
            got++;
        }
        if (n < EVENT_BATCH) break;
    }
    return got;
}

static void gpio_close(orient_drdy *d)
{
    if (d->buf) gpiod_edge_event_buffer_free(d->buf);
    if (d->line) gpiod_line_request_release(d->line);
    if (d->chip) gpiod_chip_close(d->chip);
}

#elif ORIENT_GPIOD_API == 1
int orient_drdy_open_gpio(orient_drdy *d, const char *chip, unsigned line, double rate_hz, bool falling_edge)
{
    struct gpiod_chip *c;
    struct gpiod_line *l;
    int rc;

    reset(d);
    if (!(rate_hz > 0.0)) {
        snprintf(d->error, sizeof d->error, "gpio: rate must be > 0");
        return ORIENT_EINVAL;
    }
    /* gpiod_chip_open_lookup takes a name, a path, a label or a number. */
    c = gpiod_chip_open_lookup(chip);
    if (!c) {
        open_error(d, chip, "open", 0, false, errno);
        return ORIENT_EIO;
    }
    l = gpiod_chip_get_line(c, line);
    if (!l) {
        snprintf(d->error, sizeof d->error, "gpio %s line %u: %s", chip, line, strerror(errno));
        gpiod_chip_close(c);
        return ORIENT_EIO;
    }
    rc = falling_edge ? gpiod_line_request_falling_edge_events(l, "orientd")
                      : gpiod_line_request_rising_edge_events(l, "orientd");
    if (rc < 0) {
        open_error(d, chip, "request edge events", line, true, errno);
        gpiod_chip_close(c);
        return ORIENT_EIO;
    }
    d->chip = c;
    d->line = l;
    d->fd = gpiod_line_event_get_fd(l);
    d->period_ns = period_ns(rate_hz);
    d->kind = ORIENT_DRDY_GPIO;
    /* Which clock stamps the events: CLOCK_MONOTONIC since Linux 5.7, CLOCK_REALTIME before. The v1 uAPI cannot
     * be asked, so the first event decides (gpio_read); until then assume monotonic. */
    d->clock_offset_ns = 0;
    return ORIENT_OK;
}

static int gpio_read(orient_drdy *d, uint64_t *ts_ns)
{
    struct gpiod_line_event ev[EVENT_BATCH];
    int got = 0;
    for (;;) {
        struct pollfd p = {d->fd, POLLIN, 0};
        int n, r = poll(&p, 1, 0);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        n = gpiod_line_event_read_multiple(d->line, ev, EVENT_BATCH);
        if (n < 0) {
            snprintf(d->error, sizeof d->error, "gpio: read line events: %s", strerror(errno));
            return ORIENT_EIO;
        }
        for (int i = 0; i < n; i++) {
            uint64_t t = (uint64_t)ev[i].ts.tv_sec * 1000000000u + (uint64_t)ev[i].ts.tv_nsec;
            if (!d->have_last) {
                /* An event stamped far (> 1 day) from CLOCK_MONOTONIC is a CLOCK_REALTIME stamp (kernel < 5.7). */
                struct timespec rt;
                uint64_t mono = orient_clock_ns(), real;
                clock_gettime(CLOCK_REALTIME, &rt);
                real = (uint64_t)rt.tv_sec * 1000000000u + (uint64_t)rt.tv_nsec;
                if ((t > mono ? t - mono : mono - t) > 86400000000000ull) d->clock_offset_ns = (int64_t)(real - mono);
            }
            t = (uint64_t)((int64_t)t - d->clock_offset_ns);
            note_edge(d, t, 0);
            *ts_ns = t;
            got++;
        }
        if (n < EVENT_BATCH) break;
    }
    return got;
}

static void gpio_close(orient_drdy *d)
{
    if (d->line) gpiod_line_release(d->line);
    if (d->chip) gpiod_chip_close(d->chip);
}

#else
int orient_drdy_open_gpio(orient_drdy *d, const char *chip, unsigned line, double rate_hz, bool falling_edge)
{
    (void)rate_hz;
    (void)falling_edge;
    reset(d);
    snprintf(d->error, sizeof d->error,
             "gpio %s line %u: this orientd was built without libgpiod (ORIENT_GPIOD_API=off); use the timer", chip,
             line);
    return ORIENT_ENOTSUP;
}

static int gpio_read(orient_drdy *d, uint64_t *ts_ns)
{
    (void)d;
    (void)ts_ns;
    return ORIENT_ENOTSUP;
}

static void gpio_close(orient_drdy *d)
{
    (void)d;
}
#endif

int orient_drdy_open_timer(orient_drdy *d, double rate_hz)
{
    struct itimerspec its;
    reset(d);
    if (!(rate_hz > 0.0) || rate_hz > 1e6) {
        snprintf(d->error, sizeof d->error, "timer: rate %g Hz out of range (0, 1e6]", rate_hz);
        return ORIENT_EINVAL;
    }
    d->fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    if (d->fd < 0) {
        snprintf(d->error, sizeof d->error, "timer: timerfd_create: %s", strerror(errno));
        return ORIENT_EIO;
    }
    d->period_ns = period_ns(rate_hz);
    d->t0_ns = orient_clock_ns() + d->period_ns;
    its.it_value.tv_sec = (time_t)(d->t0_ns / 1000000000u);
    its.it_value.tv_nsec = (long)(d->t0_ns % 1000000000u);
    its.it_interval.tv_sec = (time_t)(d->period_ns / 1000000000u);
    its.it_interval.tv_nsec = (long)(d->period_ns % 1000000000u);
    if (timerfd_settime(d->fd, TFD_TIMER_ABSTIME, &its, NULL) < 0) {
        snprintf(d->error, sizeof d->error, "timer: timerfd_settime: %s", strerror(errno));
        close(d->fd);
        d->fd = -1;
        return ORIENT_EIO;
    }
    d->kind = ORIENT_DRDY_TIMER;
    return ORIENT_OK;
}

static int timer_read(orient_drdy *d, uint64_t *ts_ns)
{
    uint64_t n;
    ssize_t r = read(d->fd, &n, sizeof n);
    if (r < 0) {
        if (errno == EAGAIN || errno == EINTR) return 0;
        snprintf(d->error, sizeof d->error, "timer: read: %s", strerror(errno));
        return ORIENT_EIO;
    }
    if (r != (ssize_t)sizeof n || n == 0) return 0;
    /* Tick k (0-based) is due at t0 + k * period; more than one expiration per read are overruns. */
    d->ticks += n;
    d->events++;
    d->missed += n - 1;
    *ts_ns = d->t0_ns + (d->ticks - 1) * d->period_ns;
    d->last_ns = *ts_ns;
    d->have_last = true;
    return 1;
}

int orient_drdy_read(orient_drdy *d, uint64_t *ts_ns)
{
    switch (d->kind) {
    case ORIENT_DRDY_GPIO: return gpio_read(d, ts_ns);
    case ORIENT_DRDY_TIMER: return timer_read(d, ts_ns);
    default: snprintf(d->error, sizeof d->error, "data-ready source is closed"); return ORIENT_ESTATE;
    }
}

int orient_drdy_wait(orient_drdy *d, int timeout_ms, uint64_t *ts_ns)
{
    struct pollfd p;
    int r;
    if (d->fd < 0) {
        snprintf(d->error, sizeof d->error, "data-ready source is closed");
        return ORIENT_ESTATE;
    }
    p.fd = d->fd;
    p.events = POLLIN;
    p.revents = 0;
    r = poll(&p, 1, timeout_ms);
    if (r < 0) {
        if (errno == EINTR) return 0;
        snprintf(d->error, sizeof d->error, "data-ready: poll: %s", strerror(errno));
        return ORIENT_EIO;
    }
    if (r == 0) return 0;
    return orient_drdy_read(d, ts_ns);
}

void orient_drdy_close(orient_drdy *d)
{
    if (d->kind == ORIENT_DRDY_GPIO) {
        gpio_close(d); /* closes the line fd too */
    } else if (d->kind == ORIENT_DRDY_TIMER && d->fd >= 0) {
        close(d->fd);
    }
    d->kind = ORIENT_DRDY_CLOSED;
    d->fd = -1;
    d->chip = d->line = d->buf = NULL;
}
