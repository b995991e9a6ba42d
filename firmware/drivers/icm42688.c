/* SPDX-License-Identifier: MIT */
/* icm42688.c - ICM-42688-P driver (register sources: icm42688.h). */
#include "orient/icm42688.h"

#include "drv_util.h"

/* GYRO_ODR / ACCEL_ODR codes (DS-000347 GYRO_CONFIG0): 3 = 8 kHz ... 11 = 12.5 Hz, 15 = 500 Hz. */
static const orient_real odr_hz[10] = {8000, 4000, 2000, 1000, 500, 200, 100, 50, 25, ORIENT_R(12.5)};
static const uint8_t odr_code[10] = {3, 4, 5, 6, 15, 7, 8, 9, 10, 11};
/* Gyro ranges by GYRO_FS_SEL 7..0 and sensitivity (DS-000347 table 1: 16.4 LSB/dps at 2000 dps, doubling). */
static const orient_real gyro_ranges[8] = {ORIENT_R(15.625), ORIENT_R(31.25), ORIENT_R(62.5), 125, 250, 500, 1000, 2000};
static const orient_real gyro_lsb[8] = {ORIENT_R(2097.2), ORIENT_R(1048.6), ORIENT_R(524.3), 262, 131, ORIENT_R(65.5), ORIENT_R(32.8), ORIENT_R(16.4)};
/* Accel ranges by ACCEL_FS_SEL 3..0, 16384..2048 LSB/g (table 2). */
static const orient_real accel_ranges[4] = {2, 4, 8, 16};
static const orient_real accel_lsb[4] = {16384, 8192, 4096, 2048};
/* UI filter bandwidth as ODR / divisor for *_UI_FILT_BW 0..7 (GYRO_ACCEL_CONFIG0). */
static const orient_real bw_div[8] = {2, 4, 5, 8, 10, 16, 20, 40};

static int fifo_flush(orient_imu *imu) {
    int rc = orient_drv_write(imu, imu->fixed.addr, ICM42688_REG_SIGNAL_PATH_RESET, ICM42688_FIFO_FLUSH);
    orient_drv_delay(imu, 10);
    return rc;
}

int orient_icm42688_open(orient_imu *imu) {
    orient_imu_fixed *f = &imu->fixed;
    const orient_imu_config *c = &f->cfg;
    uint8_t a = f->addr, w = 0;
    int rc;
    if ((rc = orient_drv_write(imu, a, ICM42688_REG_BANK_SEL, 0)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_read(imu, a, ICM42688_REG_WHO_AM_I, &w, 1)) != ORIENT_OK) return rc;
    f->whoami = w;
    if (w != ICM42688_WHOAMI) return ORIENT_ENODEV;
    /* DEVICE_CONFIG soft reset, then wait 1 ms before any other register access. */
    if ((rc = orient_drv_write(imu, a, ICM42688_REG_DEVICE_CONFIG, 0x01)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 1000);
    if ((rc = orient_drv_poll(imu, a, ICM42688_REG_DEVICE_CONFIG, 0x01, 0, 10, 1000)) != ORIENT_OK) return rc;

    size_t oi = orient_drv_nearest(odr_hz, 10, c->odr_hz > 0 ? c->odr_hz : 100);
    f->odr_hz = odr_hz[oi];
    size_t gi = orient_drv_at_least(gyro_ranges, 8, c->gyro_range_dps);
    size_t ai = orient_drv_at_least(accel_ranges, 4, c->accel_range_g);
    f->gyro_range_dps = gyro_ranges[gi];
    f->accel_range_g = accel_ranges[ai];
    f->gyro_scale = (orient_real)(ORIENT_DEG2RAD / (double)gyro_lsb[gi]);
    f->accel_scale = (orient_real)(ORIENT_G / (double)accel_lsb[ai]);
    size_t bi = 1; /* default ODR/4 (reset value of GYRO_ACCEL_CONFIG0) */
    if (c->lpf_hz > 0) {
        orient_real bw[8];
        for (size_t i = 0; i < 8; i++) bw[i] = f->odr_hz / bw_div[i];
        bi = orient_drv_nearest(bw, 8, c->lpf_hz);
    }
    f->lpf_hz = f->odr_hz / bw_div[bi];
    uint8_t gfs = (uint8_t)(7 - gi), afs = (uint8_t)(3 - ai);

    /* INT1 pulsed, push-pull, active high; INT_ASYNC_RESET cleared as the datasheet requires. */
    if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_INT_CONFIG, 0x03, 0x07)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_INT_CONFIG1, 0x00, 0x70)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_INTF_CONFIG0, 0x30, 0x70)) != ORIENT_OK) return rc;
    uint8_t g0 = (uint8_t)(gfs << 5 | odr_code[oi]), a0 = (uint8_t)(afs << 5 | odr_code[oi]);
    if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_GYRO_CONFIG0, g0, 0xEF)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_ACCEL_CONFIG0, a0, 0xEF)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_GYRO_ACCEL_CONFIG0, (uint8_t)(bi << 4 | bi), 0xFF)) !=
        ORIENT_OK)
        return rc;
    /* Timestamps on, absolute (not delta); 16 us resolution where 1 us would wrap between packets. */
    bool coarse = f->odr_hz < 50;
    uint8_t tmst = (uint8_t)(0x21 | (coarse ? 0x08 : 0));
    if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_TMST_CONFIG, tmst, 0x0D)) != ORIENT_OK) return rc;
    f->temp_scale = (orient_real)(1.0 / 132.48); /* TEMP_DATA / 132.48 + 25 degC */
    f->temp_offset = 25;
    uint8_t src = ICM42688_INT1_DRDY;
    if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_INT_SOURCE0, src, 0x7F)) != ORIENT_OK) return rc;
    if (c->use_fifo) {
        if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_FIFO_CONFIG1, 0x07, 0x7F)) != ORIENT_OK) return rc;
        if ((rc = orient_drv_write_verify(imu, a, ICM42688_REG_FIFO_CONFIG, ICM42688_FIFO_STREAM, 0xC0)) != ORIENT_OK)
            return rc;
    } else {
        if ((rc = orient_drv_write(imu, a, ICM42688_REG_FIFO_CONFIG, 0x00)) != ORIENT_OK) return rc;
    }
    /* Sensors on in low-noise mode; no register writes for 200 us after, gyro ready after 30 ms. */
    if ((rc = orient_drv_write(imu, a, ICM42688_REG_PWR_MGMT0, ICM42688_PWR_LN)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 45000);
    uint8_t back = 0;
    if ((rc = orient_drv_read(imu, a, ICM42688_REG_PWR_MGMT0, &back, 1)) != ORIENT_OK) return rc;
    if ((back & 0x0F) != ICM42688_PWR_LN) return ORIENT_EBUS;
    if (c->use_fifo && (rc = fifo_flush(imu)) != ORIENT_OK) return rc;
    f->check_reg = ICM42688_REG_PWR_MGMT0;
    f->check_val = ICM42688_PWR_LN;
    f->record_bytes = ICM42688_PACKET_BYTES;
    f->fifo_bytes = ICM42688_FIFO_BYTES;
    f->burst = orient_drv_burst(c, ICM42688_PACKET_BYTES);
    return ORIENT_OK; /* the timestamp unwrapping state starts at orient_imu_open (zeroed state) */
}

/* Extend the 16-bit packet timestamp; returns the unwrapped sensor time in us. */
static uint64_t unwrap(orient_imu *imu, uint16_t ts) {
    orient_imu_state *s = &imu->state;
    uint64_t unit = imu->fixed.odr_hz < 50 ? 16u : 1u;
    if (!s->ts_valid) {
        s->ts_valid = true;
        s->ts_us = (uint64_t)ts * unit;
    } else {
        s->ts_us += (uint64_t)(uint16_t)(ts - s->ts_last) * unit;
    }
    s->ts_last = ts;
    return s->ts_us;
}

int orient_icm42688_read_raw(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n) {
    orient_imu_fixed *f = &imu->fixed;
    uint8_t a = f->addr, st = 0, buf[ORIENT_DRV_MAX_BURST];
    int rc;
    *n = 0;
    if ((rc = orient_drv_read(imu, a, ICM42688_REG_INT_STATUS, &st, 1)) != ORIENT_OK) return rc;
    if (!f->cfg.use_fifo) {
        if (!(st & ICM42688_INT_DATA_RDY) || max == 0) return ORIENT_OK;
        if ((rc = orient_drv_read(imu, a, ICM42688_REG_TEMP_DATA1, buf, 14)) != ORIENT_OK) return rc;
        out[0].temp = orient_be16(buf);
        for (int i = 0; i < 3; i++) {
            out[0].acc[i] = orient_be16(buf + 2 + 2 * i);
            out[0].gyr[i] = orient_be16(buf + 8 + 2 * i);
        }
        out[0].has_temp = true;
        out[0].has_mag = out[0].has_time = false;
        out[0].time_us = 0;
        *n = 1;
        return ORIENT_OK;
    }
    bool overflow = (st & ICM42688_INT_FIFO_FULL) != 0;
    uint8_t cnt[2];
    if ((rc = orient_drv_read(imu, a, ICM42688_REG_FIFO_COUNTH, cnt, 2)) != ORIENT_OK) return rc;
    size_t count = (size_t)((unsigned)cnt[0] << 8 | cnt[1]);
    if (count > ICM42688_FIFO_BYTES) count = ICM42688_FIFO_BYTES;
    size_t pk = count / ICM42688_PACKET_BYTES;
    size_t per = f->burst / ICM42688_PACKET_BYTES;
    if (overflow && pk > max) {
        /* The FIFO is about to be flushed: skip its oldest packets, return the newest. */
        size_t skip = pk - max, gone = 0;
        while (gone < skip) {
            size_t take = skip - gone < per ? skip - gone : per;
            if ((rc = orient_drv_read_once(imu, a, ICM42688_REG_FIFO_DATA, buf, take * ICM42688_PACKET_BYTES)) !=
                ORIENT_OK) {
                (void)fifo_flush(imu);
                return rc;
            }
            gone += take;
        }
        imu->state.stats.dropped += (uint32_t)skip;
    }
    if (pk > max) pk = max;
    size_t done = 0, got = 0;
    while (done < pk) {
        size_t take = pk - done < per ? pk - done : per;
        if ((rc = orient_drv_read_once(imu, a, ICM42688_REG_FIFO_DATA, buf, take * ICM42688_PACKET_BYTES)) !=
            ORIENT_OK) {
            imu->state.stats.dropped += (uint32_t)(pk - done);
            *n = got;
            (void)fifo_flush(imu);
            return rc;
        }
        for (size_t i = 0; i < take; i++) {
            const uint8_t *p = buf + i * ICM42688_PACKET_BYTES;
            /* Anything but a packet 3 header is out of step with this driver's FIFO layout (or the FIFO
             * ran empty): stop here and realign by flushing. */
            if ((p[0] & 0xFC) != (ICM42688_HEADER_P3 & 0xFC)) {
                imu->state.stats.dropped += (uint32_t)(pk - done - i);
                *n = got;
                if ((rc = fifo_flush(imu)) != ORIENT_OK) return rc;
                return overflow ? ORIENT_EOVERFLOW : ORIENT_OK;
            }
            orient_imu_raw *r = &out[got];
            bool invalid = false;
            for (int k = 0; k < 3; k++) {
                r->acc[k] = orient_be16(p + 1 + 2 * k);
                r->gyr[k] = orient_be16(p + 7 + 2 * k);
                /* -32768 marks a sample the sensor did not produce (DS-000347 FIFO section) */
                if (r->acc[k] == INT16_MIN || r->gyr[k] == INT16_MIN) invalid = true;
            }
            /* FIFO temperature: T = t8 / 2.07 + 25; as register counts (T = t16 / 132.48 + 25): t8 * 64. */
            r->temp = (int16_t)((int8_t)p[13] * 64);
            r->has_temp = true;
            r->has_mag = false;
            r->has_time = true;
            r->time_us = unwrap(imu, (uint16_t)((unsigned)p[14] << 8 | p[15]));
            if (invalid) {
                imu->state.stats.dropped++;
                continue;
            }
            got++;
        }
        done += take;
    }
    *n = got;
    if (overflow) {
        imu->state.stats.overflows++;
        if ((rc = fifo_flush(imu)) != ORIENT_OK) return rc;
        return ORIENT_EOVERFLOW;
    }
    return ORIENT_OK;
}
