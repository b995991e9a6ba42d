/* SPDX-License-Identifier: MIT */
/* imu.c - one interface over every supported part: dispatch by part, magnetometer, conversion to SI. */
#include "orient/imu.h"

#include <math.h>
#include <string.h>
#include "orient/ak8963.h"
#include "drv_util.h"
#include "orient/icm42688.h"
#include "orient/lis3mdl.h"
#include "orient/lsm6dso.h"
#include "orient/mpu6xxx.h"
#include "orient/qmc5883l.h"

const orient_imu_config orient_imu_default_config = {
    .odr_hz = 200,
    .gyro_range_dps = 2000,
    .accel_range_g = 8,
    .lpf_hz = 0,
    .use_fifo = true,
    .use_mag = false,
    .mag_part = ORIENT_MAG_AUTO,
    .mag_addr = 0,
    .max_burst = 0,
};

static const struct {
    const char *name;
    orient_imu_part part;
} part_names[] = {
    {"mpu6050", ORIENT_IMU_MPU6050}, {"mpu6500", ORIENT_IMU_MPU6500}, {"mpu9250", ORIENT_IMU_MPU9250},
    {"lsm6dso", ORIENT_IMU_LSM6DSO}, {"icm42688", ORIENT_IMU_ICM42688},
};

orient_imu_part orient_imu_part_from_name(const char *name) {
    if (!name) return ORIENT_IMU_NONE;
    for (size_t i = 0; i < sizeof part_names / sizeof part_names[0]; i++)
        if (strcmp(name, part_names[i].name) == 0) return part_names[i].part;
    return ORIENT_IMU_NONE;
}

const char *orient_imu_part_name(orient_imu_part part) {
    for (size_t i = 0; i < sizeof part_names / sizeof part_names[0]; i++)
        if (part_names[i].part == part) return part_names[i].name;
    return "none";
}

const char *orient_mag_part_name(orient_mag_part part) {
    switch (part) {
    case ORIENT_MAG_AK8963: return "ak8963";
    case ORIENT_MAG_LIS3MDL: return "lis3mdl";
    case ORIENT_MAG_QMC5883L: return "qmc5883l";
    case ORIENT_MAG_AUTO: return "auto";
    default: return "none";
    }
}

static bool is_mpu(orient_imu_part p) {
    return p == ORIENT_IMU_MPU6050 || p == ORIENT_IMU_MPU6500 || p == ORIENT_IMU_MPU9250;
}

static int part_open(orient_imu *imu) {
    switch (imu->fixed.part) {
    case ORIENT_IMU_MPU6050:
    case ORIENT_IMU_MPU6500:
    case ORIENT_IMU_MPU9250: return orient_mpu6xxx_open(imu);
    case ORIENT_IMU_LSM6DSO: return orient_lsm6dso_open(imu);
    case ORIENT_IMU_ICM42688: return orient_icm42688_open(imu);
    default: return ORIENT_EINVAL;
    }
}

static int mag_open(orient_imu *imu) {
    orient_imu_fixed *f = &imu->fixed;
    const orient_imu_config *c = &f->cfg;
    f->mag_addr = c->mag_addr;
    if (!c->use_mag || c->mag_part == ORIENT_MAG_NONE) {
        f->mag_part = ORIENT_MAG_NONE;
        return ORIENT_OK;
    }
    orient_mag_part want = c->mag_part;
    if (want == ORIENT_MAG_AUTO && is_mpu(f->part)) {
        /* The AK8963 is inside the MPU-9250/9255 only (WHO_AM_I 0x71/0x73). */
        if (f->whoami == MPU_WHOAMI_9250 || f->whoami == MPU_WHOAMI_9255) want = ORIENT_MAG_AK8963;
    }
    int rc = ORIENT_ENODEV;
    if (want == ORIENT_MAG_AK8963) {
        rc = orient_ak8963_open(imu);
    } else if (want == ORIENT_MAG_LIS3MDL) {
        rc = orient_lis3mdl_open(imu);
    } else if (want == ORIENT_MAG_QMC5883L) {
        rc = orient_qmc5883l_open(imu);
    } else { /* AUTO, external: the first that answers */
        want = ORIENT_MAG_LIS3MDL;
        rc = orient_lis3mdl_open(imu);
        if (rc == ORIENT_ENODEV && !c->mag_addr) {
            f->mag_addr = 0;
            want = ORIENT_MAG_QMC5883L;
            rc = orient_qmc5883l_open(imu);
        }
    }
    if (rc != ORIENT_OK) {
        f->mag_part = ORIENT_MAG_NONE;
        return rc;
    }
    f->mag_part = want;
    return ORIENT_OK;
}

static const char *open_detail(int rc, bool mag) {
    switch (rc) {
    case ORIENT_ENODEV:
        return mag ? "magnetometer: none answered, or its identification did not match"
                   : "IMU: WHO_AM_I is not the requested part";
    case ORIENT_ETIMEOUT: return mag ? "magnetometer: reset did not complete" : "IMU: reset did not complete";
    case ORIENT_EBUS:
        return mag ? "magnetometer: bus transfer failed, or a register did not read back as written"
                   : "IMU: bus transfer failed, or a register did not read back as written";
    default: return mag ? "magnetometer: set-up failed" : "IMU: set-up failed";
    }
}

static int configure(orient_imu *imu) {
    int rc = part_open(imu);
    if (rc != ORIENT_OK) {
        imu->state.detail = open_detail(rc, false);
        return rc;
    }
    rc = mag_open(imu);
    if (rc != ORIENT_OK) imu->state.detail = open_detail(rc, true);
    return rc;
}

int orient_imu_open(orient_imu *imu, orient_imu_part part, const orient_bus *bus, uint8_t addr,
                    const orient_imu_config *cfg) {
    if (!imu) return ORIENT_EINVAL;
    memset(imu, 0, sizeof *imu);
    imu->state.detail = "invalid argument (bus, part, address or configuration)";
    if (!bus || !bus->read_reg || !bus->write_reg || addr > 0x7F) return ORIENT_EINVAL;
    if (part == ORIENT_IMU_NONE || (part != ORIENT_IMU_MPU6050 && part != ORIENT_IMU_MPU6500 &&
                                    part != ORIENT_IMU_MPU9250 && part != ORIENT_IMU_LSM6DSO &&
                                    part != ORIENT_IMU_ICM42688))
        return ORIENT_EINVAL;
    const orient_imu_config *c = cfg ? cfg : &orient_imu_default_config;
    /* Checked early: NaN or negative requests are errors, not something to round. */
    if (!(c->odr_hz >= 0) || !(c->gyro_range_dps >= 0) || !(c->accel_range_g >= 0) || !(c->lpf_hz >= 0) ||
        !isfinite(c->odr_hz) || !isfinite(c->gyro_range_dps) || !isfinite(c->accel_range_g) ||
        !isfinite(c->lpf_hz) || c->mag_addr > 0x7F || (c->max_burst != 0 && c->max_burst < 16))
        return ORIENT_EINVAL;
    imu->fixed.bus = *bus;
    imu->fixed.part = part;
    imu->fixed.addr = addr;
    imu->fixed.cfg = *c;
    imu->state.detail = "";
    int rc = configure(imu);
    if (rc != ORIENT_OK) return rc;
    imu->state.open = true;
    return ORIENT_OK;
}

static int part_read(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n) {
    switch (imu->fixed.part) {
    case ORIENT_IMU_MPU6050:
    case ORIENT_IMU_MPU6500:
    case ORIENT_IMU_MPU9250: return orient_mpu6xxx_read_raw(imu, out, max, n);
    case ORIENT_IMU_LSM6DSO: return orient_lsm6dso_read_raw(imu, out, max, n);
    case ORIENT_IMU_ICM42688: return orient_icm42688_read_raw(imu, out, max, n);
    default: return ORIENT_EINVAL;
    }
}

static int mag_poll(orient_imu *imu) {
    int16_t raw[3];
    bool fresh = false;
    int rc;
    switch (imu->fixed.mag_part) {
    case ORIENT_MAG_AK8963: rc = orient_ak8963_read(imu, raw, &fresh); break;
    case ORIENT_MAG_LIS3MDL: rc = orient_lis3mdl_read(imu, raw, &fresh); break;
    case ORIENT_MAG_QMC5883L: rc = orient_qmc5883l_read(imu, raw, &fresh); break;
    default: return ORIENT_OK;
    }
    if (rc == ORIENT_OK && fresh) {
        memcpy(imu->state.mag_raw, raw, sizeof raw);
        imu->state.mag_pending = true;
    }
    return rc;
}

/* The part's registers back at power-on defaults means it reset itself: configure it again. */
static int check_reset(orient_imu *imu) {
    uint8_t v = 0;
    int rc = orient_drv_read(imu, imu->fixed.addr, imu->fixed.check_reg, &v, 1);
    if (rc != ORIENT_OK) return rc;
    if (v == imu->fixed.check_val) return ORIENT_OK;
    imu->state.stats.resets++;
    orient_imu_fixed keep = imu->fixed;
    orient_imu_state keep_state = imu->state;
    memset(&imu->state, 0, sizeof imu->state);
    imu->state.detail = "";
    imu->state.stats = keep_state.stats;
    imu->state.ts_valid = keep_state.ts_valid; /* sensor time stays monotonic across the reset */
    imu->state.ts_last = keep_state.ts_last;
    imu->state.ts_us = keep_state.ts_us;
    rc = configure(imu);
    if (rc != ORIENT_OK) {
        imu->fixed = keep;
        return rc; /* state.open stays false: the caller must open again */
    }
    imu->state.open = true;
    return ORIENT_ESTATE;
}

int orient_imu_read_raw(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n) {
    if (n) *n = 0;
    if (!imu || !n || (!out && max > 0)) return ORIENT_EINVAL;
    if (!imu->state.open) {
        imu->state.detail = "not open (never opened, or it failed to come back after resetting itself)";
        return ORIENT_ESTATE;
    }
    size_t got = 0;
    int rc = part_read(imu, out, max, &got);
    *n = got;
    if (rc == ORIENT_OK && got == 0) {
        rc = check_reset(imu);
        if (rc == ORIENT_ESTATE) imu->state.detail = "IMU: found at power-on defaults (it reset itself); configured again";
        else if (rc != ORIENT_OK && imu->state.detail[0] == '\0') imu->state.detail = "IMU: bus transfer failed";
        return rc;
    }
    if (rc == ORIENT_EOVERFLOW) imu->state.detail = "IMU: FIFO overflow, samples lost (FIFO reset)";
    else if (rc != ORIENT_OK) imu->state.detail = "IMU: bus transfer failed (FIFO reset where a burst was cut)";
    /* The magnetometer shares the bus: after a failed transfer it is left for the next call. */
    int mrc = (rc == ORIENT_OK || rc == ORIENT_EOVERFLOW) ? mag_poll(imu) : ORIENT_OK;
    if (imu->state.mag_pending && got > 0) { /* the newest reading goes with the newest sample */
        orient_imu_raw *r = &out[got - 1];
        memcpy(r->mag, imu->state.mag_raw, sizeof r->mag);
        r->has_mag = true;
        imu->state.mag_pending = false;
        imu->state.stats.mag_samples++;
    }
    imu->state.stats.samples += (uint32_t)got;
    if (rc == ORIENT_OK && mrc != ORIENT_OK) {
        rc = mrc;
        imu->state.detail = "magnetometer: bus transfer failed";
    }
    return rc;
}

orient_imu_sample orient_imu_convert(const orient_imu *imu, const orient_imu_raw *raw) {
    const orient_imu_fixed *f = &imu->fixed;
    orient_imu_sample s;
    memset(&s, 0, sizeof s);
    s.gyr.x = (orient_real)raw->gyr[0] * f->gyro_scale;
    s.gyr.y = (orient_real)raw->gyr[1] * f->gyro_scale;
    s.gyr.z = (orient_real)raw->gyr[2] * f->gyro_scale;
    s.acc.x = (orient_real)raw->acc[0] * f->accel_scale;
    s.acc.y = (orient_real)raw->acc[1] * f->accel_scale;
    s.acc.z = (orient_real)raw->acc[2] * f->accel_scale;
    if (raw->has_mag) {
        s.has_mag = true;
        s.mag.x = (orient_real)raw->mag[0] * f->mag_scale[0];
        s.mag.y = (orient_real)raw->mag[1] * f->mag_scale[1];
        s.mag.z = (orient_real)raw->mag[2] * f->mag_scale[2];
    }
    if (raw->has_temp) {
        s.has_temp = true;
        s.temp_c = (orient_real)raw->temp * f->temp_scale + f->temp_offset;
    }
    s.has_time = raw->has_time;
    s.time_us = raw->time_us;
    return s;
}

int orient_imu_read(orient_imu *imu, orient_imu_sample *out, size_t max, size_t *n) {
    if (n) *n = 0;
    if (!imu || !n || (!out && max > 0)) return ORIENT_EINVAL;
    orient_imu_raw raw[32];
    size_t total = 0;
    int rc = ORIENT_OK;
    /* Chunks of 32 raw records; stop when the FIFO gave fewer than asked (drained) or on any error. */
    do {
        size_t want = max - total < 32 ? max - total : 32, got = 0;
        rc = orient_imu_read_raw(imu, raw, want, &got);
        for (size_t i = 0; i < got; i++) out[total + i] = orient_imu_convert(imu, &raw[i]);
        total += got;
        if (rc != ORIENT_OK || got < want || !imu->fixed.cfg.use_fifo) break;
    } while (total < max);
    *n = total;
    return rc;
}

orient_real orient_imu_rate(const orient_imu *imu) { return imu ? imu->fixed.odr_hz : 0; }
orient_real orient_imu_gyro_range_dps(const orient_imu *imu) { return imu ? imu->fixed.gyro_range_dps : 0; }
orient_real orient_imu_accel_range_g(const orient_imu *imu) { return imu ? imu->fixed.accel_range_g : 0; }
orient_real orient_imu_lpf_hz(const orient_imu *imu) { return imu ? imu->fixed.lpf_hz : 0; }
orient_mag_part orient_imu_mag_part(const orient_imu *imu) { return imu ? imu->fixed.mag_part : ORIENT_MAG_NONE; }
orient_real orient_imu_mag_rate(const orient_imu *imu) {
    return imu && imu->fixed.mag_part != ORIENT_MAG_NONE ? imu->fixed.mag_rate_hz : 0;
}
const orient_imu_stats *orient_imu_get_stats(const orient_imu *imu) { return imu ? &imu->state.stats : NULL; }
const char *orient_imu_error_detail(const orient_imu *imu) {
    return imu && imu->state.detail ? imu->state.detail : "";
}

void orient_imu_close(orient_imu *imu) {
    if (!imu || !imu->state.open) return;
    imu->state.open = false;
    /* Best effort: put the part to sleep / power-down; errors are not reported on close. */
    uint8_t a = imu->fixed.addr;
    switch (imu->fixed.part) {
    case ORIENT_IMU_MPU6050:
    case ORIENT_IMU_MPU6500:
    case ORIENT_IMU_MPU9250: (void)orient_drv_write(imu, a, MPU_REG_PWR_MGMT_1, MPU_PWR1_SLEEP); break;
    case ORIENT_IMU_LSM6DSO:
        (void)orient_drv_write(imu, a, LSM6DSO_REG_CTRL1_XL, 0);
        (void)orient_drv_write(imu, a, LSM6DSO_REG_CTRL2_G, 0);
        break;
    case ORIENT_IMU_ICM42688: (void)orient_drv_write(imu, a, ICM42688_REG_PWR_MGMT0, 0); break;
    default: break;
    }
}

int orient_imu_wait_drdy(orient_imu *imu, int (*read_line)(void *ctx), void *ctx, uint32_t poll_us,
                         uint32_t timeout_us, int *level_out) {
    if (!imu || !read_line || poll_us == 0) return ORIENT_EINVAL;
    uint32_t polls = timeout_us / poll_us + 1; /* bounded: never waits past the timeout */
    int prev = read_line(ctx);
    if (prev < 0) return ORIENT_EIO;
    for (uint32_t i = 0; i < polls; i++) {
        orient_drv_delay(imu, poll_us);
        int lv = read_line(ctx);
        if (lv < 0) return ORIENT_EIO;
        if (lv && !prev) return ORIENT_OK;
        prev = lv;
    }
    if (level_out) *level_out = prev;
    return ORIENT_ETIMEOUT;
}
