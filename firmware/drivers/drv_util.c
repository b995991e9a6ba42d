/* SPDX-License-Identifier: MIT */
/* drv_util.c - bounded-retry bus wrappers and table helpers for the part drivers (see drv_util.h). */
#include "drv_util.h"

#include <math.h>

/* The bus's own code where it is one of ours (ORIENT_EBUS, ORIENT_EIO, ...), else ORIENT_EBUS. */
static int bus_error(int rc) { return rc < 0 && rc >= ORIENT_ESTATE ? rc : ORIENT_EBUS; }

int orient_drv_read_once(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len) {
    const orient_bus *b = &imu->fixed.bus;
    int rc = b->read_reg(b->handle, addr, reg, buf, len);
    if (rc != ORIENT_OK) {
        imu->state.stats.bus_errors++;
        return bus_error(rc);
    }
    return ORIENT_OK;
}

int orient_drv_read(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t *buf, size_t len) {
    int rc = ORIENT_EBUS;
    for (unsigned attempt = 0; attempt < ORIENT_DRV_TRIES; attempt++) {
        if (attempt > 0) orient_drv_delay(imu, ORIENT_DRV_RETRY_PAUSE_US);
        rc = orient_drv_read_once(imu, addr, reg, buf, len);
        if (rc == ORIENT_OK) return ORIENT_OK;
    }
    return rc;
}

int orient_drv_write(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t val) {
    const orient_bus *b = &imu->fixed.bus;
    int rc = ORIENT_EBUS;
    for (unsigned attempt = 0; attempt < ORIENT_DRV_TRIES; attempt++) {
        if (attempt > 0) orient_drv_delay(imu, ORIENT_DRV_RETRY_PAUSE_US);
        rc = b->write_reg(b->handle, addr, reg, &val, 1);
        if (rc == ORIENT_OK) return ORIENT_OK;
        imu->state.stats.bus_errors++;
        rc = bus_error(rc);
    }
    return rc;
}

int orient_drv_write_verify(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t val, uint8_t mask) {
    int rc = orient_drv_write(imu, addr, reg, val);
    if (rc != ORIENT_OK) return rc;
    uint8_t back = 0;
    rc = orient_drv_read(imu, addr, reg, &back, 1);
    if (rc != ORIENT_OK) return rc;
    return ((back ^ val) & mask) ? ORIENT_EBUS : ORIENT_OK;
}

void orient_drv_delay(orient_imu *imu, uint32_t us) {
    const orient_bus *b = &imu->fixed.bus;
    if (b->delay_us) b->delay_us(b->handle, us);
}

int orient_drv_poll(orient_imu *imu, uint8_t addr, uint8_t reg, uint8_t mask, uint8_t want,
                    unsigned tries, uint32_t pause_us) {
    for (unsigned i = 0; i < tries; i++) {
        uint8_t v = 0;
        int rc = orient_drv_read(imu, addr, reg, &v, 1);
        if (rc != ORIENT_OK) return rc;
        if ((v & mask) == want) return ORIENT_OK;
        orient_drv_delay(imu, pause_us);
    }
    return ORIENT_ETIMEOUT;
}

uint16_t orient_drv_burst(const orient_imu_config *cfg, uint16_t record_bytes) {
    unsigned max = cfg->max_burst ? cfg->max_burst : ORIENT_DRV_DEFAULT_BURST;
    if (max > ORIENT_DRV_MAX_BURST) max = ORIENT_DRV_MAX_BURST;
    unsigned n = max / record_bytes;
    if (n == 0) n = 1;
    return (uint16_t)(n * record_bytes);
}

size_t orient_drv_nearest(const orient_real *table, size_t n, orient_real x) {
    size_t best = 0;
    orient_real bd = orient_fabs(table[0] - x);
    for (size_t i = 1; i < n; i++) {
        orient_real d = orient_fabs(table[i] - x);
        if (d < bd) {
            bd = d;
            best = i;
        }
    }
    return best;
}

size_t orient_drv_at_least(const orient_real *table, size_t n, orient_real x) {
    for (size_t i = 0; i < n; i++)
        if (table[i] >= x) return i;
    return n - 1;
}
