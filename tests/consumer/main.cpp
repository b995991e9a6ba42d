// SPDX-License-Identifier: MIT
// tests/consumer/main.cpp - an outside C++ program using Orient (built by scripts/ci/library.sh against an
// installed Orient with find_package and pkg-config, and as an add_subdirectory at both precisions).
// Checks: this program and the library agree on sizeof(orient_real) (exit 3 if not, before any call that
// passes a struct); the estimator run over 1000 samples of a known rotation keeps unit quaternions and ends near
// the truth; protocol and drivers link. Exit 0 only if all hold.
#include <orient.h>
#include <orient/crc32.h>
#include <orient/imu.h>
#include <orient/version.h>

#include <cmath>
#include <cstdio>

int main()
{
    std::printf("consumer: orient %s (%d.%d.%d), orient_real: %u bytes here, %u in the library\n",
                ORIENT_VERSION_STRING, ORIENT_VERSION_MAJOR, ORIENT_VERSION_MINOR, ORIENT_VERSION_PATCH,
                static_cast<unsigned>(sizeof(orient_real)), orient_real_size());
    if (!ORIENT_PRECISION_OK()) {
        std::fprintf(stderr, "consumer: precision mismatch: orient_real is %u bytes here but %u in the library "
                             "(compile with the library's ORIENT_DOUBLE)\n",
                     static_cast<unsigned>(sizeof(orient_real)), orient_real_size());
        return 3;
    }
#ifdef CONSUMER_EXPECT_DOUBLE
    if (sizeof(orient_real) != sizeof(double)) {
        std::fprintf(stderr, "consumer: expected the double-precision build (ORIENT_DOUBLE=ON did not reach us)\n");
        return 1;
    }
#endif
    int failures = 0;

    // Level body turning about +z at 0.5 rad/s, 100 Hz, in a field pointing north and down (ENU: +y, -z); the
    // gyroscope is off by 0.005 rad/s on every axis (a bias the accelerometer and magnetometer correct).
    orient_ahrs ahrs;
    orient_ahrs_init(&ahrs, &orient_ahrs_default_settings, ORIENT_MODE_9D);
    const double rate = 0.5, dt = 0.01;
    const int n = 1000;
    double worst_norm = 0.0;
    orient_quat q = orient_quat_identity();
    for (int i = 0; i < n; i++) {
        const double t = i * dt, yaw = rate * t;
        const orient_vec3 gyr = orient_vec3_make(ORIENT_R(0.005), ORIENT_R(-0.005), static_cast<orient_real>(rate + 0.005));
        const orient_vec3 acc = orient_vec3_make(0, 0, ORIENT_R(9.81));
        const orient_vec3 mag = orient_vec3_make(static_cast<orient_real>(20.0 * std::sin(yaw)),
                                                 static_cast<orient_real>(20.0 * std::cos(yaw)), -40);
        orient_ahrs_update(&ahrs, t, gyr, &acc, &mag);
        q = orient_ahrs_quat(&ahrs);
        const double dn = std::fabs(static_cast<double>(orient_quat_norm(q)) - 1.0);
        worst_norm = dn > worst_norm ? dn : worst_norm;
    }
    const orient_quat truth = orient_quat_from_axis_angle(orient_vec3_make(0, 0, 1),
                                                          static_cast<orient_real>(rate * (n - 1) * dt));
    const double err_deg = static_cast<double>(orient_quat_angle_between(q, truth)) * 180.0 / 3.141592653589793;
    const double norm_tol = 100.0 * static_cast<double>(ORIENT_EPSILON);
    std::printf("consumer: %d samples, max | |q| - 1 | = %.3g (limit %.3g), final error %.3f deg\n", n, worst_norm,
                norm_tol, err_deg);
    if (!(worst_norm <= norm_tol)) {
        std::fprintf(stderr, "consumer: quaternion norm drifted: %.3g\n", worst_norm);
        failures++;
    }
    if (!(err_deg < 2.0)) {
        std::fprintf(stderr, "consumer: final orientation %.3f deg from the truth (limit 2)\n", err_deg);
        failures++;
    }

    const unsigned char digits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    if (orient_crc32(0, digits, sizeof digits) != 0xCBF43926u) {
        std::fprintf(stderr, "consumer: orient_crc32 check value wrong\n");
        failures++;
    }
    if (orient_imu_part_from_name("lsm6dso") != ORIENT_IMU_LSM6DSO) {
        std::fprintf(stderr, "consumer: orient_imu_part_from_name(\"lsm6dso\") wrong\n");
        failures++;
    }
    std::printf("consumer: %s\n", failures ? "FAILED" : "ok");
    return failures ? 1 : 0;
}
