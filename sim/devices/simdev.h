/* SPDX-License-Identifier: MIT */
/*
 * simdev.h - inside the simulated IMUs (not a public interface): one device on the simulated bus, and
 * the helpers every device model shares (sample clock, conversion to counts, low-pass, byte order).
 */
#ifndef ORIENT_SIMDEV_H
#define ORIENT_SIMDEV_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "simimu.h"

#define SIM_G 9.80665
#define SIM_PI 3.14159265358979323846
#define SIM_MAX_CATCHUP 4096 /* sample periods produced at most per clock jump (simimu.h) */

typedef struct simdev simdev;
struct simdev {
    uint8_t addr;
    uint8_t whoami_reg;  /* for the WRONG_WHOAMI fault; 0xFF: none */
    simimu *board;
    /* Serve len bytes from reg (auto-increment per the part). */
    void (*read)(simdev *d, uint8_t reg, uint8_t *buf, size_t len);
    void (*write)(simdev *d, uint8_t reg, const uint8_t *buf, size_t len);
    void (*advance)(simdev *d, int64_t now_ns);     /* produce every sample due up to now_ns */
    int64_t (*next_tick)(const simdev *d);           /* time of the next sample (INT64_MAX: none) */
    void (*catchup)(simdev *d, int64_t now_ns);      /* skip ahead to SIM_MAX_CATCHUP samples before now */
    bool (*visible)(const simdev *d);              /* NULL: always on the bus */
    void (*reset)(simdev *d);                      /* power-on defaults */
    int (*line)(const simdev *d, int64_t now_ns);  /* INT1 level; NULL: no line */
    int64_t (*next_edge)(const simdev *d, int64_t now_ns); /* <0: none */
    void (*overflow)(simdev *d);                   /* fill the FIFO past capacity */
    uint8_t (*peek)(const simdev *d, uint8_t reg);
    uint64_t edges;
    uint64_t samples;
};

/* Board services for the devices. */
int64_t sim_now(const simimu *s);
/* The IMU's own clock against the simulated (true) one: 1 + error (simimu_set_clock_error). */
double sim_clock_scale(const simimu *s);
/* The source's sample at t (held/last on end or error). */
void sim_input(simimu *s, double t, orient_sim_input *out);
simdev *sim_find(simimu *s, uint8_t addr); /* visible or not */

/* Sample clock: ticks k = 1, 2, ... at anchor + k * period (the first one period after start). */
typedef struct {
    bool on;
    double period_ns;
    int64_t anchor;
    uint64_t k;
} sim_ticker;
void sim_ticker_start(sim_ticker *t, int64_t now, double hz);
void sim_ticker_stop(sim_ticker *t);
int64_t sim_ticker_next(const sim_ticker *t);  /* time of the next tick (on only) */
/* Skip ahead so that at most SIM_MAX_CATCHUP ticks remain up to now. */
void sim_ticker_catchup(sim_ticker *t, int64_t now);
/* Next tick time, INT64_MAX when off. */
int64_t sim_ticker_due(const sim_ticker *t);

/* First-order low-pass per axis; fc <= 0 or >= fs: pass-through. */
typedef struct {
    bool init;
    double y[3];
} sim_lpf;
void sim_lpf_step(sim_lpf *f, const double x[3], double fc, double fs, double out[3]);

/* A vector as doubles (the models compute in double). */
static inline void sim_vec(orient_vec3 v, double out[3]) {
    out[0] = (double)v.x;
    out[1] = (double)v.y;
    out[2] = (double)v.z;
}

/* value / per_lsb, rounded to nearest, saturated to [lo, hi]. */
int16_t sim_counts(double value, double per_lsb, int32_t lo, int32_t hi);
static inline void sim_put_be(uint8_t *p, int16_t v) {
    p[0] = (uint8_t)((uint16_t)v >> 8);
    p[1] = (uint8_t)((uint16_t)v & 0xFF);
}
static inline void sim_put_le(uint8_t *p, int16_t v) {
    p[0] = (uint8_t)((uint16_t)v & 0xFF);
    p[1] = (uint8_t)((uint16_t)v >> 8);
}
/* A pulse of width_ns started at start (start < 0: never): high now? */
static inline bool sim_pulse_high(int64_t start, int64_t width_ns, int64_t now) {
    return start >= 0 && now >= start && now - start < width_ns;
}

/* Byte FIFO (ring). */
typedef struct {
    uint8_t *buf;
    size_t cap, head, len;
} sim_fifo;
void sim_fifo_clear(sim_fifo *f);
/* Push n bytes; overwrite: drop the oldest to make room, else drop what does not fit.
 * Returns the number of bytes lost. */
size_t sim_fifo_push(sim_fifo *f, const uint8_t *p, size_t n, bool overwrite);
/* Drop the oldest n bytes. */
void sim_fifo_drop(sim_fifo *f, size_t n);
/* Pop one byte; empty: returns false. */
bool sim_fifo_pop(sim_fifo *f, uint8_t *b);

/* Device constructors (sim_*.c). variant: MPU 6050 / 6500 / 9250. */
simdev *sim_mpu_create(simimu *board, uint8_t addr, int variant);
simdev *sim_ak8963_create(simimu *board, simdev *mpu);
simdev *sim_lsm6dso_create(simimu *board, uint8_t addr);
simdev *sim_lis3mdl_create(simimu *board, uint8_t addr);
simdev *sim_qmc5883l_create(simimu *board, uint8_t addr);
simdev *sim_icm42688_create(simimu *board, uint8_t addr);
/* The MPU's bypass state, for the AK8963 behind it. */
bool sim_mpu_bypass(const simdev *mpu);

#endif
