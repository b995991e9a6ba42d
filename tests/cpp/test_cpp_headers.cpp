// SPDX-License-Identifier: MIT
// test_cpp_headers.cpp - Orient's public C headers used from C++: all of them compile in one C++11 translation
// unit (all_headers.h, generated from the header trees), and functions of the core, protocol and drivers
// (and the Linux port, when built) link and give the expected results. Without the extern "C" guards this
// fails to link ("undefined reference to orient_ahrs_init(...)"): C++ would look for mangled names.
#include "all_headers.h"

#include <cmath>
#include <cstdio>
#include <cstring>

static int failures = 0;
static int checks = 0;
#define EXPECT(cond)                                                                                 \
    do {                                                                                             \
        ++checks;                                                                                    \
        if (!(cond)) {                                                                               \
            ++failures;                                                                              \
            std::fprintf(stderr, "%s:%d: EXPECT failed: %s\n", __FILE__, __LINE__, #cond);           \
        }                                                                                            \
    } while (0)

static void core_math()
{
    // The precision this file was compiled with is the library's (PUBLIC ORIENT_DOUBLE on orient::core).
    EXPECT(ORIENT_PRECISION_OK());
    EXPECT(orient_real_size() == (ORIENT_DOUBLE ? 8u : 4u));
    // Inline (C99 inline definitions, used from C++) and out-of-line functions.
    orient_quat q = orient_quat_from_axis_angle(orient_vec3_make(0, 0, 1), ORIENT_PI / 2);
    orient_vec3 v = orient_quat_rotate(q, orient_vec3_make(1, 0, 0)); // +x turned 90 deg about +z: +y
    EXPECT(std::fabs(static_cast<double>(v.x)) < 1e-6 && std::fabs(static_cast<double>(v.y) - 1.0) < 1e-6);
    EXPECT(std::fabs(static_cast<double>(orient_quat_norm(orient_quat_mul(q, orient_quat_conj(q)))) - 1.0) < 1e-6);
    orient_mat3 r = orient_mat3_from_quat(q);
    EXPECT(std::fabs(static_cast<double>(orient_mat3_det(r)) - 1.0) < 1e-5);
    orient_vec3 rpy = orient_quat_to_rpy(q);
    EXPECT(std::fabs(static_cast<double>(rpy.z) - 1.5707963267948966) < 1e-5);
    orient_quat h = orient_quat_slerp(orient_quat_identity(), q, ORIENT_R(0.5));
    EXPECT(std::fabs(static_cast<double>(orient_quat_angle_between(orient_quat_identity(), h)) - 0.7853981633974483) < 1e-5);
    EXPECT(std::strlen(orient_strerror(ORIENT_EINVAL)) > 0);
}

static void core_estimator()
{
    // 9D at rest, level, field to magnetic north (+y, dipping down): the estimate settles at the identity.
    orient_ahrs ahrs;
    orient_ahrs_init(&ahrs, &orient_ahrs_default_settings, ORIENT_MODE_9D);
    const orient_vec3 gyr = orient_vec3_make(0, 0, 0);
    const orient_vec3 acc = orient_vec3_make(0, 0, ORIENT_R(9.81));
    const orient_vec3 mag = orient_vec3_make(0, 20, -40);
    uint32_t flags = 0;
    for (int i = 0; i < 500; i++) {
        flags = orient_ahrs_update(&ahrs, 0.01 * i, gyr, &acc, &mag);
    }
    const orient_quat q = orient_ahrs_quat(&ahrs);
    EXPECT((flags & ORIENT_AHRS_INITIALIZED) != 0);
    EXPECT(orient_quat_angle_between(q, orient_quat_identity()) < ORIENT_R(0.01));
}

static void protocol()
{
    const uint8_t digits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    EXPECT(orient_crc32(0, digits, sizeof digits) == 0xCBF43926u); // the CRC-32 check value
    const uint8_t raw[] = {0x11, 0x00, 0x22, 0x00, 0x00, 0x33};
    uint8_t enc[16], dec[16];
    size_t ne = 0, nd = 0;
    EXPECT(orient_cobs_encode(raw, sizeof raw, enc, sizeof enc, &ne) == ORIENT_OK);
    EXPECT(std::memchr(enc, 0, ne) == nullptr);
    EXPECT(orient_cobs_decode(enc, ne, dec, sizeof dec, &nd) == ORIENT_OK);
    EXPECT(nd == sizeof raw && std::memcmp(dec, raw, nd) == 0);

    orient_message m;
    std::memset(&m, 0, sizeof m);
    m.h.version = ORIENT_PROTOCOL_VERSION;
    m.h.type = ORIENT_MSG_ORIENTATION;
    m.h.seq = 7;
    m.h.timestamp_us = 123456789u;
    m.u.orientation.q[0] = 1.0f;
    uint8_t frame[ORIENT_MAX_FRAME];
    size_t nf = 0;
    EXPECT(orient_frame_encode(&m, frame, sizeof frame, &nf) == ORIENT_OK);
    EXPECT(nf >= 2 && frame[nf - 1] == 0);
    orient_message back;
    EXPECT(orient_frame_parse(frame, nf - 1, &back) == ORIENT_FRAME_OK);
    EXPECT(back.h.seq == 7 && back.h.timestamp_us == 123456789u && back.u.orientation.q[0] == 1.0f);
    EXPECT(std::strcmp(orient_frame_result_name(ORIENT_FRAME_BAD_CRC), "") != 0);
}

static void drivers()
{
    EXPECT(orient_imu_part_from_name("mpu9250") == ORIENT_IMU_MPU9250);
    EXPECT(std::strcmp(orient_imu_part_name(ORIENT_IMU_ICM42688), "icm42688") == 0);
    orient_mat3 r;
    EXPECT(orient_mount_from_name("-y+x+z", &r) == ORIENT_OK);
    char name[7];
    EXPECT(orient_mount_name(r, name) == ORIENT_OK && std::strcmp(name, "-y+x+z") == 0);
    const orient_calib c = orient_calib_identity();
    EXPECT(c.mount.m[0][0] == 1 && c.mount.m[0][1] == 0);
}

#ifdef ORIENT_TEST_LINUX
static void linux_port()
{
    const uint64_t a = orient_clock_us();
    const uint64_t b = orient_clock_us();
    EXPECT(a > 0 && b >= a);
}
#endif

int main()
{
    core_math();
    core_estimator();
    protocol();
    drivers();
#ifdef ORIENT_TEST_LINUX
    linux_port();
#endif
    std::printf("test_cpp_headers (C++ %ld, orient %s, orient_real %u bytes): %d checks, %d failed\n",
                static_cast<long>(__cplusplus), ORIENT_VERSION_STRING, orient_real_size(), checks, failures);
    return failures ? 1 : 0;
}
