/* SPDX-License-Identifier: MIT */
/*
 * i2c.c - orient_bus over Linux i2c-dev (see i2c.h). Uses the raw ioctls of <linux/i2c-dev.h>, no libi2c.
 */
#include "orient/linux/i2c.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include "orient/error.h"
#include "orient/linux/access.h"

static int real_ioctl(int fd, unsigned long request, void *arg)
{
    return ioctl(fd, request, arg);
}

static orient_i2c_ioctl_fn do_ioctl = real_ioctl;

void orient_i2c_set_ioctl(orient_i2c_ioctl_fn fn)
{
    do_ioctl = fn ? fn : real_ioctl;
}

static void set_error(orient_i2c *b, uint8_t addr, uint8_t reg, const char *what, int err)
{
    snprintf(b->error, sizeof b->error, "i2c %s addr 0x%02x reg 0x%02x: %s: %s", b->path, addr, reg, what,
             strerror(err));
}

static void short_pause(void)
{
    /* Let a busy or clock-stretching slave recover before the retry (100 us, a few byte times at 400 kHz). */
    struct timespec ts = {0, 100000};
    nanosleep(&ts, NULL);
}

int orient_i2c_open(orient_i2c *b, const char *path, bool force_smbus)
{
    memset(b, 0, sizeof *b);
    b->fd = -1;
    b->slave_addr = -1;
    snprintf(b->path, sizeof b->path, "%s", path);
    b->fd = open(path, O_RDWR | O_CLOEXEC);
    if (b->fd < 0) {
        int err = errno;
        char hint[400];
        snprintf(b->error, sizeof b->error, "i2c %s: open: %s; %s", path, strerror(err),
                 orient_access_hint(ORIENT_NODE_I2C, path, err, hint, sizeof hint));
        return ORIENT_EIO;
    }
    if (do_ioctl(b->fd, I2C_FUNCS, &b->funcs) < 0) {
        snprintf(b->error, sizeof b->error, "i2c %s: I2C_FUNCS: %s (not an i2c-dev adapter?)", path,
                 strerror(errno));
        close(b->fd);
        b->fd = -1;
        return ORIENT_EIO;
    }
    b->smbus = force_smbus || !(b->funcs & I2C_FUNC_I2C);
    b->smbus_block = (b->funcs & I2C_FUNC_SMBUS_READ_I2C_BLOCK) != 0;
    if (b->smbus && !((b->funcs & I2C_FUNC_SMBUS_READ_BYTE_DATA) && (b->funcs & I2C_FUNC_SMBUS_WRITE_BYTE_DATA))) {
        snprintf(b->error, sizeof b->error,
                 "i2c %s: adapter supports neither I2C transfers nor SMBus byte-data (funcs 0x%lx)", path, b->funcs);
        close(b->fd);
        b->fd = -1;
        return ORIENT_ENOTSUP;
    }
    return ORIENT_OK;
}

/* --------------------------------------------------------------------------------------------- I2C_RDWR */
static int rdwr(orient_i2c *b, struct i2c_msg *msgs, unsigned n)
{
    struct i2c_rdwr_ioctl_data d;
    d.msgs = msgs;
    d.nmsgs = n;
    /* I2C_RDWR returns the number of messages transferred; anything else is a failure. */
    return do_ioctl(b->fd, I2C_RDWR, &d) == (int)n ? 0 : (errno ? errno : EIO);
}

/* --------------------------------------------------------------------------------------------- SMBus */
static int smbus(orient_i2c *b, uint8_t addr, uint8_t rw, uint8_t cmd, uint32_t size, union i2c_smbus_data *data)
{
    struct i2c_smbus_ioctl_data a;
    if (b->slave_addr != addr) {
        if (do_ioctl(b->fd, I2C_SLAVE, (void *)(uintptr_t)addr) < 0) return errno;
        b->slave_addr = addr;
    }
    a.read_write = rw;
    a.command = cmd;
    a.size = size;
    a.data = data;
    return do_ioctl(b->fd, I2C_SMBUS, &a) < 0 ? errno : 0;
}

static int smbus_read(orient_i2c *b, uint8_t addr, uint8_t reg, uint8_t *data, size_t len)
{
    union i2c_smbus_data d;
    int err;
    size_t off = 0;

    if (len == 1 || !(b->funcs & I2C_FUNC_SMBUS_READ_I2C_BLOCK)) {
        /* Byte-data reads, one register each (auto-increment semantics, see i2c.h). */
        for (off = 0; off < len; off++) {
            err = smbus(b, addr, I2C_SMBUS_READ, (uint8_t)(reg + off), I2C_SMBUS_BYTE_DATA, &d);
            if (err) return err;
            data[off] = d.byte;
        }
        return 0;
    }
    while (off < len) {
        size_t n = len - off < I2C_SMBUS_BLOCK_MAX ? len - off : I2C_SMBUS_BLOCK_MAX;
        d.block[0] = (uint8_t)n;
        err = smbus(b, addr, I2C_SMBUS_READ, (uint8_t)(reg + off), I2C_SMBUS_I2C_BLOCK_DATA, &d);
        if (err) return err;
        if (d.block[0] != n) return EIO; /* the adapter returned fewer bytes than asked */
        memcpy(data + off, d.block + 1, n);
        off += n;
    }
    return 0;
}

static int smbus_write(orient_i2c *b, uint8_t addr, uint8_t reg, const uint8_t *data, size_t len)
{
    union i2c_smbus_data d;
    if (len == 1) {
        d.byte = data[0];
        return smbus(b, addr, I2C_SMBUS_WRITE, reg, I2C_SMBUS_BYTE_DATA, &d);
    }
    if (len > I2C_SMBUS_BLOCK_MAX || !(b->funcs & I2C_FUNC_SMBUS_WRITE_I2C_BLOCK)) return EOPNOTSUPP;
    d.block[0] = (uint8_t)len;
    memcpy(d.block + 1, data, len);
    return smbus(b, addr, I2C_SMBUS_WRITE, reg, I2C_SMBUS_I2C_BLOCK_DATA, &d);
}

/* --------------------------------------------------------------------------------------------- bus callbacks */
/* One register transfer: a read into rd, or a write from wr, of len bytes. */
typedef struct {
    uint8_t *rd;
    const uint8_t *wr;
    size_t len;
} xfer;

static int xfer_once(orient_i2c *b, uint8_t addr, uint8_t reg, const xfer *x)
{
    if (b->smbus) return x->rd ? smbus_read(b, addr, reg, x->rd, x->len) : smbus_write(b, addr, reg, x->wr, x->len);
    if (x->rd) { /* combined write-read: register address, repeated start, read */
        uint8_t r = reg;
        struct i2c_msg msgs[2];
        msgs[0].addr = addr;
        msgs[0].flags = 0;
        msgs[0].len = 1;
        msgs[0].buf = &r;
        msgs[1].addr = addr;
        msgs[1].flags = I2C_M_RD;
        msgs[1].len = (uint16_t)x->len;
        msgs[1].buf = x->rd;
        return rdwr(b, msgs, 2);
    }
    uint8_t buf[ORIENT_I2C_MAX_XFER + 1];
    struct i2c_msg msg;
    buf[0] = reg;
    memcpy(buf + 1, x->wr, x->len);
    msg.addr = addr;
    msg.flags = 0;
    msg.len = (uint16_t)(x->len + 1);
    msg.buf = buf;
    return rdwr(b, &msg, 1);
}

/* A transfer tried at most 1 + ORIENT_I2C_RETRIES times; the last failure is kept for orient_i2c_error. */
static int xfer_retry(orient_i2c *b, uint8_t addr, uint8_t reg, const xfer *x, const char *what)
{
    int err = EINVAL;
    if (b->fd < 0 || x->len == 0 || x->len > ORIENT_I2C_MAX_XFER || addr > 0x7F) {
        set_error(b, addr, reg, what, EINVAL);
        b->errors++;
        return ORIENT_EINVAL;
    }
    for (int attempt = 0; attempt <= ORIENT_I2C_RETRIES; attempt++) {
        if (attempt > 0) {
            b->retries++;
            short_pause();
        }
        errno = 0;
        err = xfer_once(b, addr, reg, x);
        if (!err) return ORIENT_OK;
        if (err == EOPNOTSUPP || err == EINVAL) break; /* retrying cannot help */
    }
    set_error(b, addr, reg, what, err);
    b->errors++;
    return ORIENT_EBUS;
}

static int bus_read(void *handle, uint8_t addr, uint8_t reg, uint8_t *data, size_t len)
{
    xfer x = {data, NULL, len};
    return xfer_retry(handle, addr, reg, &x, "read");
}

static int bus_write(void *handle, uint8_t addr, uint8_t reg, const uint8_t *data, size_t len)
{
    xfer x = {NULL, data, len};
    return xfer_retry(handle, addr, reg, &x, "write");
}

static void bus_delay(void *handle, uint32_t us)
{
    struct timespec ts;
    (void)handle;
    ts.tv_sec = (time_t)(us / 1000000u);
    ts.tv_nsec = (long)(us % 1000000u) * 1000L;
    while (nanosleep(&ts, &ts) < 0 && errno == EINTR) {
    }
}

orient_bus orient_i2c_bus(orient_i2c *b)
{
    orient_bus bus;
    bus.write_reg = bus_write;
    bus.read_reg = bus_read;
    bus.delay_us = bus_delay;
    bus.handle = b;
    return bus;
}

void orient_i2c_close(orient_i2c *b)
{
    if (b->fd >= 0) close(b->fd);
    b->fd = -1;
}
