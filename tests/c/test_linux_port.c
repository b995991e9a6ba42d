/* SPDX-License-Identifier: MIT */
/*
 * test_linux_port.c - the Linux board port without hardware:
 *  - i2c.c against an emulated i2c-dev adapter (orient_i2c_set_ioctl) whose transfers go to the register-level
 *    simulated MPU-9250 (sim/devices): the real driver identifies, configures and reads it through I2C_RDWR,
 *    through the SMBus fallback (I2C-block and byte-data), with NACKs retried and persistent failures reported;
 *  - gpio.c's timer fallback (ticks on the period grid, overruns counted as missed);
 *  - open errors reported with their errno text.
 */
#include <errno.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "check.h"
#include "orient/linux/clock.h"
#include "orient/linux/gpio.h"
#include "orient/linux/i2c.h"
#include "orient/imu.h"
#include "orient/error.h"
#include "simimu.h"


/* ------------------------------------------------------------------------------------------ fake adapter */
static struct {
    const orient_bus *bus; /* the simulated board's bus */
    unsigned long funcs;   /* what I2C_FUNCS reports */
    long slave;            /* I2C_SLAVE address */
    unsigned rdwr, smbus, max_read;
} fake;

static int fail(int e)
{
    errno = e;
    return -1;
}

/* Emulates the i2c-dev ioctls (Documentation/i2c/dev-interface.rst) on top of the simulated bus. */
static int fake_ioctl(int fd, unsigned long req, void *arg)
{
    (void)fd;
    if (req == I2C_FUNCS) {
        *(unsigned long *)arg = fake.funcs;
        return 0;
    }
    if (req == I2C_SLAVE) {
        fake.slave = (long)(uintptr_t)arg;
        return 0;
    }
    if (req == I2C_RDWR) {
        struct i2c_rdwr_ioctl_data *d = arg;
        if (!(fake.funcs & I2C_FUNC_I2C)) return fail(EOPNOTSUPP);
        fake.rdwr++;
        if (d->nmsgs == 2 && !(d->msgs[0].flags & I2C_M_RD) && d->msgs[0].len == 1 && (d->msgs[1].flags & I2C_M_RD)) {
            if (d->msgs[1].len > fake.max_read) fake.max_read = d->msgs[1].len;
            if (fake.bus->read_reg(fake.bus->handle, (uint8_t)d->msgs[0].addr, d->msgs[0].buf[0], d->msgs[1].buf,
                                   d->msgs[1].len) != ORIENT_OK)
                return fail(EREMOTEIO);
            return 2;
        }
        if (d->nmsgs == 1 && !(d->msgs[0].flags & I2C_M_RD) && d->msgs[0].len >= 2) {
            if (fake.bus->write_reg(fake.bus->handle, (uint8_t)d->msgs[0].addr, d->msgs[0].buf[0],
                                    d->msgs[0].buf + 1, (size_t)d->msgs[0].len - 1) != ORIENT_OK)
                return fail(EREMOTEIO);
            return 1;
        }
        return fail(EINVAL);
    }
    if (req == I2C_SMBUS) {
        struct i2c_smbus_ioctl_data *a = arg;
        uint8_t addr = (uint8_t)fake.slave;
        int rc;
        fake.smbus++;
        if (a->size == I2C_SMBUS_BYTE_DATA) {
            if (a->read_write == I2C_SMBUS_READ) {
                if (fake.max_read < 1) fake.max_read = 1;
                rc = fake.bus->read_reg(fake.bus->handle, addr, a->command, &a->data->byte, 1);
            } else {
                rc = fake.bus->write_reg(fake.bus->handle, addr, a->command, &a->data->byte, 1);
            }
        } else if (a->size == I2C_SMBUS_I2C_BLOCK_DATA) {
            uint8_t n = a->data->block[0];
            if (n == 0 || n > I2C_SMBUS_BLOCK_MAX) return fail(EINVAL);
            if (a->read_write == I2C_SMBUS_READ) {
                if (!(fake.funcs & I2C_FUNC_SMBUS_READ_I2C_BLOCK)) return fail(EOPNOTSUPP);
                if (n > fake.max_read) fake.max_read = n;
                rc = fake.bus->read_reg(fake.bus->handle, addr, a->command, a->data->block + 1, n);
            } else {
                if (!(fake.funcs & I2C_FUNC_SMBUS_WRITE_I2C_BLOCK)) return fail(EOPNOTSUPP);
                rc = fake.bus->write_reg(fake.bus->handle, addr, a->command, a->data->block + 1, n);
            }
        } else {
            return fail(EOPNOTSUPP);
        }
        return rc == ORIENT_OK ? 0 : fail(EREMOTEIO);
    }
    return fail(ENOTTY);
}

/* The driver's waits must advance the SIMULATED clock (a real sleep would leave the simulated part in reset). */
static void sim_delay(void *handle, uint32_t us)
{
    (void)handle;
    fake.bus->delay_us(fake.bus->handle, us);
}

/* ------------------------------------------------------------------------------------------ tests */
static const orient_sim_row rows[2] = {
    {0.0, {{0.1f, -0.2f, 0.3f}, {0.0f, 0.0f, 9.80665f}, {20.0f, 0.0f, -40.0f}, true, 25.0}},
    {100.0, {{0.1f, -0.2f, 0.3f}, {0.0f, 0.0f, 9.80665f}, {20.0f, 0.0f, -40.0f}, true, 25.0}},
};

/* Open the simulated MPU-9250 through the i2c port with the given adapter functionality and read samples. */
static void read_through_port(const char *what, unsigned long funcs, bool force_smbus, bool use_fifo,
                              uint16_t max_burst)
{
    orient_sim_table table = {rows, 2, 0, 0, false};
    simimu *sim = simimu_create("mpu9250", orient_sim_table_source, &table);
    orient_i2c i2c;
    orient_bus bus;
    orient_imu imu;
    orient_imu_config cfg = orient_imu_default_config;
    orient_imu_sample s[64];
    size_t n = 0, total = 0;
    int rc;

    CHECK_MSG(sim != NULL, "%s: simimu_create", what);
    if (!sim) return;
    memset(&fake, 0, sizeof fake);
    fake.bus = simimu_bus(sim);
    fake.funcs = funcs;
    CHECK_MSG(orient_i2c_open(&i2c, "/dev/null", force_smbus) == ORIENT_OK, "%s: open: %s", what, i2c.error);
    CHECK_MSG(i2c.smbus == (force_smbus || !(funcs & I2C_FUNC_I2C)), "%s: smbus %d", what, i2c.smbus);
    bus = orient_i2c_bus(&i2c);
    bus.delay_us = sim_delay;
    cfg.odr_hz = 500;
    cfg.use_fifo = use_fifo;
    cfg.use_mag = true;
    cfg.max_burst = max_burst;
    rc = orient_imu_open(&imu, ORIENT_IMU_MPU9250, &bus, simimu_addr(sim), &cfg);
    CHECK_MSG(rc == ORIENT_OK, "%s: imu open: %s (%s)", what, orient_strerror(rc), i2c.error);
    if (rc == ORIENT_OK) {
        for (int k = 0; k < 20; k++) {
            simimu_advance(sim, simimu_time(sim) + 0.01);
            rc = orient_imu_read(&imu, s, 64, &n);
            CHECK_MSG(rc == ORIENT_OK, "%s: read: %s (%s)", what, orient_strerror(rc), i2c.error);
            for (size_t i = 0; i < n; i++) {
                CHECK_MSG(fabsf((float)s[i].gyr.x - 0.1f) < 2e-3f && fabsf((float)s[i].gyr.y + 0.2f) < 2e-3f &&
                          fabsf((float)s[i].acc.z - 9.80665f) < 0.01f,
                      "%s: sample %g %g %g", what, (double)s[i].gyr.x, (double)s[i].gyr.y, (double)s[i].acc.z);
            }
            total += n;
        }
        /* 0.2 s at 500 Hz; with use_fifo=false one sample per read. */
        CHECK_MSG(use_fifo ? (total >= 90 && total <= 101) : total == 20, "%s: %zu samples", what, total);
        orient_imu_close(&imu);
    }
    if (force_smbus || !(funcs & I2C_FUNC_I2C)) {
        CHECK_MSG(fake.rdwr == 0 && fake.smbus > 0, "%s: SMBus path not used (rdwr %u smbus %u)", what, fake.rdwr,
              fake.smbus);
        CHECK_MSG(fake.max_read <= I2C_SMBUS_BLOCK_MAX, "%s: an SMBus read of %u bytes", what, fake.max_read);
    } else {
        CHECK_MSG(fake.rdwr > 0 && fake.smbus == 0, "%s: I2C_RDWR path not used", what);
    }
    CHECK_MSG(i2c.errors == 0, "%s: %u errors (%s)", what, i2c.errors, i2c.error);
    orient_i2c_close(&i2c);
    simimu_destroy(sim);
}

static void test_i2c_paths(void)
{
    const unsigned long smbus_all = I2C_FUNC_SMBUS_BYTE_DATA | I2C_FUNC_SMBUS_I2C_BLOCK;
    orient_i2c_set_ioctl(fake_ioctl);
    read_through_port("I2C_RDWR, FIFO bursts", I2C_FUNC_I2C | smbus_all, false, true, 0);
    read_through_port("I2C_RDWR, data registers", I2C_FUNC_I2C | smbus_all, false, false, 0);
    read_through_port("SMBus-only adapter, FIFO in 32-byte bursts", smbus_all, false, true, ORIENT_I2C_SMBUS_BLOCK);
    read_through_port("forced SMBus", I2C_FUNC_I2C | smbus_all, true, true, ORIENT_I2C_SMBUS_BLOCK);
    read_through_port("SMBus byte-data only, data registers", I2C_FUNC_SMBUS_BYTE_DATA, false, false, 0);
    orient_i2c_set_ioctl(NULL);
}

static void test_i2c_errors(void)
{
    orient_sim_table table = {rows, 2, 0, 0, false};
    simimu *sim = simimu_create("mpu9250", orient_sim_table_source, &table);
    orient_i2c i2c;
    orient_bus bus;
    uint8_t v[14];
    int rc;

    /* Real ioctl on something that is not an adapter; a path that does not exist. */
    CHECK_MSG(orient_i2c_open(&i2c, "/dev/null", false) == ORIENT_EIO && strstr(i2c.error, "I2C_FUNCS") &&
              strstr(i2c.error, "/dev/null"),
          "not an adapter: %s", i2c.error);
    CHECK_MSG(orient_i2c_open(&i2c, "/nonexistent/i2c-3", false) == ORIENT_EIO &&
              strstr(i2c.error, "No such file or directory"),
          "missing: %s", i2c.error);
    if (!sim) return;
    orient_i2c_set_ioctl(fake_ioctl);
    memset(&fake, 0, sizeof fake);
    fake.bus = simimu_bus(sim);
    fake.funcs = I2C_FUNC_SMBUS_QUICK; /* neither I2C nor byte-data */
    CHECK_MSG(orient_i2c_open(&i2c, "/dev/null", false) == ORIENT_ENOTSUP && strstr(i2c.error, "neither"),
          "useless adapter: %s", i2c.error);
    fake.funcs = I2C_FUNC_I2C;
    CHECK_MSG(orient_i2c_open(&i2c, "/dev/null", false) == ORIENT_OK, "open");
    bus = orient_i2c_bus(&i2c);
    /* Two NACKs: the retries get through. */
    simimu_inject(sim, SIMIMU_FAULT_NACK, 2);
    rc = bus.read_reg(bus.handle, 0x68, 0x75, v, 1); /* WHO_AM_I */
    CHECK_MSG(rc == ORIENT_OK && v[0] == 0x71 && i2c.retries == 2 && i2c.errors == 0, "NACK x2: rc %d who 0x%02x "
          "retries %u", rc, v[0], i2c.retries);
    /* NACK until cleared: bounded retries, then a clear error with the errno text. */
    simimu_inject(sim, SIMIMU_FAULT_NACK, 0);
    rc = bus.read_reg(bus.handle, 0x68, 0x3B, v, 14);
    CHECK_MSG(rc == ORIENT_EBUS && i2c.errors == 1 && i2c.retries == 2 + ORIENT_I2C_RETRIES &&
              strstr(i2c.error, "addr 0x68 reg 0x3b: read: Remote I/O error"),
          "persistent NACK: rc %d errors %u retries %u '%s'", rc, i2c.errors, i2c.retries, i2c.error);
    rc = bus.write_reg(bus.handle, 0x68, 0x6B, v, 1);
    CHECK_MSG(rc == ORIENT_EBUS && strstr(i2c.error, "reg 0x6b: write: Remote I/O error"), "write: %s", i2c.error);
    simimu_clear_faults(sim);
    CHECK_MSG(bus.read_reg(bus.handle, 0x68, 0x75, v, 1) == ORIENT_OK && v[0] == 0x71, "after clearing");
    /* Out-of-range requests are refused before any transfer. */
    CHECK_MSG(bus.read_reg(bus.handle, 0x80, 0x00, v, 1) == ORIENT_EINVAL, "address 0x80");
    CHECK_MSG(bus.read_reg(bus.handle, 0x68, 0x00, v, 0) == ORIENT_EINVAL, "zero length");
    orient_i2c_close(&i2c);
    CHECK_MSG(bus.read_reg(bus.handle, 0x68, 0x75, v, 1) == ORIENT_EINVAL, "closed port");
    orient_i2c_set_ioctl(NULL);
    simimu_destroy(sim);
}

static void test_timer(void)
{
    orient_drdy d;
    uint64_t ts = 0, prev = 0;
    int got = 0;
    struct timespec nap = {0, 30000000};
    CHECK_MSG(orient_drdy_open_timer(&d, 0.0) == ORIENT_EINVAL && d.error[0], "rate 0");
    CHECK_MSG(orient_drdy_open_timer(&d, 1000.0) == ORIENT_OK, "open: %s", d.error);
    for (int i = 0; i < 200 && got < 5; i++) {
        int n = orient_drdy_wait(&d, 100, &ts);
        CHECK_MSG(n >= 0, "wait: %s", d.error);
        if (n > 0) {
            /* Tick times lie on the grid t0 + k * 1 ms. */
            CHECK_MSG((ts - d.t0_ns) % 1000000u == 0, "tick off the grid");
            CHECK_MSG(ts > prev, "tick times increase");
            prev = ts;
            got++;
        }
    }
    CHECK_MSG(got == 5, "5 ticks, got %d", got);
    /* Not reading for 30 ms: the expirations in between are overruns, counted as missed. */
    nanosleep(&nap, NULL);
    {
        uint64_t before = d.missed;
        CHECK_MSG(orient_drdy_read(&d, &ts) == 1 && d.missed - before >= 20 && d.missed - before <= 40,
              "overruns: %llu", (unsigned long long)(d.missed - before));
        CHECK_MSG(ts <= orient_clock_ns() && orient_clock_ns() - ts < 5000000u, "latest tick is recent");
    }
    orient_drdy_close(&d);
    orient_drdy_close(&d); /* twice is harmless */
    CHECK_MSG(orient_drdy_read(&d, &ts) == ORIENT_ESTATE, "read after close");
    CHECK_MSG(orient_drdy_open_gpio(&d, "/nonexistent/gpiochip9", 3, 100.0, false) != ORIENT_OK && d.error[0],
          "missing chip");
    printf("test_linux_port: data-ready API %s; missing chip: %s\n", orient_drdy_api(), d.error);
}

int main(void)
{
    test_i2c_paths();
    test_i2c_errors();
    test_timer();
    return check_report("test_linux_port");
}
