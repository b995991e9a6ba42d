/* SPDX-License-Identifier: MIT */
/* tests/zephyr_standin/main.c - the application side of the Zephyr module check (CMakeLists.txt here): uses the
 * core, protocol and drivers through the module's include paths and checks the module's global ORIENT_DOUBLE
 * reached it (same orient_real size as the library, and the size Kconfig asked for). Exit 0 when all hold. */
#include <stdio.h>

#include "orient.h"
#include "orient/crc32.h"
#include "orient/imu.h"
#include "orient/version.h"

int main(void)
{
    static orient_ahrs ahrs;
    const uint8_t digits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    const orient_vec3 gyr = {0, 0, 0}, acc = {0, 0, ORIENT_R(9.81)};
    orient_quat q;
    int i, fails = 0;
    if (!ORIENT_PRECISION_OK() || sizeof(orient_real) != EXPECT_REAL_SIZE) {
        fprintf(stderr, "zephyr_app: orient_real is %u bytes here, %u in the library, %d expected\n",
                (unsigned)sizeof(orient_real), orient_real_size(), EXPECT_REAL_SIZE);
        return 1;
    }
    orient_ahrs_init(&ahrs, &orient_ahrs_default_settings, ORIENT_MODE_6D);
    for (i = 0; i < 200; i++) orient_ahrs_update_dt(&ahrs, ORIENT_R(0.01), gyr, &acc, NULL);
    q = orient_ahrs_quat(&ahrs);
    fails += !(orient_quat_angle_between(q, orient_quat_identity()) < ORIENT_R(0.01));
    fails += orient_crc32(0, digits, sizeof digits) != 0xCBF43926u;
    fails += orient_imu_part_from_name("icm42688") != ORIENT_IMU_ICM42688;
    printf("zephyr_app: orient %s, orient_real %u bytes, %s\n", ORIENT_VERSION_STRING, orient_real_size(),
           fails ? "FAILED" : "ok");
    return fails ? 1 : 0;
}
