/* SPDX-License-Identifier: MIT */
/*
 * test_drivers.c - the real drivers (firmware/drivers) against the simulated devices (sim/devices):
 * identification, configuration registers, scaling and byte order, saturation, FIFO bursts, overflow and
 * recovery, data-ready timing on the simulated clock, every injected fault, mounting and calibration.
 * Expected register values and counts are worked out here from the datasheets, not taken from the code.
 */
#include <math.h>
#include <string.h>
#include "orient/calib.h"
#include "check.h"
#include "orient/imu.h"
#include "orient/mat3.h"
#include "orient/quat.h"
#include "orient/vec3.h"
#include "simimu.h"

#define DEG (3.14159265358979323846 / 180.0)
#define G0 9.80665

typedef struct {
    orient_sim_input in;
    long calls;
} const_src;

static int const_source(void *ctx, double t, orient_sim_input *out) {
    const_src *c = ctx;
    (void)t;
    c->calls++;
    *out = c->in;
    return 1;
}

/* gyr.z = ramp * t: a sample's value tells when it was taken. */
typedef struct {
    const_src base;
    double ramp;
} ramp_src;

static int ramp_source(void *ctx, double t, orient_sim_input *out) {
    ramp_src *r = ctx;
    *out = r->base.in;
    out->gyr.z = (orient_real)(r->ramp * t);
    return 1;
}

static const_src still(void) {
    const_src c;
    memset(&c, 0, sizeof c);
    c.in.acc.z = (orient_real)G0;
    c.in.mag.x = 20;
    c.in.mag.y = 5;
    c.in.mag.z = -40;
    c.in.has_mag = true;
    c.in.temp_c = 30;
    return c;
}

static orient_imu_config cfg_default(void) {
    orient_imu_config c = orient_imu_default_config;
    c.use_mag = true;
    return c;
}

static const char *const boards[] = {"mpu6050", "mpu6500", "mpu9250", "lsm6dso", "lsm6dso+qmc5883l",
                                     "icm42688", "icm42688+qmc5883l"};
#define NBOARDS (sizeof boards / sizeof boards[0])

static bool has_mag(const char *name) { return strcmp(name, "mpu6050") && strcmp(name, "mpu6500"); }

static simimu *open_board(const char *name, const_src *src, orient_imu *imu, const orient_imu_config *cfg, int *rc) {
    simimu *s = simimu_create(name, const_source, src);
    CHECK_MSG(s != NULL, "create %s", name);
    if (!s) return NULL;
    *rc = orient_imu_open(imu, simimu_part(s), simimu_bus(s), simimu_addr(s), cfg);
    return s;
}

/* Read everything that is there (bounded number of calls). */
static size_t drain(orient_imu *imu, orient_imu_sample *out, size_t max, int *last_rc) {
    size_t total = 0;
    *last_rc = ORIENT_OK;
    for (int i = 0; i < 64 && total < max; i++) {
        size_t n = 0;
        int rc = orient_imu_read(imu, out + total, max - total, &n);
        total += n;
        if (rc != ORIENT_OK) *last_rc = rc;
        if (n == 0) break;
    }
    return total;
}

static void test_identify(void) {
    for (size_t b = 0; b < NBOARDS; b++) {
        const_src src = still();
        orient_imu imu;
        orient_imu_config cfg = cfg_default();
        cfg.use_mag = has_mag(boards[b]);
        int rc;
        simimu *s = open_board(boards[b], &src, &imu, &cfg, &rc);
        if (!s) continue;
        CHECK_MSG(rc == ORIENT_OK, "%s open: %d", boards[b], rc);
        if (has_mag(boards[b])) {
            orient_mag_part want = strstr(boards[b], "qmc") ? ORIENT_MAG_QMC5883L
                                   : strstr(boards[b], "mpu") ? ORIENT_MAG_AK8963
                                                              : ORIENT_MAG_LIS3MDL;
            CHECK_MSG(orient_imu_mag_part(&imu) == want, "%s mag %s", boards[b],
                      orient_mag_part_name(orient_imu_mag_part(&imu)));
        }
        orient_imu_close(&imu);
        /* Wrong WHO_AM_I: rejected with ORIENT_ENODEV */
        simimu_inject(s, SIMIMU_FAULT_WRONG_WHOAMI, 0x12);
        rc = orient_imu_open(&imu, simimu_part(s), simimu_bus(s), simimu_addr(s), &cfg);
        CHECK_MSG(rc == ORIENT_ENODEV, "%s wrong WHO_AM_I gave %d", boards[b], rc);
        simimu_destroy(s);
    }
    /* A part asked for that is not the one there */
    const_src src = still();
    orient_imu imu;
    simimu *s = simimu_create("mpu6050", const_source, &src);
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU9250, simimu_bus(s), 0x68, NULL) == ORIENT_ENODEV);
    CHECK(orient_imu_open(&imu, ORIENT_IMU_LSM6DSO, simimu_bus(s), 0x68, NULL) == ORIENT_ENODEV);
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU6050, simimu_bus(s), 0x69, NULL) == ORIENT_EBUS); /* nobody there */
    simimu_destroy(s);
    s = simimu_create("mpu9250", const_source, &src);
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU6500, simimu_bus(s), 0x68, NULL) == ORIENT_OK); /* 9250 = 6500 + AK */
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU6050, simimu_bus(s), 0x68, NULL) == ORIENT_ENODEV);
    /* use_mag on a part without one, and nothing external: ENODEV, not a silent 6-axis part */
    simimu_destroy(s);
    s = simimu_create("mpu6500", const_source, &src);
    orient_imu_config c = cfg_default();
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU6500, simimu_bus(s), 0x68, &c) == ORIENT_ENODEV);
    CHECK(strstr(orient_imu_error_detail(&imu), "magnetometer") != NULL);
    c.use_mag = false;
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU9250, simimu_bus(s), 0x68, &c) == ORIENT_ENODEV);
    CHECK(strstr(orient_imu_error_detail(&imu), "WHO_AM_I") != NULL);
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU6500, simimu_bus(s), 0x68, &c) == ORIENT_OK);
    CHECK(orient_imu_error_detail(&imu)[0] == '\0');
    simimu_destroy(s);
    /* Bad arguments are checked early */
    s = simimu_create("mpu9250", const_source, &src);
    c = orient_imu_default_config;
    c.odr_hz = (orient_real)NAN;
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU9250, simimu_bus(s), 0x68, &c) == ORIENT_EINVAL);
    c = orient_imu_default_config;
    c.gyro_range_dps = -1;
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU9250, simimu_bus(s), 0x68, &c) == ORIENT_EINVAL);
    CHECK(orient_imu_open(&imu, ORIENT_IMU_NONE, simimu_bus(s), 0x68, NULL) == ORIENT_EINVAL);
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU9250, NULL, 0x68, NULL) == ORIENT_EINVAL);
    CHECK(orient_imu_open(&imu, ORIENT_IMU_MPU9250, simimu_bus(s), 0x80, NULL) == ORIENT_EINVAL);
    size_t n = 5;
    orient_imu_sample smp;
    memset(&imu, 0, sizeof imu);
    CHECK(orient_imu_read(&imu, &smp, 1, &n) == ORIENT_ESTATE && n == 0); /* never opened */
    simimu_destroy(s);
    CHECK(orient_imu_part_from_name("lsm6dso") == ORIENT_IMU_LSM6DSO);
    CHECK(orient_imu_part_from_name("bogus") == ORIENT_IMU_NONE);
    CHECK(orient_imu_part_from_name(NULL) == ORIENT_IMU_NONE);
    CHECK(strcmp(orient_imu_part_name(ORIENT_IMU_ICM42688), "icm42688") == 0);
}

/* A bus wrapper that fails with a chosen code: the driver passes our codes through (ORIENT_EIO from the
 * board port stays ORIENT_EIO), maps anything else to ORIENT_EBUS, and gives up after 3 attempts. */
typedef struct {
    const orient_bus *inner;
    int rc;
    int left; /* failures still to give; -1: for ever */
    long calls;
} failing_bus;

static int fb_read(void *h, uint8_t addr, uint8_t reg, uint8_t *data, size_t len) {
    failing_bus *f = h;
    f->calls++;
    if (f->left != 0) {
        if (f->left > 0) f->left--;
        return f->rc;
    }
    return f->inner->read_reg(f->inner->handle, addr, reg, data, len);
}

static int fb_write(void *h, uint8_t addr, uint8_t reg, const uint8_t *data, size_t len) {
    failing_bus *f = h;
    f->calls++;
    if (f->left != 0) {
        if (f->left > 0) f->left--;
        return f->rc;
    }
    return f->inner->write_reg(f->inner->handle, addr, reg, data, len);
}

static void fb_delay(void *h, uint32_t us) {
    failing_bus *f = h;
    f->inner->delay_us(f->inner->handle, us);
}

static void test_bus_codes(void) {
    const_src src = still();
    simimu *s = simimu_create("lsm6dso", const_source, &src);
    failing_bus fb = {simimu_bus(s), ORIENT_EIO, -1, 0};
    orient_bus bus = {fb_write, fb_read, fb_delay, &fb};
    orient_imu imu;
    orient_imu_config c = cfg_default();
    CHECK(orient_imu_open(&imu, ORIENT_IMU_LSM6DSO, &bus, 0x6A, &c) == ORIENT_EIO);
    CHECK(fb.calls == 3);
    fb.rc = 7; /* not an error code of ours */
    fb.calls = 0;
    CHECK(orient_imu_open(&imu, ORIENT_IMU_LSM6DSO, &bus, 0x6A, &c) == ORIENT_EBUS);
    CHECK(fb.calls == 3);
    fb.rc = ORIENT_EIO;
    fb.left = 2; /* two failures, then fine: retried */
    CHECK(orient_imu_open(&imu, ORIENT_IMU_LSM6DSO, &bus, 0x6A, &c) == ORIENT_OK);
    CHECK(orient_imu_get_stats(&imu)->bus_errors == 2);
    simimu_destroy(s);
}

static void test_config_registers(void) {
    const_src src = still();
    orient_imu imu;
    orient_imu_config c = cfg_default();
    c.odr_hz = 200;
    c.gyro_range_dps = 2000;
    c.accel_range_g = 8;
    int rc;
    /* MPU-9250: 1 kHz / (1 + 4) = 200 Hz; DLPF_CFG 2 (92 Hz <= 100 Hz) with FIFO_MODE; FS_SEL 3; AFS_SEL 2;
     * INT: bypass on, DATA_RDY + FIFO_OFLOW; FIFO: gyro xyz + accel; AK8963 16-bit continuous 2. */
    simimu *s = open_board("mpu9250", &src, &imu, &c, &rc);
    CHECK(rc == ORIENT_OK);
    CHECK(simimu_peek(s, 0x68, 0x19) == 4);
    CHECK(simimu_peek(s, 0x68, 0x1A) == 0x42);
    CHECK(simimu_peek(s, 0x68, 0x1B) == 0x18);
    CHECK(simimu_peek(s, 0x68, 0x1C) == 0x10);
    CHECK(simimu_peek(s, 0x68, 0x1D) == 0x02);
    CHECK(simimu_peek(s, 0x68, 0x23) == 0x78);
    CHECK(simimu_peek(s, 0x68, 0x37) == 0x02);
    CHECK(simimu_peek(s, 0x68, 0x38) == 0x11);
    CHECK(simimu_peek(s, 0x68, 0x6A) == 0x40);
    CHECK(simimu_peek(s, 0x68, 0x6B) == 0x01);
    CHECK(simimu_peek(s, 0x0C, 0x0A) == 0x16);
    CHECK_NEAR(orient_imu_rate(&imu), 200, 1e-3);
    CHECK_NEAR(orient_imu_lpf_hz(&imu), 92, 1e-3);
    CHECK_NEAR(orient_imu_mag_rate(&imu), 100, 1e-3);
    simimu_destroy(s);
    /* MPU-6050 at 100 Hz, 500 dps, 4 g, lpf 20 Hz: DIV 9, DLPF_CFG 4, no FIFO_MODE bit, no bypass. */
    c.odr_hz = 100;
    c.gyro_range_dps = 400; /* the smallest range that holds 400 dps: 500 */
    c.accel_range_g = 4;
    c.lpf_hz = 20;
    c.use_mag = false;
    s = open_board("mpu6050", &src, &imu, &c, &rc);
    CHECK(rc == ORIENT_OK);
    CHECK(simimu_peek(s, 0x68, 0x19) == 9);
    CHECK(simimu_peek(s, 0x68, 0x1A) == 0x04);
    CHECK(simimu_peek(s, 0x68, 0x1B) == 0x08);
    CHECK(simimu_peek(s, 0x68, 0x1C) == 0x08);
    CHECK(simimu_peek(s, 0x68, 0x37) == 0x00);
    CHECK_NEAR(orient_imu_gyro_range_dps(&imu), 500, 0);
    CHECK_NEAR(orient_imu_accel_range_g(&imu), 4, 0);
    simimu_destroy(s);
    /* LSM6DSO at 200 Hz -> 208 Hz (code 5), 2000 dps (FS_G 11), 8 g (FS_XL 11), lpf 20 Hz -> LPF2 ODR/10
     * (HPCF_XL 001); CTRL3_C BDU|IF_INC; pulsed data-ready; INT1 gyro DRDY; FIFO BDR 208 Hz both,
     * continuous; LIS3MDL 80 Hz UHP, +-4 gauss, BDU, continuous. */
    c = cfg_default();
    c.odr_hz = 200;
    c.lpf_hz = 20;
    s = open_board("lsm6dso", &src, &imu, &c, &rc);
    CHECK(rc == ORIENT_OK);
    CHECK(simimu_peek(s, 0x6A, 0x10) == 0x5E);
    CHECK(simimu_peek(s, 0x6A, 0x11) == 0x5C);
    CHECK(simimu_peek(s, 0x6A, 0x12) == 0x44);
    CHECK(simimu_peek(s, 0x6A, 0x17) == 0x20);
    CHECK(simimu_peek(s, 0x6A, 0x18) == 0xE2);
    CHECK(simimu_peek(s, 0x6A, 0x0B) == 0x80);
    CHECK(simimu_peek(s, 0x6A, 0x0D) == 0x02);
    CHECK(simimu_peek(s, 0x6A, 0x09) == 0x55);
    CHECK(simimu_peek(s, 0x6A, 0x0A) == 0x06);
    CHECK(simimu_peek(s, 0x1C, 0x20) == 0x7C);
    CHECK(simimu_peek(s, 0x1C, 0x21) == 0x00);
    CHECK(simimu_peek(s, 0x1C, 0x22) == 0x00);
    CHECK(simimu_peek(s, 0x1C, 0x23) == 0x0C);
    CHECK(simimu_peek(s, 0x1C, 0x24) == 0x40);
    CHECK_NEAR(orient_imu_rate(&imu), 208, 1e-3);
    CHECK_NEAR(orient_imu_lpf_hz(&imu), 20.8, 1e-3);
    simimu_destroy(s);
    /* ICM-42688 at 200 Hz (code 7), 2000 dps (FS 0), 8 g (FS 1); UI filter ODR/4 (default); INT1 pulsed
     * push-pull active high; DRDY to INT1; FIFO accel+gyro+temp, stream; low-noise mode; QMC5883L 100 Hz. */
    c = cfg_default();
    s = open_board("icm42688+qmc5883l", &src, &imu, &c, &rc);
    CHECK(rc == ORIENT_OK);
    CHECK(simimu_peek(s, 0x68, 0x4F) == 0x07);
    CHECK(simimu_peek(s, 0x68, 0x50) == 0x27);
    CHECK(simimu_peek(s, 0x68, 0x52) == 0x11);
    CHECK(simimu_peek(s, 0x68, 0x14) == 0x03);
    CHECK(simimu_peek(s, 0x68, 0x65) == 0x08);
    CHECK(simimu_peek(s, 0x68, 0x5F) == 0x07);
    CHECK(simimu_peek(s, 0x68, 0x16) == 0x40);
    CHECK(simimu_peek(s, 0x68, 0x4E) == 0x0F);
    CHECK(simimu_peek(s, 0x0D, 0x09) == 0x09);
    CHECK(simimu_peek(s, 0x0D, 0x0B) == 0x01);
    CHECK_NEAR(orient_imu_lpf_hz(&imu), 50, 1e-3);
    simimu_destroy(s);
}

/* A known sample in -> the same SI value out within one LSB; raw bytes in the part's byte order. */
static void test_scaling(void) {
    for (size_t b = 0; b < NBOARDS; b++) {
        for (int fifo = 0; fifo < 2; fifo++) {
            const_src src = still();
            src.in.gyr.x = ORIENT_R(0.5);
            src.in.gyr.y = ORIENT_R(-1.0);
            src.in.gyr.z = ORIENT_R(2.0);
            src.in.acc.x = ORIENT_R(1.0);
            src.in.acc.y = ORIENT_R(-2.0);
            src.in.acc.z = ORIENT_R(9.80665);
            orient_imu imu;
            orient_imu_config c = cfg_default();
            c.use_fifo = fifo != 0;
            c.use_mag = has_mag(boards[b]);
            int rc;
            simimu *s = open_board(boards[b], &src, &imu, &c, &rc);
            if (!s) continue;
            CHECK_MSG(rc == ORIENT_OK, "%s: %d", boards[b], rc);
            orient_imu_sample out[64];
            size_t got = 0;
            bool seen_mag = false;
            orient_vec3 mag = {0, 0, 0};
            for (int step = 0; step < 40; step++) { /* 200 ms */
                simimu_advance(s, simimu_time(s) + 0.005);
                size_t n = 0;
                rc = orient_imu_read(&imu, out, 64, &n);
                CHECK_MSG(rc == ORIENT_OK, "%s fifo=%d read %d", boards[b], fifo, rc);
                for (size_t i = 0; i < n; i++) {
                    got++;
                    if (out[i].has_mag) {
                        seen_mag = true;
                        mag = out[i].mag;
                    }
                    orient_real gl = imu.fixed.gyro_scale, al = imu.fixed.accel_scale;
                    CHECK_NEAR(out[i].gyr.x, 0.5, gl);
                    CHECK_NEAR(out[i].gyr.y, -1.0, gl);
                    CHECK_NEAR(out[i].gyr.z, 2.0, gl);
                    CHECK_NEAR(out[i].acc.x, 1.0, al);
                    CHECK_NEAR(out[i].acc.y, -2.0, al);
                    CHECK_NEAR(out[i].acc.z, 9.80665, al);
                    if (out[i].has_temp) CHECK_NEAR(out[i].temp_c, 30, 0.6);
                }
            }
            CHECK_MSG(got >= 35 && got <= 41, "%s fifo=%d: %zu samples in 200 ms at 200 Hz", boards[b], fifo, got);
            if (has_mag(boards[b])) {
                CHECK_MSG(seen_mag, "%s: no magnetometer sample", boards[b]);
                orient_real ml = imu.fixed.mag_scale[0];
                CHECK_NEAR(mag.x, 20, ml);
                CHECK_NEAR(mag.y, 5, ml);
                CHECK_NEAR(mag.z, -40, ml);
            }
            simimu_destroy(s);
        }
    }
    /* Raw bytes, worked by hand: MPU +-2000 dps, 16.4 LSB/dps: 0.5 rad/s = 28.648 dps -> 470 = 0x01D6,
     * big-endian at GYRO_XOUT_H; -1 rad/s -> -940 = 0xFC54. LSM6DSO 70 mdps/LSB: 0.5 rad/s -> 409 =
     * 0x0199 little-endian at OUTX_L_G. ICM-42688 at 0x25 big-endian like the MPU. AK8963 16-bit with
     * ASA 0xB0/0xB4/0xA5 (see sim): AK x = MPU y = 5 uT -> 5 / (0.15 * (1 + 52 * 0.5 / 128)) = 27.7 -> 28. */
    const_src src = still();
    src.in.gyr.x = ORIENT_R(0.5);
    src.in.gyr.y = ORIENT_R(-1.0);
    orient_imu imu;
    orient_imu_config c = cfg_default();
    int rc;
    simimu *s = open_board("mpu9250", &src, &imu, &c, &rc);
    simimu_advance(s, simimu_time(s) + 0.02);
    CHECK(simimu_peek(s, 0x68, 0x43) == 0x01 && simimu_peek(s, 0x68, 0x44) == 0xD6);
    CHECK(simimu_peek(s, 0x68, 0x45) == 0xFC && simimu_peek(s, 0x68, 0x46) == 0x54);
    CHECK(simimu_peek(s, 0x0C, 0x03) == 28 && simimu_peek(s, 0x0C, 0x04) == 0);
    simimu_destroy(s);
    s = open_board("lsm6dso", &src, &imu, &c, &rc);
    simimu_advance(s, simimu_time(s) + 0.02);
    CHECK(simimu_peek(s, 0x6A, 0x22) == 0x99 && simimu_peek(s, 0x6A, 0x23) == 0x01);
    simimu_destroy(s);
    s = open_board("icm42688", &src, &imu, &c, &rc);
    simimu_advance(s, simimu_time(s) + 0.02);
    CHECK(simimu_peek(s, 0x68, 0x25) == 0x01 && simimu_peek(s, 0x68, 0x26) == 0xD6);
    simimu_destroy(s);
}

static void test_saturation(void) {
    const char *names[] = {"mpu9250", "lsm6dso", "icm42688"};
    for (int b = 0; b < 3; b++) {
        const_src src = still();
        src.in.gyr.x = 50;   /* 2865 dps, beyond 2000 */
        src.in.gyr.y = -50;
        src.in.acc.x = (orient_real)(20 * G0); /* beyond 8 g */
        src.in.acc.y = (orient_real)(-20 * G0);
        orient_imu imu;
        orient_imu_config c = cfg_default();
        c.use_mag = false;
        int rc;
        simimu *s = open_board(names[b], &src, &imu, &c, &rc);
        CHECK(rc == ORIENT_OK);
        simimu_advance(s, simimu_time(s) + 0.05);
        orient_imu_raw raw[32];
        size_t n = 0;
        CHECK(orient_imu_read_raw(&imu, raw, 32, &n) == ORIENT_OK);
        CHECK_MSG(n > 0, "%s", names[b]);
        /* the ICM-42688 keeps -32768 as its "invalid sample" marker, so it saturates at -32767 */
        int16_t lo = strcmp(names[b], "icm42688") == 0 ? -32767 : -32768;
        for (size_t i = 0; i < n; i++) {
            CHECK(raw[i].gyr[0] == 32767 && raw[i].gyr[1] == lo);
            CHECK(raw[i].acc[0] == 32767 && raw[i].acc[1] == lo);
        }
        if (n > 0) { /* full scale in SI: the range, up to the headroom of the nominal sensitivity
                      * (LSM6DSO: 32767 x 70 mdps = 2294 dps; 32767 x 0.244 mg = 8.0 g) */
            orient_imu_sample smp = orient_imu_convert(&imu, &raw[0]);
            double fs_dps = (double)smp.gyr.x / DEG, fs_g = (double)smp.acc.x / G0;
            CHECK_MSG(fs_dps > 1990 && fs_dps < 2300, "%s %g dps", names[b], fs_dps);
            CHECK_MSG(fs_g > 7.95 && fs_g < 8.05, "%s %g g", names[b], fs_g);
        }
        simimu_destroy(s);
    }
}

static void test_fifo_bursts(void) {
    /* max_burst 36 bytes: 3 MPU records / 5 LSM words / 2 ICM packets per transfer; 100 ms at 200 Hz */
    const char *names[] = {"mpu9250", "lsm6dso", "icm42688"};
    for (int b = 0; b < 3; b++) {
        const_src src = still();
        src.in.gyr.z = ORIENT_R(0.25);
        orient_imu imu;
        orient_imu_config c = cfg_default();
        c.use_mag = false;
        c.max_burst = 36;
        int rc;
        simimu *s = open_board(names[b], &src, &imu, &c, &rc);
        CHECK(rc == ORIENT_OK);
        orient_imu_sample out[64];
        size_t n = 0;
        (void)orient_imu_read(&imu, out, 64, &n); /* empty what the start-up left */
        simimu_advance(s, simimu_time(s) + 0.1);
        simimu_counters before = simimu_get_counters(s);
        size_t got = drain(&imu, out, 64, &rc);
        simimu_counters after = simimu_get_counters(s);
        CHECK_MSG(rc == ORIENT_OK, "%s %d", names[b], rc);
        CHECK_MSG(got >= 19 && got <= 22, "%s: %zu samples", names[b], got);
        for (size_t i = 0; i < got; i++) CHECK_NEAR(out[i].gyr.z, 0.25, imu.fixed.gyro_scale);
        /* several bursts, not one transfer per byte or per sample */
        uint64_t xfers = after.transfers - before.transfers;
        CHECK_MSG(xfers >= 8 && xfers <= 40, "%s: %llu transfers", names[b], (unsigned long long)xfers);
        /* small max: the rest stays in the FIFO for the next call */
        simimu_advance(s, simimu_time(s) + 0.05);
        CHECK(orient_imu_read(&imu, out, 4, &n) == ORIENT_OK && n == 4);
        CHECK(orient_imu_read(&imu, out, 64, &n) == ORIENT_OK && n >= 5 && n <= 8);
        simimu_destroy(s);
    }
}

static void test_fifo_overflow(void) {
    const char *names[] = {"mpu6050", "mpu9250", "lsm6dso", "icm42688"};
    for (int b = 0; b < 4; b++) {
        for (int injected = 0; injected < 2; injected++) {
            const_src src = still();
            src.in.gyr.y = ORIENT_R(-0.75);
            orient_imu imu;
            orient_imu_config c = cfg_default();
            c.use_mag = false;
            int rc;
            simimu *s = open_board(names[b], &src, &imu, &c, &rc);
            CHECK(rc == ORIENT_OK);
            orient_imu_sample out[300];
            size_t n = 0;
            (void)orient_imu_read(&imu, out, 300, &n);
            if (injected) {
                simimu_advance(s, simimu_time(s) + 0.02);
                simimu_inject(s, SIMIMU_FAULT_FIFO_OVERFLOW, 0);
            } else {
                simimu_advance(s, simimu_time(s) + 3.0); /* 600 samples: more than any FIFO holds */
            }
            size_t got = 0;
            int first = ORIENT_OK;
            for (int i = 0; i < 64; i++) {
                rc = orient_imu_read(&imu, out + got, 300 - got, &n);
                got += n;
                if (rc != ORIENT_OK) {
                    first = rc;
                    break;
                }
                if (n == 0) break;
            }
            CHECK_MSG(first == ORIENT_EOVERFLOW, "%s injected=%d: %d", names[b], injected, first);
            CHECK(orient_imu_get_stats(&imu)->overflows == 1);
            /* what was returned is valid and the newest (the MPU family keeps its oldest records: none) */
            for (size_t i = 0; i < got; i++) CHECK_NEAR(out[i].gyr.y, -0.75, imu.fixed.gyro_scale);
            if (strncmp(names[b], "mpu", 3) == 0) CHECK(got == 0);
            else CHECK_MSG(got > 20, "%s: %zu", names[b], got);
            /* recovered: the next 50 ms read back normally */
            (void)orient_imu_read(&imu, out, 300, &n);
            simimu_advance(s, simimu_time(s) + 0.05);
            got = drain(&imu, out, 300, &rc);
            CHECK_MSG(rc == ORIENT_OK && got >= 9 && got <= 12, "%s after overflow: rc %d, %zu", names[b], rc, got);
            for (size_t i = 0; i < got; i++) CHECK_NEAR(out[i].gyr.y, -0.75, imu.fixed.gyro_scale);
            simimu_destroy(s);
        }
    }
}

/* After an overflow, LSM6DSO and ICM-42688 return the newest samples (their values say when they were
 * taken: up to the time of the read). */
static void test_overflow_newest(void) {
    const char *names[] = {"lsm6dso", "icm42688"};
    for (int b = 0; b < 2; b++) {
        ramp_src src;
        src.base = still();
        src.ramp = 0.1;
        simimu *s = simimu_create(names[b], ramp_source, &src);
        orient_imu imu;
        orient_imu_config c = cfg_default();
        c.use_mag = false;
        CHECK(orient_imu_open(&imu, simimu_part(s), simimu_bus(s), simimu_addr(s), &c) == ORIENT_OK);
        simimu_advance(s, 3.0);
        orient_imu_sample out[300];
        size_t n = 0;
        CHECK(orient_imu_read(&imu, out, 300, &n) == ORIENT_EOVERFLOW);
        CHECK(n >= 30); /* orient_imu_read reads in chunks of 32: the newest chunk */
        if (n > 0) {
            double t_last = (double)out[n - 1].gyr.z / src.ramp;
            double t_first = (double)out[0].gyr.z / src.ramp;
            CHECK_MSG(fabs(t_last - 3.0) < 0.02, "%s: newest sample from t = %.3f", names[b], t_last);
            CHECK_NEAR(t_last - t_first, (double)(n - 1) / (double)orient_imu_rate(&imu), 0.03);
        }
        simimu_destroy(s);
    }
}

/* A sensor whose oscillator runs 0.2 % fast: its data-ready edges come 0.2 % more often on the true
 * clock, while its own timestamps still step by the nominal period (the ICM-42688 timestamp counts the
 * sensor clock, which lets a host estimate the skew). */
static void test_clock_error(void) {
    const_src src = still();
    simimu *s = simimu_create("icm42688", const_source, &src);
    CHECK(simimu_set_clock_error(s, 2000) == ORIENT_OK);
    CHECK(simimu_set_clock_error(s, (double)NAN) == ORIENT_EINVAL && simimu_set_clock_error(s, 2e5) == ORIENT_EINVAL);
    orient_imu imu;
    orient_imu_config c = cfg_default();
    c.use_mag = false;
    c.odr_hz = 1000;
    CHECK(orient_imu_open(&imu, simimu_part(s), simimu_bus(s), simimu_addr(s), &c) == ORIENT_OK);
    orient_imu_sample out[64];
    size_t n;
    (void)orient_imu_read(&imu, out, 64, &n);
    double t0 = simimu_next_drdy(s), t = t0;
    uint64_t ts0 = 0, ts = 0;
    int k;
    for (k = 0; k < 1000; k++) {
        t = simimu_next_drdy(s);
        simimu_advance(s, t);
        CHECK(orient_imu_read(&imu, out, 64, &n) == ORIENT_OK && n == 1);
        if (k == 0) ts0 = out[0].time_us;
        ts = out[0].time_us;
    }
    CHECK_NEAR((t - t0) / (k - 1), 1e-3 / 1.002, 1e-9); /* true period */
    CHECK_NEAR((double)(ts - ts0) / (k - 1), 1000, 0.01); /* sensor-clock period */
    simimu_destroy(s);
}

static void test_drdy_timing(void) {
    const char *names[] = {"mpu6050", "mpu9250", "lsm6dso", "icm42688"};
    const double rates[] = {100, 500, 104, 1000};
    for (int b = 0; b < 4; b++) {
        const_src src = still();
        orient_imu imu;
        orient_imu_config c = cfg_default();
        c.use_mag = false;
        c.odr_hz = (orient_real)rates[b];
        int rc;
        simimu *s = open_board(names[b], &src, &imu, &c, &rc);
        CHECK(rc == ORIENT_OK);
        CHECK_NEAR(orient_imu_rate(&imu), rates[b], 1e-3);
        double period = 1.0 / rates[b];
        /* edge to edge with next_drdy: each is one period after the previous */
        double prev = -1;
        bool regular = true;
        uint64_t e0 = simimu_drdy_edges(s);
        for (int i = 0; i < 50; i++) {
            double t = simimu_next_drdy(s);
            if (t < 0) {
                regular = false;
                break;
            }
            simimu_advance(s, t);
            if (simimu_drdy(s) != 1) regular = false;
            if (prev >= 0 && fabs(t - prev - period) > 1e-6) regular = false;
            prev = t;
            simimu_advance(s, t + 20e-6); /* still inside the pulse */
            if (simimu_drdy(s) != 1) regular = false;
            simimu_advance(s, t + 150e-6); /* after it (50, 75, 100 us pulses) */
            if (rates[b] < 5000 && simimu_drdy(s) != 0) regular = false;
        }
        CHECK_MSG(regular, "%s: irregular data-ready", names[b]);
        CHECK(simimu_drdy_edges(s) - e0 == 50);
        /* over 1 s of simulated time: rate edges */
        e0 = simimu_drdy_edges(s);
        simimu_advance(s, simimu_time(s) + 1.0);
        double edges = (double)(simimu_drdy_edges(s) - e0);
        CHECK_MSG(fabs(edges - rates[b]) <= 1, "%s: %g edges in 1 s", names[b], edges);
        simimu_destroy(s);
    }
}

static int line_of(void *ctx) { return simimu_drdy((const simimu *)ctx); }

static void test_faults(void) {
    const_src src = still();
    src.in.gyr.x = ORIENT_R(0.3);
    orient_imu imu;
    orient_imu_config c = cfg_default();
    int rc;
    orient_imu_sample out[128];
    size_t n;
    for (size_t b = 0; b < NBOARDS; b++) {
        c.use_mag = has_mag(boards[b]);
        simimu *s = open_board(boards[b], &src, &imu, &c, &rc);
        CHECK(rc == ORIENT_OK);
        (void)orient_imu_read(&imu, out, 128, &n);
        /* One NACK: retried, no error */
        uint32_t e0 = orient_imu_get_stats(&imu)->bus_errors;
        simimu_advance(s, simimu_time(s) + 0.02);
        simimu_inject(s, SIMIMU_FAULT_NACK, 1);
        rc = orient_imu_read(&imu, out, 128, &n);
        CHECK_MSG(rc == ORIENT_OK && n >= 3, "%s one NACK: rc %d n %zu", boards[b], rc, n);
        CHECK(orient_imu_get_stats(&imu)->bus_errors == e0 + 1);
        /* A part that keeps NACKing: reported, bounded */
        simimu_inject(s, SIMIMU_FAULT_NACK, 0);
        simimu_counters k0 = simimu_get_counters(s);
        rc = orient_imu_read(&imu, out, 128, &n);
        simimu_counters k1 = simimu_get_counters(s);
        CHECK_MSG(rc == ORIENT_EBUS && n == 0, "%s NACK forever: %d", boards[b], rc);
        CHECK(strstr(orient_imu_error_detail(&imu), "bus transfer failed") != NULL);
        CHECK(k1.transfers - k0.transfers <= 3);
        rc = orient_imu_open(&imu, simimu_part(s), simimu_bus(s), simimu_addr(s), &c);
        CHECK(rc == ORIENT_EBUS);
        simimu_clear_faults(s);
        rc = orient_imu_open(&imu, simimu_part(s), simimu_bus(s), simimu_addr(s), &c);
        CHECK(rc == ORIENT_OK);
        (void)orient_imu_read(&imu, out, 128, &n);
        /* Short read during a FIFO burst: reported, FIFO realigned, next reads correct */
        simimu_advance(s, simimu_time(s) + 0.05);
        bool short_seen = false;
        for (int k = 0; k < 3 && !short_seen; k++) { /* the cut lands on the k-th transfer of the read */
            simimu_inject(s, SIMIMU_FAULT_NACK, (uint32_t)k); /* shift it past status reads */
            simimu_inject(s, SIMIMU_FAULT_SHORT_READ, 1);
            rc = orient_imu_read(&imu, out, 128, &n);
            simimu_clear_faults(s);
            if (rc == ORIENT_EBUS) short_seen = true;
            for (size_t i = 0; i < n; i++) CHECK_NEAR(out[i].gyr.x, 0.3, imu.fixed.gyro_scale);
        }
        CHECK_MSG(short_seen, "%s: no FIFO read was cut short", boards[b]);
        simimu_advance(s, simimu_time(s) + 0.05);
        size_t got = drain(&imu, out, 128, &rc);
        CHECK_MSG(rc == ORIENT_OK && got >= 8, "%s after short read: rc %d n %zu", boards[b], rc, got);
        for (size_t i = 0; i < got; i++) CHECK_NEAR(out[i].gyr.x, 0.3, imu.fixed.gyro_scale);
        /* The sensor resets itself: found, configured again, reported once, then normal */
        simimu_inject(s, SIMIMU_FAULT_RESET, 0);
        simimu_advance(s, simimu_time(s) + 0.05);
        int seen = ORIENT_OK;
        for (int i = 0; i < 8 && seen == ORIENT_OK; i++) {
            rc = orient_imu_read(&imu, out, 128, &n);
            if (rc != ORIENT_OK) seen = rc;
            simimu_advance(s, simimu_time(s) + 0.01);
        }
        CHECK_MSG(seen == ORIENT_ESTATE, "%s reset: %d", boards[b], seen);
        CHECK(strstr(orient_imu_error_detail(&imu), "reset itself") != NULL);
        CHECK(orient_imu_get_stats(&imu)->resets == 1);
        simimu_advance(s, simimu_time(s) + 0.05);
        got = drain(&imu, out, 128, &rc);
        CHECK_MSG(rc == ORIENT_OK && got >= 8, "%s after reset: rc %d n %zu", boards[b], rc, got);
        for (size_t i = 0; i < got; i++) CHECK_NEAR(out[i].gyr.x, 0.3, imu.fixed.gyro_scale);
        /* Data-ready stuck low / high: a bounded wait times out and says which level */
        int level = -1;
        CHECK(orient_imu_wait_drdy(&imu, line_of, s, 10, 20000, &level) == ORIENT_OK);
        simimu_inject(s, SIMIMU_FAULT_DRDY_STUCK_LOW, 0);
        CHECK(orient_imu_wait_drdy(&imu, line_of, s, 10, 20000, &level) == ORIENT_ETIMEOUT && level == 0);
        CHECK(simimu_next_drdy(s) < 0);
        simimu_inject(s, SIMIMU_FAULT_DRDY_STUCK_HIGH, 0);
        CHECK(orient_imu_wait_drdy(&imu, line_of, s, 10, 20000, &level) == ORIENT_ETIMEOUT && level == 1);
        simimu_clear_faults(s);
        CHECK(orient_imu_wait_drdy(&imu, line_of, s, 10, 20000, &level) == ORIENT_OK);
        orient_imu_close(&imu);
        simimu_destroy(s);
    }
}

static void test_icm_timestamps(void) {
    const_src src = still();
    orient_imu imu;
    orient_imu_config c = cfg_default();
    c.use_mag = false;
    c.odr_hz = 1000;
    int rc;
    simimu *s = open_board("icm42688", &src, &imu, &c, &rc);
    CHECK(rc == ORIENT_OK);
    orient_imu_sample out[64];
    size_t n;
    (void)orient_imu_read(&imu, out, 64, &n);
    uint64_t prev = 0;
    bool have = false, steady = true;
    size_t total = 0;
    for (int step = 0; step < 100; step++) { /* 200 ms: three wraps of the 16-bit us counter */
        simimu_advance(s, simimu_time(s) + 0.002);
        rc = orient_imu_read(&imu, out, 64, &n);
        CHECK(rc == ORIENT_OK);
        for (size_t i = 0; i < n; i++) {
            CHECK(out[i].has_time);
            if (have && out[i].time_us - prev != 1000) steady = false;
            prev = out[i].time_us;
            have = true;
            total++;
        }
    }
    CHECK(steady);
    CHECK(total >= 198 && total <= 201);
    CHECK(prev > 190000); /* unwrapped past 65535 us */
    /* monotonic across an overflow and a self-reset of the part */
    bool mono = true;
    for (int phase = 0; phase < 2; phase++) {
        simimu_inject(s, phase == 0 ? SIMIMU_FAULT_FIFO_OVERFLOW : SIMIMU_FAULT_RESET, 0);
        for (int step = 0; step < 20; step++) {
            simimu_advance(s, simimu_time(s) + 0.002);
            rc = orient_imu_read(&imu, out, 64, &n);
            CHECK(rc == ORIENT_OK || rc == ORIENT_EOVERFLOW || rc == ORIENT_ESTATE);
            for (size_t i = 0; i < n; i++) {
                if (out[i].time_us < prev) mono = false; /* (injected overflow: copies, equal times) */
                prev = out[i].time_us;
            }
        }
    }
    CHECK(mono);
    simimu_destroy(s);
}

static bool mat_near(orient_mat3 a, orient_mat3 b, double tol) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            if (fabs((double)(a.m[i][j] - b.m[i][j])) > tol) return false;
    return true;
}

static void test_mounting(void) {
    orient_mat3 r[ORIENT_MOUNT_COUNT];
    for (int i = 0; i < ORIENT_MOUNT_COUNT; i++) {
        CHECK(orient_mount_from_name(orient_mount_names[i], &r[i]) == ORIENT_OK);
        CHECK_NEAR(orient_mat3_det(r[i]), 1, 1e-6);
        orient_mat3 rt = orient_mat3_mul(r[i], orient_mat3_transpose(r[i]));
        CHECK(mat_near(rt, orient_mat3_identity(), 1e-6));
        char name[7];
        CHECK(orient_mount_name(r[i], name) == ORIENT_OK && strcmp(name, orient_mount_names[i]) == 0);
        for (int j = 0; j < i; j++) CHECK_MSG(!mat_near(r[i], r[j], 0.5), "%d == %d", i, j);
    }
    /* All 48 signed permutations: the 24 mirror images are rejected. */
    int accepted = 0;
    const char *ax[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    for (int a = 0; a < 6; a++)
        for (int b = 0; b < 6; b++)
            for (int c = 0; c < 6; c++) {
                char nm[7];
                memcpy(nm, ax[a], 2);
                memcpy(nm + 2, ax[b], 2);
                memcpy(nm + 4, ax[c], 2);
                nm[6] = 0;
                orient_mat3 m;
                if (orient_mount_from_name(nm, &m) == ORIENT_OK) accepted++;
            }
    CHECK(accepted == 24);
    const char *bad[] = {"", "+x+y", "+x+x+z", "+a+y+z", "+x+y+z ", "x+y+z", "+y+x+z", "*x+y+z"};
    orient_mat3 m;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) CHECK_MSG(orient_mount_from_name(bad[i], &m) == ORIENT_EINVAL, "%s", bad[i]);
    CHECK(orient_mount_from_name(NULL, &m) == ORIENT_EINVAL);
    /* "-y+x+z": sensor x lies along body y, i.e. 90 deg about z; the same as that quaternion. */
    CHECK(orient_mount_from_name("-y+x+z", &m) == ORIENT_OK);
    orient_vec3 ex = {1, 0, 0};
    orient_vec3 v = orient_mat3_mul_vec(m, ex);
    CHECK_NEAR(v.x, 0, 1e-6);
    CHECK_NEAR(v.y, 1, 1e-6);
    CHECK_NEAR(v.z, 0, 1e-6);
    orient_mat3 mq;
    CHECK(orient_mount_parse("0.70710678, 0, 0, 0.70710678", &mq) == ORIENT_OK);
    CHECK(mat_near(m, mq, 1e-5));
    CHECK(orient_mount_parse("-y+x+z", &mq) == ORIENT_OK && mat_near(m, mq, 0));
    CHECK(orient_mount_parse("2,0,0,0", &mq) == ORIENT_OK && mat_near(mq, orient_mat3_identity(), 1e-6));
    char name[7];
    CHECK(orient_mount_parse("0.9238795,0,0,0.3826834", &mq) == ORIENT_OK); /* 45 deg: not axis-aligned */
    CHECK(orient_mount_name(mq, name) == ORIENT_ENOTSUP);
    const char *badq[] = {"0,0,0,0", "1,2,3", "nan,0,0,0", "1,0,0,0,5", "1;0;0;0", "1,0,0,0x", "inf,0,0,0"};
    for (size_t i = 0; i < sizeof badq / sizeof badq[0]; i++) CHECK_MSG(orient_mount_parse(badq[i], &mq) == ORIENT_EINVAL, "%s", badq[i]);
}

static void test_calibration(void) {
    orient_calib c = orient_calib_identity();
    orient_imu_sample s;
    memset(&s, 0, sizeof s);
    s.gyr = (orient_vec3){ORIENT_R(0.11), ORIENT_R(-0.2), ORIENT_R(0.3)};
    s.acc = (orient_vec3){ORIENT_R(1.5), ORIENT_R(-0.5), ORIENT_R(10.0)};
    s.mag = (orient_vec3){30, -10, -40};
    s.has_mag = true;
    s.temp_c = 21;
    orient_imu_sample o = orient_calib_apply(&c, s);
    CHECK_NEAR(o.gyr.x, 0.11, 1e-7);
    CHECK_NEAR(o.acc.z, 10.0, 1e-6);
    CHECK_NEAR(o.mag.y, -10, 1e-6);
    /* gyro bias; accel offset + scale/misalignment; mag hard + soft iron; then mounting "-y+x+z" */
    c.gyr.offset = (orient_vec3){ORIENT_R(0.01), ORIENT_R(-0.02), ORIENT_R(0.03)};
    c.acc.offset = (orient_vec3){ORIENT_R(0.5), ORIENT_R(0.5), ORIENT_R(0.2)};
    c.acc.m = (orient_mat3){{{ORIENT_R(1.01), ORIENT_R(0.02), 0}, {0, ORIENT_R(0.99), 0}, {0, 0, ORIENT_R(1.0)}}};
    c.mag.offset = (orient_vec3){10, -20, 0};
    c.mag.m = (orient_mat3){{{2, 0, 0}, {0, ORIENT_R(0.5), 0}, {0, 0, 1}}};
    CHECK(orient_mount_from_name("-y+x+z", &c.mount) == ORIENT_OK);
    o = orient_calib_apply(&c, s);
    /* gyro: (0.10, -0.18, 0.27) -> body (0.18, 0.10, 0.27) */
    CHECK_NEAR(o.gyr.x, 0.18, 1e-6);
    CHECK_NEAR(o.gyr.y, 0.10, 1e-6);
    CHECK_NEAR(o.gyr.z, 0.27, 1e-6);
    /* accel: v - off = (1.0, -1.0, 9.8); M v = (1.01 - 0.02, -0.99, 9.8) = (0.99, -0.99, 9.8) -> body (0.99, 0.99, 9.8) */
    CHECK_NEAR(o.acc.x, 0.99, 1e-5);
    CHECK_NEAR(o.acc.y, 0.99, 1e-5);
    CHECK_NEAR(o.acc.z, 9.8, 1e-5);
    /* mag: (20, 10, -40) -> (40, 5, -40) -> body (-5, 40, -40) */
    CHECK_NEAR(o.mag.x, -5, 1e-5);
    CHECK_NEAR(o.mag.y, 40, 1e-5);
    CHECK_NEAR(o.mag.z, -40, 1e-5);
    CHECK(o.has_mag && (double)o.temp_c > 20.9);
    /* without a magnetometer reading the mag fields pass through untouched */
    s.has_mag = false;
    o = orient_calib_apply(&c, s);
    CHECK(!o.has_mag && fabs((double)(o.mag.x - 30)) < 1e-9);
    /* mounting preserves vector length (a rotation) for an arbitrary quaternion too */
    c = orient_calib_identity();
    orient_quat q = orient_quat_normalize(orient_quat_make(ORIENT_R(0.3), ORIENT_R(-0.5), ORIENT_R(0.7), ORIENT_R(0.2)));
    CHECK(orient_mount_from_quat(q, &c.mount) == ORIENT_OK);
    s.acc = (orient_vec3){3, 4, 12};
    o = orient_calib_apply(&c, s);
    orient_vec3 w = orient_quat_rotate(q, s.acc);
    CHECK_NEAR(o.acc.x, w.x, 1e-5);
    CHECK_NEAR(o.acc.y, w.y, 1e-5);
    CHECK_NEAR(o.acc.z, w.z, 1e-5);
    CHECK_NEAR(sqrt((double)(o.acc.x * o.acc.x + o.acc.y * o.acc.y + o.acc.z * o.acc.z)), 13, 1e-4);
}


/* Magnetometer overflow: AK8963 HOFL (|x|+|y|+|z| >= 4912 uT) and QMC5883L OVL (beyond 2 G) readings are
 * discarded and counted, never returned as a field. */
static void test_mag_overflow(void) {
    const char *names[] = {"mpu9250", "lsm6dso+qmc5883l"};
    for (int b = 0; b < 2; b++) {
        const_src src = still();
        src.in.mag.x = 3000;
        src.in.mag.y = 2500;
        orient_imu imu;
        orient_imu_config c = cfg_default();
        int rc;
        simimu *s = open_board(names[b], &src, &imu, &c, &rc);
        CHECK(rc == ORIENT_OK);
        orient_imu_sample out[64];
        size_t n;
        bool any_mag = false;
        for (int i = 0; i < 20; i++) {
            simimu_advance(s, simimu_time(s) + 0.01);
            CHECK(orient_imu_read(&imu, out, 64, &n) == ORIENT_OK);
            for (size_t k = 0; k < n; k++) any_mag |= out[k].has_mag;
        }
        CHECK_MSG(!any_mag, "%s returned an overflowed field", names[b]);
        CHECK_MSG(orient_imu_get_stats(&imu)->mag_overflows >= 10, "%s: %u", names[b],
                  (unsigned)orient_imu_get_stats(&imu)->mag_overflows);
        src.in.mag.x = 25; /* back in range: fields again */
        src.in.mag.y = 0;
        for (int i = 0; i < 5; i++) {
            simimu_advance(s, simimu_time(s) + 0.02);
            CHECK(orient_imu_read(&imu, out, 64, &n) == ORIENT_OK);
            for (size_t k = 0; k < n; k++)
                if (out[k].has_mag) {
                    any_mag = true;
                    CHECK_NEAR(out[k].mag.x, 25, imu.fixed.mag_scale[0]);
                }
        }
        CHECK(any_mag);
        simimu_destroy(s);
    }
}

/* End to end: a constant-rate rotation with exact truth, as trace rows -> simulated MPU-9250 + AK8963 ->
 * driver -> strapdown integration. Integrated attitude, accelerometer and field follow the truth. */
static void test_end_to_end(void) {
    enum { NROWS = 2001 };
    static orient_sim_row rows[NROWS];
    const orient_vec3 w = {ORIENT_R(0.3), ORIENT_R(-0.2), ORIENT_R(0.5)};
    const orient_vec3 g_world = {0, 0, (orient_real)G0}, b_world = {0, 20, -40};
    for (int i = 0; i < NROWS; i++) {
        double t = 0.001 * i;
        orient_quat q = orient_quat_exp(orient_vec3_make(w.x * (orient_real)t, w.y * (orient_real)t, w.z * (orient_real)t));
        orient_quat qc = orient_quat_conj(q); /* world -> body */
        memset(&rows[i], 0, sizeof rows[i]);
        rows[i].t = t;
        rows[i].in.gyr = w;
        rows[i].in.acc = orient_quat_rotate(qc, g_world);
        rows[i].in.mag = orient_quat_rotate(qc, b_world);
        rows[i].in.has_mag = true;
        rows[i].in.temp_c = 25;
    }
    orient_sim_table tb = {rows, NROWS, 0, 0, false};
    simimu *s = simimu_create("mpu9250", orient_sim_table_source, &tb);
    orient_imu imu;
    orient_imu_config c = cfg_default();
    c.odr_hz = 200;
    CHECK(orient_imu_open(&imu, simimu_part(s), simimu_bus(s), simimu_addr(s), &c) == ORIENT_OK);
    orient_imu_sample buf[64];
    size_t n = 0;
    (void)orient_imu_read(&imu, buf, 64, &n);
    bool first = true;
    double t0 = 0, tl = 0, worst_acc = 0, worst_mag = 0;
    orient_quat q = orient_quat_identity(), q0 = q;
    int mags = 0, samples = 0;
    while (!simimu_source_ended(s) && simimu_time(s) < 1.9) {
        double t = simimu_next_drdy(s);
        if (t < 0) break;
        simimu_advance(s, t);
        CHECK(orient_imu_read(&imu, buf, 64, &n) == ORIENT_OK && n == 1);
        for (size_t k = 0; k < n; k++) {
            orient_quat qt = orient_quat_exp(orient_vec3_make(w.x * (orient_real)t, w.y * (orient_real)t, w.z * (orient_real)t));
            if (first) {
                q = q0 = qt; /* start from the truth at the first sample */
                t0 = t;
                first = false;
            } else {
                q = orient_quat_integrate(q, buf[k].gyr, (orient_real)(t - tl));
            }
            tl = t;
            samples++;
            orient_vec3 a_true = orient_quat_rotate(orient_quat_conj(qt), g_world);
            double ea = (double)orient_vec3_norm(orient_vec3_sub(buf[k].acc, a_true));
            if (ea > worst_acc) worst_acc = ea;
            if (buf[k].has_mag) {
                mags++;
                orient_vec3 m_true = orient_quat_rotate(orient_quat_conj(qt), b_world);
                double em = (double)orient_vec3_norm(orient_vec3_sub(buf[k].mag, m_true));
                if (em > worst_mag) worst_mag = em;
            }
        }
    }
    orient_quat q_true = orient_quat_exp(orient_vec3_make(w.x * (orient_real)tl, w.y * (orient_real)tl, w.z * (orient_real)tl));
    double err = (double)orient_quat_angle_between(q, q_true);
    printf("end to end: %d samples over %.3f s, %d mag; attitude error %.2e rad, worst accel %.3f m/s^2, worst mag %.2f uT\n",
           samples, tl - t0, mags, err, worst_acc, worst_mag);
    CHECK(samples > 300);
    CHECK(mags > 150);
    CHECK(err < 0.005);     /* gyro LSB 1.06 mrad/s over ~1.8 s, plus float integration */
    CHECK(worst_acc < 0.1); /* 2.4 mg LSB + the 92 Hz low-pass lag */
    CHECK(worst_mag < 1.0); /* 0.18 uT LSB + up to 10 ms between the AK8963 reading and the sample */
    (void)q0;
    simimu_destroy(s);
}

int main(void) {
    test_identify();
    test_bus_codes();
    test_config_registers();
    test_scaling();
    test_saturation();
    test_fifo_bursts();
    test_fifo_overflow();
    test_overflow_newest();
    test_drdy_timing();
    test_faults();
    test_icm_timestamps();
    test_clock_error();
    test_mag_overflow();
    test_mounting();
    test_calibration();
    test_end_to_end();
    return check_report("test_drivers");
}
