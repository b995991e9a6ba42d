/* SPDX-License-Identifier: MIT */
/*
 * simimu.h - register-level simulated IMUs behind the same orient_bus the real drivers use.
 *
 * A simulated board is one IMU (and, where the part has or needs one, a magnetometer) on an I2C bus:
 *   "mpu6050", "mpu6500"           MPU at 0x68 (WHO_AM_I 0x68 / 0x70)
 *   "mpu9250"                      MPU at 0x68 (WHO_AM_I 0x71) + AK8963 at 0x0C behind the I2C bypass
 *   "lsm6dso"                      LSM6DSO at 0x6A + LIS3MDL at 0x1C
 *   "lsm6dso+qmc5883l"             LSM6DSO at 0x6A + QMC5883L at 0x0D
 *   "icm42688"                     ICM-42688-P at 0x68 + LIS3MDL at 0x1C
 *   "icm42688+qmc5883l"            ICM-42688-P at 0x68 + QMC5883L at 0x0D
 * Each device has a register file with the part's power-on defaults, answers WHO_AM_I, applies what the
 * driver writes (full scale, ODR / sample-rate divider, low-pass, FIFO enables and mode, interrupt
 * enables and pin mode), converts samples to raw counts with the part's sensitivity, byte order,
 * rounding and int16 saturation, fills its FIFO at the ODR and overflows it as the datasheet says, and
 * drives its interrupt line at the configured rate on a SIMULATED clock.
 *
 * Time: the simulated clock starts at 0 s. The bus's delay_us advances it (so a driver's waits cost no
 * real time), and the host advances it with simimu_advance. Nothing here reads a real clock.
 *
 * Samples: the device's sample at simulated time t is what the source callback returns for t. The
 * callback sees sample times in non-decreasing order across all devices of the board (one call per
 * sample of each sensor, at its sample time). orient_sim_table
 * below is a ready source: a zero-order hold (the latest row at or before t) over an array of rows.
 *
 * Simplifications (the rest follows the datasheets cited in firmware/drivers/<part>.h):
 *  - The digital low-pass filters are one first-order low-pass at the configured bandwidth, run at the
 *    output rate, started at the first sample (no start-up transient). Where a part's default path has
 *    no selectable filter (LSM6DSO gyro LPF1, accel LPF1) the sim applies none.
 *  - Bus transactions are atomic with respect to sampling, so block-data-update has no visible effect.
 *  - Noise, bias and the like are the source's business (imusim puts them in the trace).
 *  - When the clock jumps by more than 4096 sample periods, only the last 4096 are produced (the FIFO
 *    has overflowed either way).
 *
 * Use (what orientd --imu sim does):
 *     simimu *s = simimu_create("mpu9250", trace_source, &ctx);   // trace rows -> orient_sim_input
 *     orient_imu imu;
 *     rc = orient_imu_open(&imu, simimu_part(s), simimu_bus(s), simimu_addr(s), &cfg);
 *     for (;;) {
 *         double t = simimu_next_drdy(s);        // < 0: line stuck or off -> report, stop
 *         simimu_advance(s, t);                  // (or pace to real time first)
 *         rc = orient_imu_read(&imu, buf, N, &n); // buf[n-1] is the sample of edge t
 *         if (simimu_source_ended(s)) break;
 *     }
 */
#ifndef ORIENT_SIMIMU_H
#define ORIENT_SIMIMU_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "orient/bus.h"
#include "orient/imu.h"
#include "orient/types.h"

/* What the sensors see at one instant, in the IMU's sensor frame (the accelerometer/gyroscope axes;
 * a magnetometer with other axes, like the AK8963, gets it rotated into its own frame). */
typedef struct {
    orient_vec3 gyr; /* rad/s */
    orient_vec3 acc; /* m/s^2 (specific force: +9.81 up at rest) */
    orient_vec3 mag; /* uT */
    bool has_mag;    /* false: the magnetometer keeps seeing the last field it had */
    double temp_c;   /* die temperature (degC) */
} orient_sim_input;

/* Returns 1 with *out filled, 0 when the data has ended (the device keeps the last sample and
 * simimu_source_ended turns true), or a negative ORIENT_E* error (kept, see simimu_source_error). */
typedef int (*orient_sim_source)(void *ctx, double t, orient_sim_input *out);

typedef struct {
    double t; /* s, increasing */
    orient_sim_input in;
} orient_sim_row;

/* Zero-order hold over rows[0..n): the latest row with t_row <= t (the first row before it starts);
 * the magnetometer holds the latest row that has one. Ends one sample interval after the last row. */
typedef struct {
    const orient_sim_row *rows;
    size_t n;
    size_t cursor; /* internal: start at 0 */
    size_t mag_row; /* internal */
    bool mag_seen;  /* internal */
} orient_sim_table;
int orient_sim_table_source(void *ctx, double t, orient_sim_input *out);

typedef struct simimu simimu;
/* Every function below takes a board from simimu_create; a NULL board is harmless (queries return
 * neutral values, simimu_inject returns ORIENT_EINVAL). */

/* Create a board by name (list above); NULL for an unknown name or no memory. src may be NULL (the
 * sensors then see zero rates, 1 g up, no field). */
simimu *simimu_create(const char *name, orient_sim_source src, void *ctx);
void simimu_destroy(simimu *s);
/* "mpu6050, mpu6500, ...": every name simimu_create accepts. */
const char *simimu_names(void);

/* The bus to hand to orient_imu_open, the part and address to open. */
const orient_bus *simimu_bus(simimu *s);
orient_imu_part simimu_part(const simimu *s);
uint8_t simimu_addr(const simimu *s);

/* Simulated time, s. simimu_advance moves it forward to t (a t in the past is ignored). */
double simimu_time(const simimu *s);
void simimu_advance(simimu *s, double t);

/* Data-ready (INT1) line: electrical level now (1 high), the rising edges so far, and the time of the
 * next scheduled rising edge (or a negative value when none is scheduled: sensor off, interrupt not
 * enabled, line stuck). With the drivers' pulsed, active-high setup every sample is one edge. */
int simimu_drdy(const simimu *s);
uint64_t simimu_drdy_edges(const simimu *s);
double simimu_next_drdy(const simimu *s);

/* The IMU's oscillator error in ppm (+: runs fast): its sample rate and (ICM-42688) its timestamps follow
 * its own clock, not the simulated one. Takes effect when the rate is next configured: set it before
 * orient_imu_open. ORIENT_EINVAL beyond +-10 %. Real parts: about +-1 % (MPU) to +-0.5 % (ICM). */
int simimu_set_clock_error(simimu *s, double ppm);

/* Faults on demand. */
typedef enum {
    SIMIMU_FAULT_NACK = 1,       /* arg: transfers to refuse (0 = every one until cleared) */
    SIMIMU_FAULT_SHORT_READ,     /* arg: reads to cut short (0 = until cleared): half the bytes move
                                  * (FIFO bytes are popped), the rest read 0xFF, the transfer fails */
    SIMIMU_FAULT_DRDY_STUCK_HIGH,/* the line reads 1 and has no edges, until cleared */
    SIMIMU_FAULT_DRDY_STUCK_LOW, /* the line reads 0 and has no edges, until cleared */
    SIMIMU_FAULT_FIFO_OVERFLOW,  /* now: the FIFO fills past its capacity (copies of the latest sample) */
    SIMIMU_FAULT_RESET,          /* now: the IMU's registers return to power-on defaults, FIFO emptied */
    SIMIMU_FAULT_WRONG_WHOAMI    /* arg: the byte WHO_AM_I answers, until cleared */
} simimu_fault;
int simimu_inject(simimu *s, simimu_fault fault, uint32_t arg); /* ORIENT_EINVAL for an unknown fault */
void simimu_clear_faults(simimu *s);

/* Source state: ended (it returned 0), and its last error (0 if none). */
bool simimu_source_ended(const simimu *s);
int simimu_source_error(const simimu *s);

/* Counters for tests: bus transfers seen, and refused or cut short by faults. */
typedef struct {
    uint64_t transfers, nacked, cut_short;
    uint64_t samples;   /* samples the IMU produced */
} simimu_counters;
simimu_counters simimu_get_counters(const simimu *s);

/* Peek at a register of a device by address without side effects (for tests). -1 if no such device. */
int simimu_peek(const simimu *s, uint8_t addr, uint8_t reg);

#endif
