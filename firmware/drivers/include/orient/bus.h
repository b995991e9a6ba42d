/* SPDX-License-Identifier: MIT */
/*
 * bus.h - the register bus every Orient driver talks through (style of ST's platform-independent drivers).
 *
 * A driver never touches the OS: it gets this small context and returns plain integer errors (orient/error.h).
 * The same driver runs on Linux i2c-dev (firmware/linux), on a microcontroller, and against the simulated
 * register maps in sim/devices.
 */
#ifndef ORIENT_BUS_H
#define ORIENT_BUS_H

#include <stddef.h>
#include <stdint.h>
#include "orient/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    /* Write len bytes starting at register reg of the 7-bit address addr. Returns ORIENT_OK or ORIENT_E*. */
    int (*write_reg)(void *handle, uint8_t addr, uint8_t reg, const uint8_t *data, size_t len);
    /* Read len bytes starting at register reg (one combined write-read transaction). */
    int (*read_reg)(void *handle, uint8_t addr, uint8_t reg, uint8_t *data, size_t len);
    /* Wait at least us microseconds (a simulated bus advances its simulated clock). */
    void (*delay_us)(void *handle, uint32_t us);
    void *handle;
} orient_bus;

#ifdef __cplusplus
}
#endif

#endif
