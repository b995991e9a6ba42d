/* SPDX-License-Identifier: MIT */
/* mpu6xxx.c - MPU-6050/6500/9250 driver (register sources: mpu6xxx.h). */
#include "orient/mpu6xxx.h"

#include <math.h>
#include "drv_util.h"

enum { V6050 = 1, V6500 = 2, V9250 = 3 };

/* Gyro full scale (FS_SEL 0..3) and sensitivity, RM-6050 reg 27 / PS-9250 table 1: 131, 65.5, 32.8, 16.4 LSB/(deg/s). */
static const orient_real gyro_ranges[4] = {250, 500, 1000, 2000};
static const orient_real gyro_lsb[4] = {ORIENT_R(131.0), ORIENT_R(65.5), ORIENT_R(32.8), ORIENT_R(16.4)};
/* Accel full scale (AFS_SEL 0..3), RM-6050 reg 28 / PS-9250 table 2: 16384, 8192, 4096, 2048 LSB/g. */
static const orient_real accel_ranges[4] = {2, 4, 8, 16};
static const orient_real accel_lsb[4] = {16384, 8192, 4096, 2048};
/* Gyro bandwidth (Hz) for DLPF_CFG 1..6, where the internal rate is 1 kHz: RM-6050 reg 26 (188..5 Hz),
 * RM-9250 reg 26 (184..5 Hz). Index 0 here is DLPF_CFG 1. */
static const orient_real dlpf_6050[6] = {188, 98, 42, 20, 10, 5};
static const orient_real dlpf_9250[6] = {184, 92, 41, 20, 10, 5};
#define MPU_INTERNAL_RATE_HZ 1000  /* gyro output rate with 0 < DLPF_CFG < 7 (RM reg 25) */

static int whoami_variant(uint8_t w) {
    switch (w) {
    case MPU_WHOAMI_6050: return V6050;
    case MPU_WHOAMI_6500: return V6500;
    case MPU_WHOAMI_9250:
    case MPU_WHOAMI_9255: return V9250;
    default: return 0;
    }
}

static bool part_accepts(orient_imu_part part, int v) {
    switch (part) {
    case ORIENT_IMU_MPU6050: return v == V6050;
    case ORIENT_IMU_MPU6500: return v == V6500 || v == V9250; /* a 9250 is a 6500 die plus an AK8963 */
    case ORIENT_IMU_MPU9250: return v == V9250;
    default: return false;
    }
}

static int fifo_reset(orient_imu *imu) {
    /* RM reg 106: FIFO_RESET takes effect while USER_CTRL.FIFO_EN is 0; then enable again. */
    uint8_t a = imu->fixed.addr;
    int rc = orient_drv_write(imu, a, MPU_REG_USER_CTRL, 0);
    if (rc == ORIENT_OK) rc = orient_drv_write(imu, a, MPU_REG_USER_CTRL, MPU_USER_FIFO_RESET);
    if (rc == ORIENT_OK) rc = orient_drv_write(imu, a, MPU_REG_USER_CTRL, MPU_USER_FIFO_EN);
    return rc;
}

int orient_mpu6xxx_open(orient_imu *imu) {
    orient_imu_fixed *f = &imu->fixed;
    const orient_imu_config *c = &f->cfg;
    uint8_t a = f->addr, w = 0;
    int rc = orient_drv_read(imu, a, MPU_REG_WHO_AM_I, &w, 1);
    if (rc != ORIENT_OK) return rc;
    f->whoami = w;
    int v = whoami_variant(w);
    if (!part_accepts(f->part, v)) return ORIENT_ENODEV;
    f->variant = (uint8_t)v;

    /* RM reg 107: DEVICE_RESET restores every register to its default; InvenSense's reset sequence waits
     * 100 ms, and the bit clears itself when the reset is done. */
    if ((rc = orient_drv_write(imu, a, MPU_REG_PWR_MGMT_1, MPU_PWR1_DEVICE_RESET)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 100000);
    if ((rc = orient_drv_poll(imu, a, MPU_REG_PWR_MGMT_1, MPU_PWR1_DEVICE_RESET, 0, 10, 10000)) != ORIENT_OK)
        return rc;
    /* Wake (SLEEP = 0) on the PLL clock, recommended over the internal oscillator (RM-6050 reg 107). */
    if ((rc = orient_drv_write_verify(imu, a, MPU_REG_PWR_MGMT_1, MPU_PWR1_CLK_PLL, 0xFF)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 10000);
    if ((rc = orient_drv_write_verify(imu, a, MPU_REG_PWR_MGMT_2, 0x00, 0xFF)) != ORIENT_OK) return rc;

    /* Rate: 1 kHz / (1 + SMPLRT_DIV), DIV 0..255 -> 1000 .. 3.9 Hz. */
    orient_real odr = c->odr_hz > 0 ? c->odr_hz : 100;
    double divf = floor((double)MPU_INTERNAL_RATE_HZ / (double)odr - 0.5);
    if (divf < 0) divf = 0;
    if (divf > 255) divf = 255;
    uint8_t div = (uint8_t)divf;
    f->odr_hz = (orient_real)MPU_INTERNAL_RATE_HZ / (orient_real)(1 + div);

    const orient_real *bw = v == V6050 ? dlpf_6050 : dlpf_9250;
    size_t k;
    if (c->lpf_hz > 0) {
        k = orient_drv_nearest(bw, 6, c->lpf_hz);
    } else { /* default: the widest bandwidth below Nyquist of the output rate */
        k = 5;
        for (size_t i = 0; i < 6; i++)
            if (bw[i] <= f->odr_hz / 2) {
                k = i;
                break;
            }
    }
    uint8_t dlpf = (uint8_t)(k + 1);
    f->lpf_hz = bw[k];

    size_t gi = orient_drv_at_least(gyro_ranges, 4, c->gyro_range_dps);
    size_t ai = orient_drv_at_least(accel_ranges, 4, c->accel_range_g);
    f->gyro_range_dps = gyro_ranges[gi];
    f->accel_range_g = accel_ranges[ai];
    f->gyro_scale = (orient_real)(ORIENT_DEG2RAD / (double)gyro_lsb[gi]);
    f->accel_scale = (orient_real)(ORIENT_G / (double)accel_lsb[ai]);
    if (v == V6050) { /* RM-6050 regs 65-66: T = TEMP_OUT / 340 + 36.53 */
        f->temp_scale = (orient_real)(1.0 / 340.0);
        f->temp_offset = ORIENT_R(36.53);
    } else {          /* RM-9250 regs 65-66: T = TEMP_OUT / 333.87 + 21 (RoomTemp_Offset 0) */
        f->temp_scale = (orient_real)(1.0 / 333.87);
        f->temp_offset = ORIENT_R(21.0);
    }

    /* FIFO_MODE = 1 (6500/9250): a full FIFO keeps its records whole instead of overwriting the oldest
     * bytes; the 6050 has no such bit and overwrites (its records then lose alignment). */
    uint8_t config = (uint8_t)(dlpf | (v != V6050 ? MPU_CONFIG_FIFO_MODE : 0));
    if ((rc = orient_drv_write_verify(imu, a, MPU_REG_CONFIG, config, 0x7F)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, MPU_REG_SMPLRT_DIV, div, 0xFF)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, MPU_REG_GYRO_CONFIG, (uint8_t)(gi << 3), 0x1B)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, MPU_REG_ACCEL_CONFIG, (uint8_t)(ai << 3), 0x18)) != ORIENT_OK) return rc;
    if (v != V6050) /* A_DLPFCFG: same index as the gyro (accel 218/99/45/21/10/5 Hz, RM-9250 reg 29) */
        if ((rc = orient_drv_write_verify(imu, a, MPU_REG_ACCEL_CONFIG2, dlpf, 0x0F)) != ORIENT_OK) return rc;
    /* INT pin: active high, push-pull, 50 us pulse, status cleared by reading INT_STATUS; on a 9250 the
     * I2C bypass puts the AK8963 on the host bus (RM-9250 reg 55). */
    uint8_t pin = (uint8_t)(v == V9250 ? MPU_INT_PIN_BYPASS : 0);
    if ((rc = orient_drv_write_verify(imu, a, MPU_REG_INT_PIN_CFG, pin, 0xFE)) != ORIENT_OK) return rc;
    uint8_t ien = (uint8_t)(MPU_INT_DATA_RDY | (c->use_fifo ? MPU_INT_FIFO_OFLOW : 0));
    if ((rc = orient_drv_write_verify(imu, a, MPU_REG_INT_ENABLE, ien, 0xFF)) != ORIENT_OK) return rc;
    if (c->use_fifo) {
        if ((rc = orient_drv_write_verify(imu, a, MPU_REG_FIFO_EN, MPU_FIFO_EN_GYRO_ACCEL, 0xFF)) != ORIENT_OK)
            return rc;
        if ((rc = fifo_reset(imu)) != ORIENT_OK) return rc;
    } else {
        if ((rc = orient_drv_write_verify(imu, a, MPU_REG_FIFO_EN, 0, 0xFF)) != ORIENT_OK) return rc;
        if ((rc = orient_drv_write(imu, a, MPU_REG_USER_CTRL, 0)) != ORIENT_OK) return rc;
    }
    f->check_reg = MPU_REG_INT_ENABLE;
    f->check_val = ien;
    f->record_bytes = MPU_SAMPLE_BYTES;
    f->fifo_bytes = v == V6050 ? MPU_FIFO_BYTES_6050 : MPU_FIFO_BYTES_6500;
    f->burst = orient_drv_burst(c, MPU_SAMPLE_BYTES);
    return ORIENT_OK;
}

static void parse_record(const uint8_t *p, orient_imu_raw *r) {
    for (int i = 0; i < 3; i++) {
        r->acc[i] = orient_be16(p + 2 * i);
        r->gyr[i] = orient_be16(p + 6 + 2 * i);
    }
    r->has_mag = r->has_temp = r->has_time = false;
    r->time_us = 0;
    r->temp = 0;
}

int orient_mpu6xxx_read_raw(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n) {
    orient_imu_fixed *f = &imu->fixed;
    uint8_t a = f->addr, st = 0, buf[ORIENT_DRV_MAX_BURST];
    *n = 0;
    int rc = orient_drv_read(imu, a, MPU_REG_INT_STATUS, &st, 1);
    if (rc != ORIENT_OK) return rc;
    if (!f->cfg.use_fifo) {
        if (!(st & MPU_INT_DATA_RDY) || max == 0) return ORIENT_OK;
        if ((rc = orient_drv_read(imu, a, MPU_REG_ACCEL_XOUT_H, buf, 14)) != ORIENT_OK) return rc;
        for (int i = 0; i < 3; i++) {
            out[0].acc[i] = orient_be16(buf + 2 * i);
            out[0].gyr[i] = orient_be16(buf + 8 + 2 * i);
        }
        out[0].temp = orient_be16(buf + 6);
        out[0].has_temp = true;
        out[0].has_mag = out[0].has_time = false;
        out[0].time_us = 0;
        *n = 1;
        return ORIENT_OK;
    }
    bool overflow = (st & MPU_INT_FIFO_OFLOW) != 0;
    uint8_t cnt[2];
    if ((rc = orient_drv_read(imu, a, MPU_REG_FIFO_COUNTH, cnt, 2)) != ORIENT_OK) return rc;
    size_t count = (size_t)(((unsigned)cnt[0] << 8 | cnt[1]) & 0x1FFF);
    if (count > f->fifo_bytes) count = f->fifo_bytes;
    size_t recs = count / MPU_SAMPLE_BYTES;
    if (overflow) {
        /* 6050: overwritten bytes, record boundaries lost. 6500/9250 (FIFO_MODE = 1): whole records, but the
         * OLDEST ones, from before the FIFO filled up; returned now they would be timed as the newest, so
         * they are dropped too. The FIFO is reset below and the loss reported. */
        imu->state.stats.dropped += (uint32_t)recs;
        recs = 0;
    }
    if (recs > max) recs = max;
    size_t done = 0;
    while (done < recs) {
        size_t take = recs - done;
        size_t per = f->burst / MPU_SAMPLE_BYTES;
        if (per * MPU_SAMPLE_BYTES > sizeof buf) per = sizeof buf / MPU_SAMPLE_BYTES;
        if (take > per) take = per;
        if ((rc = orient_drv_read_once(imu, a, MPU_REG_FIFO_R_W, buf, take * MPU_SAMPLE_BYTES)) != ORIENT_OK) {
            /* Part of the burst may have been popped: realign by resetting the FIFO. */
            imu->state.stats.dropped += (uint32_t)(recs - done);
            *n = done;
            (void)fifo_reset(imu);
            return rc;
        }
        for (size_t i = 0; i < take; i++) parse_record(buf + i * MPU_SAMPLE_BYTES, &out[done + i]);
        done += take;
    }
    *n = done;
    if (overflow) {
        imu->state.stats.overflows++;
        if ((rc = fifo_reset(imu)) != ORIENT_OK) return rc;
        return ORIENT_EOVERFLOW;
    }
    return ORIENT_OK;
}
