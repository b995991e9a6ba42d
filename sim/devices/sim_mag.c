/* SPDX-License-Identifier: MIT */
/*
 * sim_mag.c - simulated external magnetometers.
 *
 * LIS3MDL (firmware/drivers/lis3mdl.h; DS10530 sec. 7): WHO_AM_I 0x3D; defaults CTRL_REG1 0x10,
 * CTRL_REG3 0x03 (power-down); rate from DO (0.625..80 Hz) or FAST_ODR by OM (1000/560/300/155 Hz);
 * FS +-4/8/12/16 gauss = 6842/3421/2281/1711 LSB/gauss; MD continuous / single / power-down; STATUS_REG
 * ZYXDA and ZYXOR (overrun, with the per-axis bits), both cleared by reading the output registers;
 * little-endian unless CTRL_REG4.BLE; I2C auto-increment only with bit 7 of the register address set;
 * CTRL_REG2 SOFT_RST.
 *
 * QMC5883L (firmware/drivers/qmc5883l.h): chip id 0xFF at 0x0D; CONTROL1 MODE (standby/continuous),
 * ODR 10/50/100/200 Hz, RNG 2 G (12000 LSB/G) / 8 G (3000 LSB/G), OSR not modelled; STATUS DRDY, DOR
 * (a reading skipped), OVL (out of range: the data registers read 0), DRDY/DOR cleared by reading a data
 * register; auto-increment with ROL_PNT wrapping 0x06 -> 0x00; CONTROL2 SOFT_RST. The SET/RESET period
 * register is stored, its effect (offset stability) not modelled.
 * Both see the field in the IMU's sensor frame (their axes taken as the IMU's).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "simdev.h"

typedef struct {
    simdev dev;
    bool qmc;
    uint8_t regs[0x34];
    sim_ticker tick;
    orient_vec3 field;
} sim_mag;

static sim_mag *G(simdev *d) { return (sim_mag *)d; }

/* ---------------- LIS3MDL ---------------- */
static const double lis_do_hz[8] = {0.625, 1.25, 2.5, 5, 10, 20, 40, 80};
static const double lis_fast_hz[4] = {1000, 560, 300, 155};
static const double lis_lsb[4] = {6842, 3421, 2281, 1711};

static void lis_restart(sim_mag *g) {
    int md = g->regs[0x22] & 3;
    double hz = (g->regs[0x20] & 0x02) ? lis_fast_hz[(g->regs[0x20] >> 5) & 3] : lis_do_hz[(g->regs[0x20] >> 2) & 7];
    if (md == 0 || md == 1)
        sim_ticker_start(&g->tick, sim_now(g->dev.board), hz);
    else
        sim_ticker_stop(&g->tick);
}

static void lis_reset(simdev *d) {
    sim_mag *g = G(d);
    memset(g->regs, 0, sizeof g->regs);
    g->regs[0x0F] = 0x3D;
    g->regs[0x20] = 0x10;
    g->regs[0x22] = 0x03;
    lis_restart(g);
}

static void mag_measure_common(sim_mag *g, int64_t t) {
    orient_sim_input in;
    sim_input(g->dev.board, (double)t * 1e-9, &in);
    if (in.has_mag) g->field = in.mag;
    g->dev.samples++;
}

static void lis_measure(sim_mag *g, int64_t t) {
    mag_measure_common(g, t);
    double lsb = lis_lsb[(g->regs[0x21] >> 5) & 3];
    double h[3];
    sim_vec(g->field, h);
    bool be = (g->regs[0x23] & 0x02) != 0;
    for (int i = 0; i < 3; i++) {
        int16_t c = sim_counts(h[i] / 100.0, 1.0 / lsb, -32768, 32767);
        if (be)
            sim_put_be(g->regs + 0x28 + 2 * i, c);
        else
            sim_put_le(g->regs + 0x28 + 2 * i, c);
    }
    if (g->regs[0x27] & 0x08) g->regs[0x27] |= 0xF0; /* unread data overwritten: ZYXOR, ZOR, YOR, XOR */
    g->regs[0x27] |= 0x0F;
    if ((g->regs[0x22] & 3) == 1) { /* single conversion, then idle */
        g->regs[0x22] |= 0x03;
        sim_ticker_stop(&g->tick);
    }
}

static void lis_read(simdev *d, uint8_t reg, uint8_t *buf, size_t len) {
    sim_mag *g = G(d);
    bool inc = (reg & 0x80) != 0;
    uint8_t r = (uint8_t)(reg & 0x7F);
    for (size_t i = 0; i < len; i++) {
        buf[i] = r < sizeof g->regs ? g->regs[r] : 0;
        if (r >= 0x28 && r <= 0x2D) g->regs[0x27] = 0;
        if (inc) r = (uint8_t)((r + 1) & 0x7F);
    }
}

static void lis_write(simdev *d, uint8_t reg, const uint8_t *buf, size_t len) {
    sim_mag *g = G(d);
    bool inc = (reg & 0x80) != 0;
    uint8_t r = (uint8_t)(reg & 0x7F);
    for (size_t i = 0; i < len; i++) {
        uint8_t v = buf[i];
        if (r >= 0x20 && r <= 0x24) {
            if (r == 0x21 && (v & 0x04)) { /* SOFT_RST */
                lis_reset(d);
                return;
            }
            g->regs[r] = r == 0x21 ? (uint8_t)(v & 0x60) : v;
            if (r == 0x20 || r == 0x22) lis_restart(g);
        } else if (r >= 0x30 && r <= 0x33) {
            g->regs[r] = v;
        }
        if (inc) r = (uint8_t)((r + 1) & 0x7F);
    }
}

/* ---------------- QMC5883L ---------------- */
static const double qmc_hz[4] = {10, 50, 100, 200};

static void qmc_restart(sim_mag *g) {
    if ((g->regs[0x09] & 3) == 1)
        sim_ticker_start(&g->tick, sim_now(g->dev.board), qmc_hz[(g->regs[0x09] >> 2) & 3]);
    else
        sim_ticker_stop(&g->tick);
}

static void qmc_reset(simdev *d) {
    sim_mag *g = G(d);
    memset(g->regs, 0, sizeof g->regs);
    g->regs[0x0D] = 0xFF;
    qmc_restart(g);
}

static void qmc_measure(sim_mag *g, int64_t t) {
    mag_measure_common(g, t);
    double lsb = ((g->regs[0x09] >> 4) & 3) == 1 ? 3000 : 12000;
    double h[3];
    sim_vec(g->field, h);
    bool ovl = false;
    int16_t c[3];
    for (int i = 0; i < 3; i++) {
        double v = h[i] / 100.0 * lsb;
        if (v > 32767 || v < -32768) ovl = true;
        c[i] = sim_counts(v, 1.0, -32768, 32767);
    }
    for (int i = 0; i < 3; i++) sim_put_le(g->regs + 2 * i, ovl ? 0 : c[i]);
    uint8_t st = g->regs[0x06];
    g->regs[0x06] = (uint8_t)(0x01 | (ovl ? 0x02 : 0) | ((st & 0x01) ? 0x04 : (st & 0x04)));
}

static void qmc_read(simdev *d, uint8_t reg, uint8_t *buf, size_t len) {
    sim_mag *g = G(d);
    bool rol = (g->regs[0x0A] & 0x40) != 0;
    uint8_t r = reg;
    for (size_t i = 0; i < len; i++) {
        buf[i] = r < 0x0E ? g->regs[r] : 0;
        if (r <= 0x05) g->regs[0x06] &= (uint8_t)~0x05; /* DRDY, DOR */
        r = (rol && r == 0x06) ? 0 : (uint8_t)(r + 1);
    }
}

static void qmc_write(simdev *d, uint8_t reg, const uint8_t *buf, size_t len) {
    sim_mag *g = G(d);
    for (size_t i = 0; i < len; i++) {
        uint8_t r = (uint8_t)(reg + i), v = buf[i];
        if (r == 0x0A && (v & 0x80)) {
            qmc_reset(d);
            return;
        }
        if (r >= 0x09 && r <= 0x0B) {
            g->regs[r] = v;
            if (r == 0x09) qmc_restart(g);
        }
    }
}

/* ---------------- common ---------------- */
static void mag_advance(simdev *d, int64_t now) {
    sim_mag *g = G(d);
    if (!g->tick.on) return;
    for (int64_t t = sim_ticker_next(&g->tick); g->tick.on && t <= now; t = sim_ticker_next(&g->tick)) {
        g->tick.k++;
        if (g->qmc)
            qmc_measure(g, t);
        else
            lis_measure(g, t);
    }
}

static uint8_t mag_peek(const simdev *d, uint8_t reg) {
    const sim_mag *g = (const sim_mag *)d;
    return reg < sizeof g->regs ? g->regs[reg] : 0;
}

static int64_t dev_next_tick(const simdev *d) {
    return sim_ticker_due(&((const sim_mag *)d)->tick);
}

static void dev_catchup(simdev *d, int64_t now) {
    sim_ticker_catchup(&((sim_mag *)d)->tick, now);
}

static simdev *mag_create(simimu *board, uint8_t addr, bool qmc) {
    sim_mag *g = calloc(1, sizeof *g);
    if (!g) return NULL;
    g->qmc = qmc;
    g->dev.addr = addr;
    g->dev.whoami_reg = 0xFF;
    g->dev.board = board;
    g->dev.read = qmc ? qmc_read : lis_read;
    g->dev.write = qmc ? qmc_write : lis_write;
    g->dev.next_tick = dev_next_tick;
    g->dev.catchup = dev_catchup;
    g->dev.advance = mag_advance;
    g->dev.reset = qmc ? qmc_reset : lis_reset;
    g->dev.peek = mag_peek;
    g->dev.reset(&g->dev);
    return &g->dev;
}

simdev *sim_lis3mdl_create(simimu *board, uint8_t addr) { return mag_create(board, addr, false); }
simdev *sim_qmc5883l_create(simimu *board, uint8_t addr) { return mag_create(board, addr, true); }
