/* SPDX-License-Identifier: MIT */
/* simdev.c - helpers shared by the simulated devices (see simdev.h). */
#include "simdev.h"

#include <math.h>
#include <string.h>

void sim_ticker_start(sim_ticker *t, int64_t now, double hz) {
    if (!(hz > 0)) {
        sim_ticker_stop(t);
        return;
    }
    t->on = true;
    t->period_ns = 1e9 / hz;
    t->anchor = now;
    t->k = 0;
}

void sim_ticker_stop(sim_ticker *t) {
    t->on = false;
    t->k = 0;
}

int64_t sim_ticker_next(const sim_ticker *t) {
    return t->anchor + (int64_t)llround((double)(t->k + 1) * t->period_ns);
}

int64_t sim_ticker_due(const sim_ticker *t) { return t->on ? sim_ticker_next(t) : INT64_MAX; }

void sim_ticker_catchup(sim_ticker *t, int64_t now) {
    if (!t->on || now < sim_ticker_next(t)) return;
    double due = floor((double)(now - t->anchor) / t->period_ns); /* last tick index <= now */
    if (due - (double)t->k > SIM_MAX_CATCHUP) t->k = (uint64_t)(due - SIM_MAX_CATCHUP);
}

void sim_lpf_step(sim_lpf *f, const double x[3], double fc, double fs, double out[3]) {
    if (!(fc > 0) || !(fs > 0) || fc >= fs || !f->init) {
        for (int i = 0; i < 3; i++) f->y[i] = out[i] = x[i];
        f->init = true;
        return;
    }
    /* y += a (x - y), a = 1 - exp(-2 pi fc / fs): the discrete first-order low-pass with corner fc */
    double a = 1.0 - exp(-2.0 * SIM_PI * fc / fs);
    for (int i = 0; i < 3; i++) {
        f->y[i] += a * (x[i] - f->y[i]);
        out[i] = f->y[i];
    }
}

int16_t sim_counts(double value, double per_lsb, int32_t lo, int32_t hi) {
    double c = value / per_lsb;
    if (isnan(c)) return 0;
    c = floor(c + 0.5);
    if (c < (double)lo) return (int16_t)lo;
    if (c > (double)hi) return (int16_t)hi;
    return (int16_t)c;
}

void sim_fifo_clear(sim_fifo *f) {
    f->head = 0;
    f->len = 0;
}

size_t sim_fifo_push(sim_fifo *f, const uint8_t *p, size_t n, bool overwrite) {
    size_t lost = 0;
    for (size_t i = 0; i < n; i++) {
        if (f->len == f->cap) {
            lost++;
            if (!overwrite) continue;
            f->head = (f->head + 1) % f->cap;
            f->len--;
        }
        f->buf[(f->head + f->len) % f->cap] = p[i];
        f->len++;
    }
    return lost;
}

void sim_fifo_drop(sim_fifo *f, size_t n) {
    if (n > f->len) n = f->len;
    f->head = (f->head + n) % f->cap;
    f->len -= n;
}

bool sim_fifo_pop(sim_fifo *f, uint8_t *b) {
    if (f->len == 0) return false;
    *b = f->buf[f->head];
    f->head = (f->head + 1) % f->cap;
    f->len--;
    return true;
}
