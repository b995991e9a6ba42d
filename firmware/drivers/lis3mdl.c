/* SPDX-License-Identifier: MIT */
/* lis3mdl.c - LIS3MDL magnetometer driver (register sources: lis3mdl.h). Axes taken as the IMU's. */
#include "orient/lis3mdl.h"

#include "drv_util.h"

static int probe(orient_imu *imu, uint8_t a) {
    uint8_t w = 0;
    int rc = orient_drv_read(imu, a, LIS3MDL_REG_WHO_AM_I, &w, 1);
    if (rc != ORIENT_OK) return rc;
    return w == LIS3MDL_WHOAMI ? ORIENT_OK : ORIENT_ENODEV;
}

int orient_lis3mdl_open(orient_imu *imu) {
    orient_imu_fixed *f = &imu->fixed;
    int rc;
    if (f->mag_addr) {
        rc = probe(imu, f->mag_addr);
    } else {
        f->mag_addr = LIS3MDL_ADDR_LOW;
        rc = probe(imu, LIS3MDL_ADDR_LOW);
        if (rc != ORIENT_OK) {
            f->mag_addr = LIS3MDL_ADDR_HIGH;
            rc = probe(imu, LIS3MDL_ADDR_HIGH);
        }
    }
    if (rc != ORIENT_OK) return rc == ORIENT_EBUS ? ORIENT_ENODEV : rc;
    uint8_t a = f->mag_addr;
    if ((rc = orient_drv_write(imu, a, LIS3MDL_REG_CTRL2, LIS3MDL_CTRL2_SOFT_RST)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 1000);
    /* +-4 gauss; x/y and z in ultra-high-performance mode (OM = OMZ = 11) at 80 Hz (DO = 111); BDU;
     * continuous conversion. */
    if ((rc = orient_drv_write_verify(imu, a, LIS3MDL_REG_CTRL2, 0x00, 0x60)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, LIS3MDL_REG_CTRL1, 0x7C, 0xFF)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, LIS3MDL_REG_CTRL4, 0x0C, 0x0E)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, LIS3MDL_REG_CTRL5, 0x40, 0xC0)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, LIS3MDL_REG_CTRL3, 0x00, 0x27)) != ORIENT_OK) return rc;
    for (int i = 0; i < 3; i++) f->mag_scale[i] = (orient_real)(100.0 / LIS3MDL_LSB_PER_GAUSS_4);
    f->mag_rate_hz = LIS3MDL_RATE_HZ;
    return ORIENT_OK;
}

int orient_lis3mdl_read(orient_imu *imu, int16_t raw[3], bool *fresh) {
    uint8_t b[7]; /* STATUS_REG then OUT_X_L..OUT_Z_H in one auto-increment burst */
    *fresh = false;
    int rc = orient_drv_read(imu, imu->fixed.mag_addr, LIS3MDL_REG_STATUS | LIS3MDL_AUTO_INC, b, sizeof b);
    if (rc != ORIENT_OK) return rc;
    if (!(b[0] & LIS3MDL_STATUS_ZYXDA)) return ORIENT_OK;
    if (b[0] & LIS3MDL_STATUS_ZYXOR) imu->state.stats.mag_overruns++;
    for (int i = 0; i < 3; i++) raw[i] = orient_le16(b + 1 + 2 * i);
    *fresh = true;
    return ORIENT_OK;
}
