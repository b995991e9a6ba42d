/* SPDX-License-Identifier: MIT */
/* qmc5883l.c - QMC5883L magnetometer driver (register sources: qmc5883l.h). Axes taken as the IMU's. */
#include "orient/qmc5883l.h"

#include "drv_util.h"

int orient_qmc5883l_open(orient_imu *imu) {
    orient_imu_fixed *f = &imu->fixed;
    if (!f->mag_addr) f->mag_addr = QMC5883L_ADDR;
    uint8_t a = f->mag_addr, id = 0;
    int rc = orient_drv_read(imu, a, QMC5883L_REG_CHIP_ID, &id, 1);
    if (rc != ORIENT_OK) return ORIENT_ENODEV;
    if (id != QMC5883L_CHIP_ID) return ORIENT_ENODEV;
    if ((rc = orient_drv_write(imu, a, QMC5883L_REG_CONTROL2, 0x80)) != ORIENT_OK) return rc; /* soft reset */
    orient_drv_delay(imu, 1000);
    if ((rc = orient_drv_write_verify(imu, a, QMC5883L_REG_SET_RESET, 0x01, 0xFF)) != ORIENT_OK) return rc;
    /* Interrupt pin off (INT_ENB = 1): the host polls DRDY; no pointer roll-over. */
    if ((rc = orient_drv_write_verify(imu, a, QMC5883L_REG_CONTROL2, 0x01, 0x41)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write_verify(imu, a, QMC5883L_REG_CONTROL1, QMC5883L_CONTROL1_VALUE, 0xFF)) != ORIENT_OK)
        return rc;
    for (int i = 0; i < 3; i++) f->mag_scale[i] = (orient_real)(100.0 / QMC5883L_LSB_PER_GAUSS_2);
    f->mag_rate_hz = QMC5883L_RATE_HZ;
    return ORIENT_OK;
}

int orient_qmc5883l_read(orient_imu *imu, int16_t raw[3], bool *fresh) {
    /* Status first: reading a data register clears DRDY (datasheet, status register description). */
    uint8_t st = 0, b[6];
    *fresh = false;
    int rc = orient_drv_read(imu, imu->fixed.mag_addr, QMC5883L_REG_STATUS, &st, 1);
    if (rc != ORIENT_OK) return rc;
    if (!(st & QMC5883L_STATUS_DRDY)) return ORIENT_OK;
    if ((rc = orient_drv_read(imu, imu->fixed.mag_addr, QMC5883L_REG_DATA, b, sizeof b)) != ORIENT_OK) return rc;
    if (st & QMC5883L_STATUS_DOR) imu->state.stats.mag_overruns++;
    if (st & QMC5883L_STATUS_OVL) { /* out of range: the part outputs zeros */
        imu->state.stats.mag_overflows++;
        return ORIENT_OK;
    }
    for (int i = 0; i < 3; i++) raw[i] = orient_le16(b + 2 * i);
    *fresh = true;
    return ORIENT_OK;
}
