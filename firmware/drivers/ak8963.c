/* SPDX-License-Identifier: MIT */
/* ak8963.c - AK8963 magnetometer driver (register sources: ak8963.h). */
#include "orient/ak8963.h"

#include "drv_util.h"

int orient_ak8963_open(orient_imu *imu) {
    orient_imu_fixed *f = &imu->fixed;
    uint8_t a = f->mag_addr ? f->mag_addr : AK8963_ADDR, w = 0;
    f->mag_addr = a;
    int rc = orient_drv_read(imu, a, AK8963_REG_WIA, &w, 1);
    if (rc != ORIENT_OK) return rc;
    if (w != AK8963_WIA) return ORIENT_ENODEV;
    if ((rc = orient_drv_write(imu, a, AK8963_REG_CNTL2, 0x01)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 1000);
    /* CNTL1: wait at least 100 us in power-down between mode changes. */
    if ((rc = orient_drv_write(imu, a, AK8963_REG_CNTL1, AK8963_MODE_POWER_DOWN)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 100);
    if ((rc = orient_drv_write(imu, a, AK8963_REG_CNTL1, AK8963_MODE_FUSE_ROM)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 100);
    uint8_t asa[3];
    if ((rc = orient_drv_read(imu, a, AK8963_REG_ASAX, asa, 3)) != ORIENT_OK) return rc;
    if ((rc = orient_drv_write(imu, a, AK8963_REG_CNTL1, AK8963_MODE_POWER_DOWN)) != ORIENT_OK) return rc;
    orient_drv_delay(imu, 100);
    uint8_t mode = AK8963_CNTL1_16BIT | AK8963_MODE_CONT2;
    if ((rc = orient_drv_write_verify(imu, a, AK8963_REG_CNTL1, mode, 0x1F)) != ORIENT_OK) return rc;
    /* ASA register description: Hadj = H * ((ASA - 128) * 0.5 / 128 + 1). The AK8963 x/y/z axes are the MPU's y/x/-z
     * (PS-9250 9.1), so the scale of MPU axis i comes from AK axis {1,0,2}[i]. */
    static const int ak_axis[3] = {1, 0, 2};
    for (int i = 0; i < 3; i++) {
        double adj = ((double)asa[ak_axis[i]] - 128.0) * 0.5 / 128.0 + 1.0;
        f->mag_scale[i] = (orient_real)(AK8963_UT_PER_LSB_16 * adj);
    }
    f->mag_rate_hz = AK8963_RATE_CONT2;
    return ORIENT_OK;
}

int orient_ak8963_read(orient_imu *imu, int16_t raw[3], bool *fresh) {
    /* One burst ST1, HXL..HZH, ST2 (0x02..0x09): reading ST2 releases the data protection (ST2). */
    uint8_t b[8];
    *fresh = false;
    int rc = orient_drv_read(imu, imu->fixed.mag_addr, AK8963_REG_ST1, b, sizeof b);
    if (rc != ORIENT_OK) return rc;
    if (!(b[0] & AK8963_ST1_DRDY)) return ORIENT_OK;
    if (b[0] & AK8963_ST1_DOR) imu->state.stats.mag_overruns++;
    if (b[7] & AK8963_ST2_HOFL) { /* ST2: the reading is not correct when HOFL is set */
        imu->state.stats.mag_overflows++;
        return ORIENT_OK;
    }
    int16_t hx = orient_le16(b + 1), hy = orient_le16(b + 3), hz = orient_le16(b + 5);
    raw[0] = hy; /* AK -> MPU frame: (y, x, -z) */
    raw[1] = hx;
    raw[2] = (int16_t)(hz == INT16_MIN ? INT16_MAX : -hz);
    *fresh = true;
    return ORIENT_OK;
}
