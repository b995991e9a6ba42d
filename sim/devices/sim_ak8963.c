/* SPDX-License-Identifier: MIT */
/*
 * sim_ak8963.c - simulated AK8963 (registers: firmware/drivers/ak8963.h; AK8963 datasheet 8.3), on the bus
 * only while the MPU-9250's I2C bypass is on. Models: WIA 0x48, CNTL1 modes (power-down, single,
 * continuous 1 = 8 Hz, continuous 2 = 100 Hz, fuse-ROM access), 14/16-bit output (0.6 / 0.15 uT per LSB),
 * fuse-ROM sensitivity adjustment ASA (the sensor's own sensitivity is 1/adj of nominal, which the
 * driver's Hadj = H * adj undoes), ST1 DRDY/DOR, ST2 HOFL (|x|+|y|+|z| >= 4912 uT) and BITM, DRDY and
 * DOR cleared by reading ST2 or a data register, CNTL2 soft reset, little-endian data, and the axes:
 * AK x/y/z = MPU y/x/-z (MPU-9250 PS 9.1).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "simdev.h"

typedef struct {
    simdev dev;
    simdev *mpu;
    uint8_t regs[0x13];
    uint8_t asa[3];
    orient_vec3 field; /* last field seen, MPU frame */
    bool have_field;
    sim_ticker tick;
} sim_ak;

static sim_ak *A(simdev *d) { return (sim_ak *)d; }

static void ak_reset(simdev *d) {
    sim_ak *a = A(d);
    memset(a->regs, 0, sizeof a->regs);
    a->regs[0x00] = 0x48; /* WIA */
    a->regs[0x01] = 0x9A; /* INFO (device information, value not specified for use) */
    sim_ticker_stop(&a->tick);
}

static void measure(sim_ak *a, int64_t t) {
    orient_sim_input in;
    sim_input(a->dev.board, (double)t * 1e-9, &in);
    if (in.has_mag) {
        a->field = in.mag;
        a->have_field = true;
    }
    double h[3] = {(double)a->field.y, (double)a->field.x, -(double)a->field.z}; /* MPU -> AK axes */
    bool bit16 = (a->regs[0x0A] & 0x10) != 0;
    double per = bit16 ? 0.15 : 0.6;
    int32_t lim = bit16 ? 32760 : 8190; /* output range, datasheet HXL..HZH description */
    for (int i = 0; i < 3; i++) {
        double adj = ((double)a->asa[i] - 128.0) * 0.5 / 128.0 + 1.0;
        sim_put_le(a->regs + 0x03 + 2 * i, sim_counts(h[i] / adj, per, -lim, lim));
    }
    bool hofl = fabs(h[0]) + fabs(h[1]) + fabs(h[2]) >= 4912.0;
    a->regs[0x09] = (uint8_t)((hofl ? 0x08 : 0) | (bit16 ? 0x10 : 0));
    if (a->regs[0x02] & 0x01) a->regs[0x02] |= 0x02; /* previous reading never read: DOR */
    a->regs[0x02] |= 0x01;
    a->dev.samples++;
}

static void ak_advance(simdev *d, int64_t now) {
    sim_ak *a = A(d);
    if (!a->tick.on) return;
    for (int64_t t = sim_ticker_next(&a->tick); t <= now; t = sim_ticker_next(&a->tick)) {
        a->tick.k++;
        measure(a, t);
        if ((a->regs[0x0A] & 0x0F) == 0x01) { /* single measurement: back to power-down */
            a->regs[0x0A] &= 0xF0;
            sim_ticker_stop(&a->tick);
            break;
        }
    }
}

static void ak_read(simdev *d, uint8_t reg, uint8_t *buf, size_t len) {
    sim_ak *a = A(d);
    bool fuse = (a->regs[0x0A] & 0x0F) == 0x0F;
    for (size_t i = 0; i < len; i++) {
        uint8_t r = (uint8_t)(reg + i), v = 0;
        if (r >= 0x10 && r <= 0x12)
            v = fuse ? a->asa[r - 0x10] : 0;
        else if (r < sizeof a->regs)
            v = a->regs[r];
        buf[i] = v;
        if ((r >= 0x03 && r <= 0x09)) a->regs[0x02] &= (uint8_t)~0x03; /* data or ST2 read: DRDY, DOR clear */
    }
}

static void ak_write(simdev *d, uint8_t reg, const uint8_t *buf, size_t len) {
    sim_ak *a = A(d);
    for (size_t i = 0; i < len; i++) {
        uint8_t r = (uint8_t)(reg + i), v = buf[i];
        if (r == 0x0B) {
            if (v & 0x01) ak_reset(d);
        } else if (r == 0x0A) {
            a->regs[r] = (uint8_t)(v & 0x1F);
            int64_t now = sim_now(d->board);
            switch (v & 0x0F) {
            case 0x01: sim_ticker_start(&a->tick, now, 1.0 / 7.2e-3); break; /* single: ~7.2 ms */
            case 0x02: sim_ticker_start(&a->tick, now, 8.0); break;
            case 0x06: sim_ticker_start(&a->tick, now, 100.0); break;
            default: sim_ticker_stop(&a->tick); break;
            }
        } else if (r == 0x0C) {
            a->regs[r] = v; /* ASTC */
        }
    }
}

static bool ak_visible(const simdev *d) { return sim_mpu_bypass(((const sim_ak *)d)->mpu); }
static uint8_t ak_peek(const simdev *d, uint8_t reg) {
    const sim_ak *a = (const sim_ak *)d;
    return reg < sizeof a->regs ? a->regs[reg] : 0;
}

static int64_t dev_next_tick(const simdev *d) {
    return sim_ticker_due(&((const sim_ak *)d)->tick);
}

static void dev_catchup(simdev *d, int64_t now) {
    sim_ticker_catchup(&((sim_ak *)d)->tick, now);
}

simdev *sim_ak8963_create(simimu *board, simdev *mpu) {
    sim_ak *a = calloc(1, sizeof *a);
    if (!a) return NULL;
    a->mpu = mpu;
    a->asa[0] = 0xB0; /* a realistic fuse ROM: +18.75 %, +20.3 %, +14.5 % */
    a->asa[1] = 0xB4;
    a->asa[2] = 0xA5;
    a->dev.addr = 0x0C;
    a->dev.whoami_reg = 0xFF;
    a->dev.board = board;
    a->dev.read = ak_read;
    a->dev.write = ak_write;
    a->dev.next_tick = dev_next_tick;
    a->dev.catchup = dev_catchup;
    a->dev.advance = ak_advance;
    a->dev.visible = ak_visible;
    a->dev.reset = ak_reset;
    a->dev.peek = ak_peek;
    ak_reset(&a->dev);
    return &a->dev;
}
