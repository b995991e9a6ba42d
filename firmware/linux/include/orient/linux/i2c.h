/* SPDX-License-Identifier: MIT */
/*
 * i2c.h - an orient_bus over Linux i2c-dev (/dev/i2c-N; Documentation/i2c/dev-interface.rst).
 *
 * Register reads are one combined write-read transaction (I2C_RDWR: write the register address, repeated start,
 * read). Adapters without plain-I2C support (I2C_FUNCS lacks I2C_FUNC_I2C, e.g. some SMBus-only controllers) fall
 * back to SMBus transfers: byte-data for one byte, I2C-block-data (at most 32 bytes each) for more. A longer SMBus
 * read is split at increasing register addresses, which is right for auto-increment register files but not for
 * a FIFO data port: so on an SMBus adapter orientd limits the drivers' FIFO bursts to ORIENT_I2C_SMBUS_BLOCK bytes
 * (orient_imu_config.max_burst) and a FIFO drain is never split. Failed transfers are retried ORIENT_I2C_RETRIES
 * times, then reported (ORIENT_EBUS) with the errno
 * text in orient_i2c.error.
 */
#ifndef ORIENT_LINUX_I2C_H
#define ORIENT_LINUX_I2C_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "orient/bus.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ORIENT_I2C_RETRIES 3
#define ORIENT_I2C_MAX_XFER 255 /* longest single read/write this port issues (i2c_msg len is u16; kernel caps 8 KiB) */
#define ORIENT_I2C_SMBUS_BLOCK 32 /* I2C_SMBUS_BLOCK_MAX */

typedef struct {
    int fd;
    char path[64];
    unsigned long funcs; /* I2C_FUNCS bits */
    bool smbus;          /* true: SMBus fallback in use */
    bool smbus_block;    /* SMBus I2C-block reads available (else FIFO drains are impossible on SMBus) */
    int slave_addr;      /* address last set with I2C_SLAVE (SMBus path), -1 none */
    uint32_t retries;    /* transfers that needed a retry */
    uint32_t errors;     /* transfers that failed after all retries */
    char error[512];     /* last error, "i2c /dev/i2c-1 addr 0x68 reg 0x3b: read: Remote I/O error" */
} orient_i2c;

/* Open the adapter and probe its functionality. force_smbus uses SMBus transfers even where I2C_RDWR works (to test
 * the fallback on a full adapter). Returns ORIENT_OK, or ORIENT_EIO / ORIENT_ENOTSUP with the reason in i2c->error. */
int orient_i2c_open(orient_i2c *i2c, const char *path, bool force_smbus);

/* The ioctl(2) the port calls, replaceable so that tests can emulate an i2c-dev adapter (firmware/linux/test);
 * NULL restores the real one. Process-wide; set it before orient_i2c_open. */
typedef int (*orient_i2c_ioctl_fn)(int fd, unsigned long request, void *arg);
void orient_i2c_set_ioctl(orient_i2c_ioctl_fn fn);

/* The bus for the drivers (handle = i2c). */
orient_bus orient_i2c_bus(orient_i2c *i2c);

void orient_i2c_close(orient_i2c *i2c);

#ifdef __cplusplus
}
#endif

#endif
