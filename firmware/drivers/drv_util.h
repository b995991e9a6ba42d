/* SPDX-License-Identifier: MIT */
/*
 * drv_util.h - helpers shared by the part drivers in this folder (not a public interface).
 *
 * Every transfer goes through these wrappers: a failed transfer is retried at most ORIENT_DRV_TRIES times
 * in all (with a short pause) and then reported (the bus's own ORIENT_E* code, ORIENT_EBUS for anything
 * else), so a part that keeps NACKing is reported,
 * never retried forever. FIFO data reads are NOT retried: a failed FIFO read may already have popped bytes,
 * so the caller realigns by resetting the FIFO instead.
 */
#ifndef ORIENT_DRV_UTIL_H
#define ORIENT_DRV_UTIL_H

#include "orient/imu.h"

#define ORIENT_DRV_TRIES 3u          /* attempts per register transfer */
#define ORIENT_DRV_RETRY_PAUSE_US 100u
#define ORIENT_DRV_DEFAULT_BURST 252u /* bytes: 21 MPU samples, 36 LSM6DSO words; fits common I2C adapters */
#define ORIENT_DRV_MAX_BURST 512u     /* largest burst (the stack buffer of a FIFO drain) */
#define ORIENT_G 9.80665             /* standard gravity, m/s^2 (CONVENTIONS.md: g = 9.80665) */
#define ORIENT_DEG2RAD 0.017453292519943295

int orient_drv_read(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len);
/* One attempt only (FIFO data). */
int orient_drv_read_once(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len);
int orient_drv_write(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t val);
/* Write, then read back and compare: a write lost on the bus is reported (ORIENT_EBUS), not assumed.
 * mask selects the bits that read back as written (self-clearing bits excluded). */
int orient_drv_write_verify(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t val, uint8_t mask);
void orient_drv_delay(orient_imu *imu, uint32_t us);
/* Poll reg until (value & mask) == want, at most tries times with pause_us between: ORIENT_ETIMEOUT else. */
int orient_drv_poll(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t mask, uint8_t want,
                    unsigned tries, uint32_t pause_us);

static inline int16_t orient_be16(const uint8_t *p) {
    return (int16_t)(uint16_t)(((unsigned)p[0] << 8) | (unsigned)p[1]);
}
static inline int16_t orient_le16(const uint8_t *p) {
    return (int16_t)(uint16_t)(((unsigned)p[1] << 8) | (unsigned)p[0]);
}
/* Burst size in bytes: whole records, at most max_burst (default ORIENT_DRV_DEFAULT_BURST). */
uint16_t orient_drv_burst(const orient_imu_config *cfg, uint16_t record_bytes);
/* Index of the table entry nearest to x (for x between entries, the nearer one; ties to the lower index). */
size_t orient_drv_nearest(const orient_real *table, size_t n, orient_real x);
/* Index of the smallest entry >= x in an increasing table, else the last (largest) one. */
size_t orient_drv_at_least(const orient_real *table, size_t n, orient_real x);

#endif
