/* SPDX-License-Identifier: MIT */
/*
 * sim_mpu.c - simulated MPU-6050 / MPU-6500 / MPU-9250 (registers: firmware/drivers/mpu6xxx.h; RM-6050
 * rev 4.2, RM-9250 rev 1.6). Models: power-on defaults (PWR_MGMT_1 0x40 on the 6050, 0x01 on 6500/9250),
 * DEVICE_RESET (busy 1 ms), SLEEP, sample rate = internal rate / (1 + SMPLRT_DIV) with the internal rate
 * 8 kHz for DLPF_CFG 0/7 else 1 kHz, the DLPF bandwidth tables, FS ranges, big-endian data registers,
 * FIFO with FIFO_EN selection in register order (accel, temp, gyro x/y/z), FIFO_RESET, 1024/512-byte
 * capacity, overflow: the 6500/9250 with CONFIG.FIFO_MODE = 1 drop new bytes, else the oldest bytes are
 * overwritten; INT_STATUS DATA_RDY/FIFO_OFLOW cleared by reading it (or by any read with INT_RD_CLEAR),
 * INT pin 50 us pulse or latched (LATCH_INT_EN), active low with INT_LEVEL; I2C bypass for the AK8963.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "simdev.h"

#define R_SMPLRT_DIV 0x19
#define R_CONFIG 0x1A
#define R_GYRO_CONFIG 0x1B
#define R_ACCEL_CONFIG 0x1C
#define R_ACCEL_CONFIG2 0x1D
#define R_FIFO_EN 0x23
#define R_INT_PIN_CFG 0x37
#define R_INT_ENABLE 0x38
#define R_INT_STATUS 0x3A
#define R_ACCEL_XOUT_H 0x3B
#define R_GYRO_ZOUT_L 0x48
#define R_SIGNAL_PATH_RESET 0x68
#define R_USER_CTRL 0x6A
#define R_PWR_MGMT_1 0x6B
#define R_FIFO_COUNTH 0x72
#define R_FIFO_COUNTL 0x73
#define R_FIFO_R_W 0x74
#define R_WHO_AM_I 0x75

typedef struct {
    simdev dev;
    int variant; /* 6050, 6500, 9250 */
    uint8_t regs[128];
    uint8_t fifo_mem[1024];
    sim_fifo fifo;
    sim_ticker tick;
    sim_lpf lpf_g, lpf_a;
    int64_t reset_until;
    int64_t pulse;
    bool latched;
    uint8_t last_record[14];
    size_t last_record_len;
} sim_mpu;

static const double gyro_lsb[4] = {131.0, 65.5, 32.8, 16.4};         /* LSB/(deg/s), RM reg 27 */
static const double accel_lsb[4] = {16384.0, 8192.0, 4096.0, 2048.0}; /* LSB/g, RM reg 28 */
/* DLPF bandwidths (Hz) by DLPF_CFG 0..7; 0 = unfiltered here. RM-6050 reg 26, RM-9250 regs 26 and 29. */
static const double bw6050_g[8] = {256, 188, 98, 42, 20, 10, 5, 0};
static const double bw6050_a[8] = {260, 184, 94, 44, 21, 10, 5, 0};
static const double bw9250_g[8] = {250, 184, 92, 41, 20, 10, 5, 3600};
static const double bw9250_a[8] = {218.1, 218.1, 99, 44.8, 21.2, 10.2, 5.05, 420};

static void restart(sim_mpu *m);
static sim_mpu *M(simdev *d) { return (sim_mpu *)d; }
static const sim_mpu *CM(const simdev *d) { return (const sim_mpu *)d; }

static uint8_t whoami(int variant) { return variant == 6050 ? 0x68 : variant == 6500 ? 0x70 : 0x71; }

static void mpu_reset(simdev *d) {
    sim_mpu *m = M(d);
    memset(m->regs, 0, sizeof m->regs);
    m->regs[R_PWR_MGMT_1] = m->variant == 6050 ? 0x40 : 0x01;
    m->regs[R_WHO_AM_I] = whoami(m->variant);
    sim_fifo_clear(&m->fifo);
    m->fifo.cap = m->variant == 6050 ? 1024 : 512;
    m->lpf_g.init = m->lpf_a.init = false;
    m->latched = false;
    m->pulse = -1;
    m->last_record_len = 0;
    restart(m);
}

static double rate_hz(const sim_mpu *m) {
    int dlpf = m->regs[R_CONFIG] & 7;
    double internal = (dlpf == 0 || dlpf == 7) ? 8000.0 : 1000.0;
    return internal / (1.0 + m->regs[R_SMPLRT_DIV]);
}

/* Sampling restarts (from now, or from the end of a reset) whenever the rate or power state changes. */
static void restart(sim_mpu *m) {
    int64_t now = sim_now(m->dev.board);
    if (!(m->regs[R_PWR_MGMT_1] & 0x40)) {
        int64_t start = now > m->reset_until ? now : m->reset_until;
        sim_ticker_start(&m->tick, start, rate_hz(m) * sim_clock_scale(m->dev.board));
    } else {
        sim_ticker_stop(&m->tick);
    }
}

static void raise_events(sim_mpu *m, uint8_t bits, int64_t t) {
    m->regs[R_INT_STATUS] |= bits;
    if (!(bits & m->regs[R_INT_ENABLE])) return;
    bool was = m->latched || sim_pulse_high(m->pulse, 50000, t);
    if (m->regs[R_INT_PIN_CFG] & 0x20)
        m->latched = true;
    else
        m->pulse = t; /* 50 us pulse (RM reg 55, LATCH_INT_EN = 0) */
    if (!was) m->dev.edges++;
}

static void fifo_write(sim_mpu *m, const uint8_t *rec, size_t n, int64_t t) {
    bool stop = m->variant != 6050 && (m->regs[R_CONFIG] & 0x40);
    if (sim_fifo_push(&m->fifo, rec, n, !stop) > 0) raise_events(m, 0x10, t);
}

static void build_record(sim_mpu *m) {
    /* FIFO record in register order of the enabled sources (RM reg 35) */
    uint8_t en = m->regs[R_FIFO_EN];
    size_t n = 0;
    const uint8_t *r = m->regs;
    if (en & 0x08) { memcpy(m->last_record + n, r + 0x3B, 6); n += 6; }
    if (en & 0x80) { memcpy(m->last_record + n, r + 0x41, 2); n += 2; }
    if (en & 0x40) { memcpy(m->last_record + n, r + 0x43, 2); n += 2; }
    if (en & 0x20) { memcpy(m->last_record + n, r + 0x45, 2); n += 2; }
    if (en & 0x10) { memcpy(m->last_record + n, r + 0x47, 2); n += 2; }
    m->last_record_len = n;
}

static void sample(sim_mpu *m, int64_t tns) {
    orient_sim_input in;
    double t = (double)tns * 1e-9, fs = rate_hz(m);
    sim_input(m->dev.board, t, &in);
    int dlpf = m->regs[R_CONFIG] & 7;
    double fcg = m->variant == 6050 ? bw6050_g[dlpf] : bw9250_g[dlpf];
    double fca = m->variant == 6050 ? bw6050_a[dlpf] : bw9250_a[m->regs[R_ACCEL_CONFIG2] & 7];
    if (m->variant != 6050 && (m->regs[R_ACCEL_CONFIG2] & 0x08)) fca = 0; /* ACCEL_FCHOICE_B: bypass */
    double g[3], a[3], gf[3], af[3];
    sim_vec(in.gyr, g);
    sim_vec(in.acc, a);
    sim_lpf_step(&m->lpf_g, g, fcg, fs, gf);
    sim_lpf_step(&m->lpf_a, a, fca, fs, af);
    double glsb = gyro_lsb[(m->regs[R_GYRO_CONFIG] >> 3) & 3], alsb = accel_lsb[(m->regs[R_ACCEL_CONFIG] >> 3) & 3];
    for (int i = 0; i < 3; i++) {
        sim_put_be(m->regs + 0x3B + 2 * i, sim_counts(af[i] / SIM_G, 1.0 / alsb, -32768, 32767));
        sim_put_be(m->regs + 0x43 + 2 * i, sim_counts(gf[i] * 180.0 / SIM_PI, 1.0 / glsb, -32768, 32767));
    }
    double traw = m->variant == 6050 ? (in.temp_c - 36.53) * 340.0 : (in.temp_c - 21.0) * 333.87;
    sim_put_be(m->regs + 0x41, sim_counts(traw, 1.0, -32768, 32767));
    m->dev.samples++;
    build_record(m);
    if ((m->regs[R_USER_CTRL] & 0x40) && m->last_record_len > 0) fifo_write(m, m->last_record, m->last_record_len, tns);
    raise_events(m, 0x01, tns);
}

static void mpu_advance(simdev *d, int64_t now) {
    sim_mpu *m = M(d);
    if (!m->tick.on) return;
    for (int64_t t = sim_ticker_next(&m->tick); t <= now; t = sim_ticker_next(&m->tick)) {
        m->tick.k++;
        sample(m, t);
    }
}

static void mpu_read(simdev *d, uint8_t reg, uint8_t *buf, size_t len) {
    sim_mpu *m = M(d);
    int64_t now = sim_now(d->board);
    bool any_clear = (m->regs[R_INT_PIN_CFG] & 0x10) != 0;
    for (size_t i = 0; i < len; i++) {
        uint8_t r = (uint8_t)(reg & 0x7F), v;
        if (r == R_FIFO_R_W) {
            if (!sim_fifo_pop(&m->fifo, &v)) v = 0xFF;
        } else if (r == R_FIFO_COUNTH) {
            v = (uint8_t)(m->fifo.len >> 8);
        } else if (r == R_FIFO_COUNTL) {
            v = (uint8_t)(m->fifo.len & 0xFF);
        } else if (r == R_PWR_MGMT_1) {
            v = (uint8_t)(m->regs[r] | (now < m->reset_until ? 0x80 : 0));
        } else {
            v = m->regs[r];
            if (r == R_INT_STATUS) {
                m->regs[R_INT_STATUS] = 0;
                m->latched = false;
            }
        }
        buf[i] = v;
        if (r != R_FIFO_R_W) reg = (uint8_t)((r + 1) & 0x7F); /* the FIFO port does not advance */
    }
    if (any_clear && len > 0) { /* INT_RD_CLEAR: any read clears the status */
        m->regs[R_INT_STATUS] = 0;
        m->latched = false;
    }
}

static void mpu_write(simdev *d, uint8_t reg, const uint8_t *buf, size_t len) {
    sim_mpu *m = M(d);
    int64_t now = sim_now(d->board);
    for (size_t i = 0; i < len; i++) {
        uint8_t r = (uint8_t)((reg + i) & 0x7F), v = buf[i];
        bool ro = r == R_INT_STATUS || (r >= R_ACCEL_XOUT_H && r <= 0x60) || r == R_FIFO_COUNTH ||
                  r == R_FIFO_COUNTL || r == R_WHO_AM_I;
        if (ro) continue;
        switch (r) {
        case R_PWR_MGMT_1:
            if (v & 0x80) { /* DEVICE_RESET: registers to defaults, busy for 1 ms */
                m->reset_until = now + 1000000;
                mpu_reset(d);
                return;
            }
            m->regs[r] = v;
            restart(m);
            break;
        case R_USER_CTRL:
            if (v & 0x04) sim_fifo_clear(&m->fifo); /* FIFO_RESET, self-clearing */
            if (v & 0x01) memset(m->regs + R_ACCEL_XOUT_H, 0, 14); /* SIG_COND_RESET */
            m->regs[r] = (uint8_t)(v & ~0x05);
            break;
        case R_FIFO_R_W: (void)sim_fifo_push(&m->fifo, &v, 1, false); break;
        case R_SIGNAL_PATH_RESET: break; /* self-clearing, data paths only */
        case R_SMPLRT_DIV:
        case R_CONFIG:
            m->regs[r] = v;
            restart(m);
            break;
        default: m->regs[r] = v; break;
        }
    }
}

static int mpu_line(const simdev *d, int64_t now) {
    const sim_mpu *m = CM(d);
    bool asserted = m->latched || sim_pulse_high(m->pulse, 50000, now);
    bool active_low = (m->regs[R_INT_PIN_CFG] & 0x80) != 0;
    return asserted != active_low;
}

static int64_t mpu_next_edge(const simdev *d, int64_t now) {
    const sim_mpu *m = CM(d);
    (void)now;
    if (!m->tick.on || !(m->regs[R_INT_ENABLE] & 0x01)) return -1;
    return sim_ticker_next(&m->tick);
}

static void mpu_overflow(simdev *d) {
    sim_mpu *m = M(d);
    int64_t now = sim_now(d->board);
    if (!(m->regs[R_USER_CTRL] & 0x40)) return;
    if (m->last_record_len == 0) build_record(m);
    if (m->last_record_len == 0) return;
    for (size_t i = 0; i <= m->fifo.cap / m->last_record_len + 1; i++)
        fifo_write(m, m->last_record, m->last_record_len, now);
}

static uint8_t mpu_peek(const simdev *d, uint8_t reg) { return CM(d)->regs[reg & 0x7F]; }

bool sim_mpu_bypass(const simdev *mpu) {
    const sim_mpu *m = CM(mpu);
    return (m->regs[R_INT_PIN_CFG] & 0x02) && !(m->regs[R_USER_CTRL] & 0x20);
}

static int64_t dev_next_tick(const simdev *d) {
    return sim_ticker_due(&((const sim_mpu *)d)->tick);
}

static void dev_catchup(simdev *d, int64_t now) {
    sim_ticker_catchup(&((sim_mpu *)d)->tick, now);
}

simdev *sim_mpu_create(simimu *board, uint8_t addr, int variant) {
    sim_mpu *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->variant = variant;
    m->fifo.buf = m->fifo_mem;
    m->dev.addr = addr;
    m->dev.whoami_reg = R_WHO_AM_I;
    m->dev.board = board;
    m->dev.read = mpu_read;
    m->dev.write = mpu_write;
    m->dev.next_tick = dev_next_tick;
    m->dev.catchup = dev_catchup;
    m->dev.advance = mpu_advance;
    m->dev.reset = mpu_reset;
    m->dev.line = mpu_line;
    m->dev.next_edge = mpu_next_edge;
    m->dev.overflow = mpu_overflow;
    m->dev.peek = mpu_peek;
    m->reset_until = 0;
    mpu_reset(&m->dev); /* 6500/9250 power up awake (PWR_MGMT_1 = 0x01), sampling at the default rate */
    return &m->dev;
}
