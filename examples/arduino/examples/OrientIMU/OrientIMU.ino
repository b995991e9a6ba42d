// SPDX-License-Identifier: MIT
// OrientIMU - an IMU on the I2C bus (Wire), Orient's driver and 9D estimator on the board, the orientation on
// Serial as "qw,qx,qy,qz" lines (body -> world ENU, heading from magnetic north) ten times a second.
// Wiring: SDA/SCL of an MPU-9250 (address 0x68) to the board's Wire pins; another part: change PART / ADDR
// (ORIENT_IMU_LSM6DSO 0x6A, ORIENT_IMU_ICM42688 0x68, ...; an external magnetometer is probed on the same bus).
#include <Wire.h>
#include <OrientWire.h>
#include <orient.h>
#include <orient/imu.h>

static const orient_imu_part PART = ORIENT_IMU_MPU9250;
static const uint8_t ADDR = 0x68;

static orient_bus bus;
static orient_imu imu;
static orient_ahrs ahrs;
static orient_real dt;
static unsigned long samples;

static void fail(const char *what, int rc)
{
    Serial.print("orient: ");
    Serial.print(what);
    Serial.print(": ");
    Serial.println(orient_strerror(rc));
    for (;;) {
        delay(1000);
    }
}

void setup()
{
    Serial.begin(115200);
    if (!ORIENT_PRECISION_OK()) {
        fail("library built with another ORIENT_DOUBLE than this sketch", ORIENT_EINVAL);
    }
    Wire.begin();
    Wire.setClock(400000);
    bus = orient_wire_bus(Wire);
    orient_imu_config cfg = orient_imu_default_config;
    cfg.odr_hz = ORIENT_R(200.0);
    cfg.max_burst = ORIENT_WIRE_MAX_READ; // never more than one Wire buffer per read
    const int rc = orient_imu_open(&imu, PART, &bus, ADDR, &cfg);
    if (rc != ORIENT_OK) {
        fail(orient_imu_error_detail(&imu), rc);
    }
    dt = ORIENT_R(1.0) / orient_imu_rate(&imu); // the FIFO delivers samples at the part's rate
    orient_ahrs_init(&ahrs, &orient_ahrs_default_settings, ORIENT_MODE_9D);
}

void loop()
{
    orient_imu_sample s[8];
    size_t n = 0;
    const int rc = orient_imu_read(&imu, s, 8, &n); // the n samples are valid even when rc reports an error
    for (size_t i = 0; i < n; i++) {
        orient_ahrs_update_dt(&ahrs, dt, s[i].gyr, &s[i].acc, s[i].has_mag ? &s[i].mag : nullptr);
        if (++samples % 20 == 0) {
            const orient_quat q = orient_ahrs_quat(&ahrs);
            Serial.print(static_cast<double>(q.w), 5);
            Serial.print(",");
            Serial.print(static_cast<double>(q.x), 5);
            Serial.print(",");
            Serial.print(static_cast<double>(q.y), 5);
            Serial.print(",");
            Serial.println(static_cast<double>(q.z), 5);
        }
    }
    if (rc != ORIENT_OK && rc != ORIENT_EOVERFLOW && rc != ORIENT_ESTATE) {
        Serial.print("orient: read: ");
        Serial.println(orient_strerror(rc));
    }
}
