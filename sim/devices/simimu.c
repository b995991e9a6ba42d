/* SPDX-License-Identifier: MIT */
/* simimu.c - the simulated board: bus routing by address, simulated clock, faults, sources (simimu.h). */
#include "simimu.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "simdev.h"

#define MAX_DEV 2

struct simimu {
    orient_imu_part part;
    orient_bus bus;
    int64_t now_ns;
    orient_sim_source src;
    void *ctx;
    orient_sim_input last;
    bool ended;
    int src_error;
    simdev *dev[MAX_DEV]; /* dev[0]: the IMU */
    int ndev;
    uint32_t nack_left, short_left;
    bool nack_forever, short_forever;
    bool stuck_high, stuck_low, wrong_who;
    uint8_t who_value;
    simimu_counters counters;
    double clock_scale; /* IMU oscillator / true time */
};

static const char names[] = "mpu6050, mpu6500, mpu9250, lsm6dso, lsm6dso+qmc5883l, icm42688, icm42688+qmc5883l";
const char *simimu_names(void) { return names; }

int64_t sim_now(const simimu *s) { return s->now_ns; }
double sim_clock_scale(const simimu *s) { return s->clock_scale; }

int simimu_set_clock_error(simimu *s, double ppm) {
    if (!s || !isfinite(ppm) || ppm <= -1e5 || ppm >= 1e5) return ORIENT_EINVAL; /* within +-10 % */
    s->clock_scale = 1.0 + ppm * 1e-6;
    return ORIENT_OK;
}

simdev *sim_find(simimu *s, uint8_t addr) {
    for (int i = 0; i < s->ndev; i++)
        if (s->dev[i]->addr == addr) return s->dev[i];
    return NULL;
}

static void default_input(orient_sim_input *in) {
    memset(in, 0, sizeof *in);
    in->acc.z = (orient_real)SIM_G;
    in->temp_c = 25.0;
}

void sim_input(simimu *s, double t, orient_sim_input *out) {
    if (s->src && !s->ended && s->src_error == 0) {
        orient_sim_input in = s->last;
        int rc = s->src(s->ctx, t, &in);
        if (rc > 0) {
            s->last = in;
        } else if (rc == 0) {
            s->ended = true;
        } else {
            s->src_error = rc;
        }
    }
    *out = s->last;
}

/* Samples of all devices are produced in time order (the source sees non-decreasing t, which keeps a
 * streaming source simple), the clock standing at each sample while it is made. */
static void advance_to(simimu *s, int64_t t) {
    if (t < s->now_ns) return;
    for (int i = 0; i < s->ndev; i++) s->dev[i]->catchup(s->dev[i], t);
    for (;;) {
        simdev *first = NULL;
        int64_t due = INT64_MAX;
        for (int i = 0; i < s->ndev; i++) {
            int64_t d = s->dev[i]->next_tick(s->dev[i]);
            if (d < due) {
                due = d;
                first = s->dev[i];
            }
        }
        if (!first || due > t) break;
        if (due > s->now_ns) s->now_ns = due;
        first->advance(first, due);
    }
    s->now_ns = t;
}

static bool take(uint32_t *left, bool forever) {
    if (forever) return true;
    if (*left == 0) return false;
    (*left)--;
    return true;
}

static simdev *route(simimu *s, uint8_t addr) {
    simdev *d = sim_find(s, addr);
    if (d && d->visible && !d->visible(d)) return NULL;
    return d;
}

static int bus_read(void *h, uint8_t addr, uint8_t reg, uint8_t *data, size_t len) {
    simimu *s = h;
    s->counters.transfers++;
    if (!data || len == 0) return ORIENT_EINVAL;
    simdev *d = route(s, addr);
    if (!d || take(&s->nack_left, s->nack_forever)) {
        memset(data, 0xFF, len); /* nobody drives SDA: the pull-ups read 1s */
        s->counters.nacked++;
        return ORIENT_EBUS;
    }
    if (take(&s->short_left, s->short_forever)) {
        size_t k = len / 2;
        if (k) d->read(d, reg, data, k);
        memset(data + k, 0xFF, len - k);
        s->counters.cut_short++;
        return ORIENT_EBUS;
    }
    d->read(d, reg, data, len);
    if (s->wrong_who && d == s->dev[0] && reg == d->whoami_reg) data[0] = s->who_value;
    return ORIENT_OK;
}

static int bus_write(void *h, uint8_t addr, uint8_t reg, const uint8_t *data, size_t len) {
    simimu *s = h;
    s->counters.transfers++;
    if (!data || len == 0) return ORIENT_EINVAL;
    simdev *d = route(s, addr);
    if (!d || take(&s->nack_left, s->nack_forever)) {
        s->counters.nacked++;
        return ORIENT_EBUS;
    }
    d->write(d, reg, data, len);
    return ORIENT_OK;
}

static void bus_delay(void *h, uint32_t us) {
    simimu *s = h;
    advance_to(s, s->now_ns + (int64_t)us * 1000);
}

static bool add(simimu *s, simdev *d) {
    if (!d) return false;
    s->dev[s->ndev++] = d;
    return true;
}

simimu *simimu_create(const char *name, orient_sim_source src, void *ctx) {
    if (!name) return NULL;
    simimu *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->src = src;
    s->ctx = ctx;
    default_input(&s->last);
    s->clock_scale = 1.0;
    s->bus.read_reg = bus_read;
    s->bus.write_reg = bus_write;
    s->bus.delay_us = bus_delay;
    s->bus.handle = s;
    bool ok = false;
    if (!strcmp(name, "mpu6050")) {
        s->part = ORIENT_IMU_MPU6050;
        ok = add(s, sim_mpu_create(s, 0x68, 6050));
    } else if (!strcmp(name, "mpu6500")) {
        s->part = ORIENT_IMU_MPU6500;
        ok = add(s, sim_mpu_create(s, 0x68, 6500));
    } else if (!strcmp(name, "mpu9250")) {
        s->part = ORIENT_IMU_MPU9250;
        ok = add(s, sim_mpu_create(s, 0x68, 9250)) && add(s, sim_ak8963_create(s, s->dev[0]));
    } else if (!strcmp(name, "lsm6dso") || !strcmp(name, "lsm6dso+lis3mdl")) {
        s->part = ORIENT_IMU_LSM6DSO;
        ok = add(s, sim_lsm6dso_create(s, 0x6A)) && add(s, sim_lis3mdl_create(s, 0x1C));
    } else if (!strcmp(name, "lsm6dso+qmc5883l")) {
        s->part = ORIENT_IMU_LSM6DSO;
        ok = add(s, sim_lsm6dso_create(s, 0x6A)) && add(s, sim_qmc5883l_create(s, 0x0D));
    } else if (!strcmp(name, "icm42688") || !strcmp(name, "icm42688+lis3mdl")) {
        s->part = ORIENT_IMU_ICM42688;
        ok = add(s, sim_icm42688_create(s, 0x68)) && add(s, sim_lis3mdl_create(s, 0x1C));
    } else if (!strcmp(name, "icm42688+qmc5883l")) {
        s->part = ORIENT_IMU_ICM42688;
        ok = add(s, sim_icm42688_create(s, 0x68)) && add(s, sim_qmc5883l_create(s, 0x0D));
    }
    if (!ok) {
        simimu_destroy(s);
        return NULL;
    }
    return s;
}

void simimu_destroy(simimu *s) {
    if (!s) return;
    for (int i = 0; i < s->ndev; i++) free(s->dev[i]);
    free(s);
}

const orient_bus *simimu_bus(simimu *s) { return s ? &s->bus : NULL; }
orient_imu_part simimu_part(const simimu *s) { return s ? s->part : ORIENT_IMU_NONE; }
uint8_t simimu_addr(const simimu *s) { return s ? s->dev[0]->addr : 0; }
double simimu_time(const simimu *s) { return s ? (double)s->now_ns * 1e-9 : 0; }

void simimu_advance(simimu *s, double t) {
    if (!s || !(t >= 0) || !isfinite(t)) return;
    advance_to(s, (int64_t)llround(t * 1e9));
}

int simimu_drdy(const simimu *s) {
    if (!s) return 0;
    if (s->stuck_high) return 1;
    if (s->stuck_low) return 0;
    const simdev *d = s->dev[0];
    return d->line ? d->line(d, s->now_ns) : 0;
}

uint64_t simimu_drdy_edges(const simimu *s) { return s ? s->dev[0]->edges : 0; }

double simimu_next_drdy(const simimu *s) {
    if (!s || s->stuck_high || s->stuck_low) return -1;
    const simdev *d = s->dev[0];
    int64_t t = d->next_edge ? d->next_edge(d, s->now_ns) : -1;
    return t < 0 ? -1.0 : (double)t * 1e-9;
}

int simimu_inject(simimu *s, simimu_fault fault, uint32_t arg) {
    if (!s) return ORIENT_EINVAL;
    switch (fault) {
    case SIMIMU_FAULT_NACK:
        s->nack_forever = arg == 0;
        s->nack_left = arg;
        return ORIENT_OK;
    case SIMIMU_FAULT_SHORT_READ:
        s->short_forever = arg == 0;
        s->short_left = arg;
        return ORIENT_OK;
    case SIMIMU_FAULT_DRDY_STUCK_HIGH:
        s->stuck_high = true;
        s->stuck_low = false;
        return ORIENT_OK;
    case SIMIMU_FAULT_DRDY_STUCK_LOW:
        s->stuck_low = true;
        s->stuck_high = false;
        return ORIENT_OK;
    case SIMIMU_FAULT_FIFO_OVERFLOW:
        if (s->dev[0]->overflow) s->dev[0]->overflow(s->dev[0]);
        return ORIENT_OK;
    case SIMIMU_FAULT_RESET:
        s->dev[0]->reset(s->dev[0]);
        return ORIENT_OK;
    case SIMIMU_FAULT_WRONG_WHOAMI:
        s->wrong_who = true;
        s->who_value = (uint8_t)arg;
        return ORIENT_OK;
    default: return ORIENT_EINVAL;
    }
}

void simimu_clear_faults(simimu *s) {
    if (!s) return;
    s->nack_forever = s->short_forever = false;
    s->nack_left = s->short_left = 0;
    s->stuck_high = s->stuck_low = s->wrong_who = false;
}

bool simimu_source_ended(const simimu *s) { return s ? s->ended : true; }
int simimu_source_error(const simimu *s) { return s ? s->src_error : ORIENT_EINVAL; }

simimu_counters simimu_get_counters(const simimu *s) {
    simimu_counters c;
    memset(&c, 0, sizeof c);
    if (!s) return c;
    c = s->counters;
    c.samples = s->dev[0]->samples;
    return c;
}

int simimu_peek(const simimu *s, uint8_t addr, uint8_t reg) {
    if (!s) return -1;
    for (int i = 0; i < s->ndev; i++)
        if (s->dev[i]->addr == addr) return s->dev[i]->peek ? s->dev[i]->peek(s->dev[i], reg) : -1;
    return -1;
}

/* ---- zero-order-hold table source ---- */
int orient_sim_table_source(void *ctx, double t, orient_sim_input *out) {
    orient_sim_table *tb = ctx;
    if (!tb || !tb->rows || tb->n == 0) return ORIENT_EINVAL;
    if (tb->cursor >= tb->n || tb->rows[tb->cursor].t > t) { /* went back in time: search again */
        tb->cursor = 0;
        tb->mag_seen = false;
        if (tb->rows[0].in.has_mag) {
            tb->mag_seen = true;
            tb->mag_row = 0;
        }
    }
    while (tb->cursor + 1 < tb->n && tb->rows[tb->cursor + 1].t <= t) {
        tb->cursor++;
        if (tb->rows[tb->cursor].in.has_mag) {
            tb->mag_seen = true;
            tb->mag_row = tb->cursor;
        }
    }
    if (tb->cursor == 0 && tb->rows[0].in.has_mag) {
        tb->mag_seen = true;
        tb->mag_row = 0;
    }
    const orient_sim_row *r = &tb->rows[tb->cursor];
    *out = r->in;
    if (tb->mag_seen) {
        out->mag = tb->rows[tb->mag_row].in.mag;
        out->has_mag = true;
    }
    if (tb->cursor + 1 == tb->n) { /* past the last row by more than one interval: ended */
        double dt = tb->n > 1 ? tb->rows[tb->n - 1].t - tb->rows[tb->n - 2].t : 0;
        if (t > r->t + dt) return 0;
    }
    return 1;
}
