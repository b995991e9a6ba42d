/* SPDX-License-Identifier: MIT */
/* lsm6dso.c - LSM6DSO driver (register sources: lsm6dso.h). */
#include "orient/lsm6dso.h"

#include "drv_util.h"

/* ODR codes 1..10 (ODR_XL / ODR_G fields of CTRL1_XL and CTRL2_G, DS12140 sec. 9); index i is code i + 1. */
static const orient_real odr_table[10] = {ORIENT_R(12.5), 26, 52, 104, 208, 416, 833, 1666, 3333, 6667};
/* Gyro ranges: FS_125 then FS_G 0..3; sensitivity 4.375/8.75/17.5/35/70 mdps/LSB (DS12140 table 2). */
static const orient_real gyro_ranges[5] = {125, 250, 500, 1000, 2000};
static const orient_real gyro_mdps[5] = {ORIENT_R(4.375), ORIENT_R(8.75), ORIENT_R(17.5), 35, 70};
/* Accel ranges and their FS_XL codes; sensitivity 0.061/0.122/0.244/0.488 mg/LSB (DS12140 table 2). */
static const orient_real accel_ranges[4] = {2, 4, 8, 16};
static const uint8_t accel_fs_code[4] = {0, 2, 3, 1};
static const orient_real accel_mg[4] = {ORIENT_R(0.061), ORIENT_R(0.122), ORIENT_R(0.244), ORIENT_R(0.488)};
/* Accel bandwidth as ODR / divisor: LPF1 only (ODR/2), or LPF2 with HPCF_XL 0..7 (CTRL8_XL HPCF_XL, DS12140 sec. 9 and its accelerometer bandwidth table). */
static const orient_real accel_bw_div[9] = {2, 4, 10, 20, 45, 100, 200, 400, 800};

static int fifo_restart(orient_imu *imu) {
    uint8_t a = imu->fixed.addr;
    imu->state.lsm_have_g = imu->state.lsm_have_a = false;
    int rc = orient_drv_write(imu, a, LSM6DSO_REG_FIFO_CTRL4, LSM6DSO_FIFO_BYPASS); /* clears the FIFO */
    if (rc == ORIENT_OK) rc = orient_drv_write(imu, a, LSM6DSO_REG_FIFO_CTRL4, LSM6DSO_FIFO_CONTINUOUS);
    return rc;
}

int orient_lsm6dso_open(orient_imu *imu) {
    orient_imu_fixed *f = &imu->fixed;
    const orient_imu_config *c = &f->cfg;
    uint8_t a = f->addr, w = 0;
    int rc = orient_drv_read(imu, a, LSM6DSO_REG_WHO_AM_I, &w, 1);
    if (rc != ORIENT_OK) return rc;
    f->whoami = w;
    if (w != LSM6DSO_WHOAMI) return ORIENT_ENODEV;
    /* CTRL3_C SW_RESET: registers to defaults; the bit clears itself (50 us, DS12140 CTRL3_C note). */
    if ((rc = orient_drv_write(imu, a, LSM6DSO_REG_CTRL3_C, LSM6DSO_CTRL3_SW_RESET)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 100);
    if ((rc = orient_drv_poll(imu, a, LSM6DSO_REG_CTRL3_C, LSM6DSO_CTRL3_SW_RESET, 0, 10, 1000)) != ORIENT_OK)
        return rc;
    /* BDU: output registers are not updated between the reading of the low and high byte; IF_INC:
     * burst reads advance the address; interrupt pins active high, push-pull. */
    if ((rc = orient_drv_write_verify(imu, a, LSM6DSO_REG_CTRL3_C, LSM6DSO_CTRL3_BDU | LSM6DSO_CTRL3_IF_INC, 0xFE)) !=
        ORIENT_OK)
        return rc;

    /* On an I2C bus the MIPI I3C interface is switched off, as ST's reference initialisation does. */
    if ((rc = orient_drv_write_verify(imu, a, LSM6DSO_REG_CTRL9_XL, 0xE0 | LSM6DSO_CTRL9_I3C_DISABLE, 0xFF)) !=
        ORIENT_OK)
        return rc;

    size_t oi = orient_drv_nearest(odr_table, 10, c->odr_hz > 0 ? c->odr_hz : 104);
    uint8_t odr = (uint8_t)(oi + 1);
    f->odr_hz = odr_table[oi];
    size_t gi = orient_drv_at_least(gyro_ranges, 5, c->gyro_range_dps);
    size_t ai = orient_drv_at_least(accel_ranges, 4, c->accel_range_g);
    f->gyro_range_dps = gyro_ranges[gi];
    f->accel_range_g = accel_ranges[ai];
    f->gyro_scale = (orient_real)((double)gyro_mdps[gi] * 1e-3 * ORIENT_DEG2RAD);
    f->accel_scale = (orient_real)((double)accel_mg[ai] * 1e-3 * ORIENT_G);
    f->temp_scale = (orient_real)(1.0 / 256.0); /* DS12140 table 4: 256 LSB/degC, 0 LSB at 25 degC */
    f->temp_offset = 25;

    size_t bi = 0;
    if (c->lpf_hz > 0) {
        orient_real bw[9];
        for (size_t i = 0; i < 9; i++) bw[i] = f->odr_hz / accel_bw_div[i];
        bi = orient_drv_nearest(bw, 9, c->lpf_hz);
    }
    f->lpf_hz = f->odr_hz / accel_bw_div[bi];
    uint8_t ctrl1 = (uint8_t)(odr << 4 | accel_fs_code[ai] << 2 | (bi > 0 ? 0x02 : 0));
    unsigned fs_g = gi == 0 ? 0x02u : (unsigned)(gi - 1) << 2; /* FS_125, else FS_G */
    uint8_t ctrl2 = (uint8_t)((unsigned)odr << 4 | fs_g);
    uint8_t ctrl8 = (uint8_t)(bi > 0 ? (bi - 1) << 5 : 0);
    if ((rc = orient_drv_write_verify(imu, a, LSM6DSO_REG_CTRL8_XL, ctrl8, 0xFF)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, LSM6DSO_REG_CTRL1_XL, ctrl1, 0xFF)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, LSM6DSO_REG_CTRL2_G, ctrl2, 0xFF)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, LSM6DSO_REG_COUNTER_BDR1, LSM6DSO_DRDY_PULSED, 0xFF)) != ORIENT_OK)
        return rc;
    if ((rc = orient_drv_write_verify(imu, a, LSM6DSO_REG_INT1_CTRL, LSM6DSO_INT1_DRDY_G, 0xFF)) != ORIENT_OK)
        return rc;
    if (c->use_fifo) {
        if ((rc = orient_drv_write_verify(imu, a, LSM6DSO_REG_FIFO_CTRL3, (uint8_t)(odr << 4 | odr), 0xFF)) !=
            ORIENT_OK)
            return rc;
        if ((rc = fifo_restart(imu)) != ORIENT_OK) return rc;
    } else {
        if ((rc = orient_drv_write(imu, a, LSM6DSO_REG_FIFO_CTRL4, LSM6DSO_FIFO_BYPASS)) != ORIENT_OK) return rc;
    }
    f->check_reg = LSM6DSO_REG_CTRL2_G;
    f->check_val = ctrl2;
    f->record_bytes = LSM6DSO_WORD_BYTES;
    f->fifo_bytes = LSM6DSO_FIFO_WORDS * LSM6DSO_WORD_BYTES;
    f->burst = orient_drv_burst(c, LSM6DSO_WORD_BYTES);
    return ORIENT_OK;
}

static void emit(orient_imu_state *s, orient_imu_raw *r) {
    for (int i = 0; i < 3; i++) {
        r->gyr[i] = s->lsm_g[i];
        r->acc[i] = s->lsm_a[i];
    }
    r->has_mag = r->has_temp = r->has_time = false;
    r->temp = 0;
    r->time_us = 0;
    s->lsm_have_g = s->lsm_have_a = false;
}

/* One tagged word; returns 1 when it completed a sample in *r. Gyro and accel words of one time slot carry
 * the same TAG_CNT (FIFO_DATA_OUT_TAG [2:1]); a word whose partner never came is dropped. */
static int take_word(orient_imu *imu, const uint8_t *w, orient_imu_raw *r) {
    orient_imu_state *s = &imu->state;
    uint8_t tag = (uint8_t)(w[0] >> 3), cnt = (uint8_t)((w[0] >> 1) & 3);
    int16_t v[3] = {orient_le16(w + 1), orient_le16(w + 3), orient_le16(w + 5)};
    if (tag == LSM6DSO_TAG_GYRO_NC) {
        if (s->lsm_have_g) s->stats.dropped++;
        for (int i = 0; i < 3; i++) s->lsm_g[i] = v[i];
        s->lsm_have_g = true;
        s->lsm_cnt_g = cnt;
        if (s->lsm_have_a && s->lsm_cnt_a != cnt) {
            s->lsm_have_a = false;
            s->stats.dropped++;
        }
    } else if (tag == LSM6DSO_TAG_ACCEL_NC) {
        if (s->lsm_have_a) s->stats.dropped++;
        for (int i = 0; i < 3; i++) s->lsm_a[i] = v[i];
        s->lsm_have_a = true;
        s->lsm_cnt_a = cnt;
        if (s->lsm_have_g && s->lsm_cnt_g != cnt) {
            s->lsm_have_g = false;
            s->stats.dropped++;
        }
    } else {
        s->stats.dropped++; /* not batched by this driver */
        return 0;
    }
    if (s->lsm_have_g && s->lsm_have_a) {
        emit(s, r);
        return 1;
    }
    return 0;
}

int orient_lsm6dso_read_raw(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n) {
    orient_imu_fixed *f = &imu->fixed;
    uint8_t a = f->addr, buf[ORIENT_DRV_MAX_BURST];
    int rc;
    *n = 0;
    if (!f->cfg.use_fifo) {
        uint8_t st = 0;
        if ((rc = orient_drv_read(imu, a, LSM6DSO_REG_STATUS, &st, 1)) != ORIENT_OK) return rc;
        if (!(st & LSM6DSO_STATUS_GDA) || max == 0) return ORIENT_OK;
        if ((rc = orient_drv_read(imu, a, LSM6DSO_REG_OUT_TEMP_L, buf, 14)) != ORIENT_OK) return rc;
        out[0].temp = orient_le16(buf);
        for (int i = 0; i < 3; i++) {
            out[0].gyr[i] = orient_le16(buf + 2 + 2 * i);
            out[0].acc[i] = orient_le16(buf + 8 + 2 * i);
        }
        out[0].has_temp = true;
        out[0].has_mag = out[0].has_time = false;
        out[0].time_us = 0;
        *n = 1;
        return ORIENT_OK;
    }
    uint8_t st[2];
    if ((rc = orient_drv_read(imu, a, LSM6DSO_REG_FIFO_STATUS1, st, 2)) != ORIENT_OK) return rc;
    size_t level = (size_t)st[0] | (size_t)(st[1] & 0x03) << 8;
    bool overflow = (st[1] & (LSM6DSO_FIFO_OVR_IA | LSM6DSO_FIFO_OVR_LATCHED)) != 0;
    if (level > LSM6DSO_FIFO_WORDS) level = LSM6DSO_FIFO_WORDS;
    size_t words = level < 2 * max ? level : 2 * max; /* two words per sample: never more than max out */
    size_t per = f->burst / LSM6DSO_WORD_BYTES;
    if (overflow && level > words) {
        /* The FIFO is about to be reset: skip its oldest words so that what is returned is the newest,
         * contiguous up to now. */
        size_t skip = level - words, gone = 0;
        while (gone < skip) {
            size_t take = skip - gone < per ? skip - gone : per;
            if ((rc = orient_drv_read_once(imu, a, LSM6DSO_REG_FIFO_DATA_OUT_TAG, buf, take * LSM6DSO_WORD_BYTES)) !=
                ORIENT_OK) {
                (void)fifo_restart(imu);
                return rc;
            }
            gone += take;
        }
        imu->state.stats.dropped += (uint32_t)skip;
        imu->state.lsm_have_g = imu->state.lsm_have_a = false;
    }
    size_t done = 0, got = 0;
    while (done < words) {
        size_t take = words - done < per ? words - done : per;
        if ((rc = orient_drv_read_once(imu, a, LSM6DSO_REG_FIFO_DATA_OUT_TAG, buf, take * LSM6DSO_WORD_BYTES)) !=
            ORIENT_OK) {
            imu->state.stats.dropped += (uint32_t)(words - done);
            *n = got;
            (void)fifo_restart(imu);
            return rc;
        }
        for (size_t i = 0; i < take && got < max; i++)
            got += (size_t)take_word(imu, buf + i * LSM6DSO_WORD_BYTES, &out[got]);
        done += take;
    }
    *n = got;
    if (overflow) {
        imu->state.stats.overflows++;
        if ((rc = fifo_restart(imu)) != ORIENT_OK) return rc;
        return ORIENT_EOVERFLOW;
    }
    return ORIENT_OK;
}
