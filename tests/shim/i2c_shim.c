/* SPDX-License-Identifier: MIT */
/*
 * i2c_shim.c - an LD_PRELOAD library that makes one i2c-dev adapter (/dev/i2c-7 by default) exist for an unmodified
 * orientd, so that its real-hardware path (firmware/linux/i2c.c, the timer data-ready fallback, run_hw in orientd.c)
 * runs end to end without hardware (tests/python/test_orientd_hardware_path.py).
 *
 * open/openat of that one path return a real descriptor (of /dev/null, so fcntl/poll/close behave) that the shim
 * remembers; ioctl on it serves the i2c-dev requests (Documentation/i2c/dev-interface.rst: I2C_FUNCS, I2C_SLAVE,
 * I2C_SLAVE_FORCE, I2C_RDWR, I2C_SMBUS) from a register-level simulated board (sim/devices/simimu.h); every other
 * call goes to libc (dlsym RTLD_NEXT). The simulated clock follows CLOCK_MONOTONIC from the open, so the part samples
 * in real time and the driver's real sleeps (reset, start-up) take effect as on hardware.
 *
 * Environment:
 *   ORIENT_SHIM_DEV     the path to emulate (default /dev/i2c-7)
 *   ORIENT_SHIM_BOARD   a simimu board name (default mpu9250; simimu_names() lists them)
 *   ORIENT_SHIM_FUNCS   what I2C_FUNCS reports: "i2c" (default: plain I2C + SMBus emulation, as i2c-bcm2835),
 *                       "smbus" (SMBus byte-data + I2C-block only, as i2c-i801), "byte" (SMBus byte-data only)
 *   ORIENT_SHIM_RPY     the board's attitude, roll,pitch,yaw in degrees (default 0,0,0)
 *   ORIENT_SHIM_YAW_RATE  a constant turn about the world vertical, deg/s (default 0): the sensors then see a
 *                       constant body rate and a constant gravity direction, so the inclination stays fixed
 *   ORIENT_SHIM_FAULT   faults at times (s after the open): "KIND@T[,KIND@T...]", KIND one of nack (every transfer
 *                       refused until cleared), nackN (the next N transfers), short (reads cut short until cleared),
 *                       reset (the part returns to power-on defaults), overflow (its FIFO overflows), clear
 *   ORIENT_SHIM_PPM     the part's oscillator error in ppm (+: fast; default 0), simimu_set_clock_error
 *   ORIENT_SHIM_LOG     if set (non-empty), one line on stderr at the open (with t0, the CLOCK_MONOTONIC time
 *                       the motion and the fault times count from), at each fault, and at the close (with
 *                       the transfers served: rdwr=N smbus=N failed=N samples=N)
 * A bad value makes the open fail with EINVAL after a line on stderr naming the variable and the value.
 * The magnetic field is (0, 20, -45) uT in ENU world axes (a mid-latitude northern field).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include "orient/euler.h"
#include "orient/error.h"
#include "orient/quat.h"
#include "simimu.h"

#define SHIM_MAX_FAULTS 16
/* When open/openat read a mode argument (glibc's __OPEN_NEEDS_MODE). */
#define NEEDS_MODE(flags) (((flags) & O_CREAT) != 0 || ((flags) & O_TMPFILE) == O_TMPFILE)
#define DEG (3.14159265358979323846 / 180.0)

/* glibc's fortified entry points (used by callers built with _FORTIFY_SOURCE); not declared without it. */
int __open_2(const char *path, int flags);
int __open64_2(const char *path, int flags);

typedef struct {
    double t;      /* s after the open */
    int kind;      /* simimu_fault, or 0 = clear */
    uint32_t arg;
} shim_fault;

static struct {
    int fd;          /* the emulated adapter's descriptor, -1 none */
    char dev[128];
    simimu *sim;
    const orient_bus *bus;
    unsigned long funcs;
    long slave;
    double t0;       /* CLOCK_MONOTONIC at the open, s */
    orient_quat q0;  /* attitude at t = 0, body->world */
    double yaw_rate; /* rad/s about world z */
    shim_fault faults[SHIM_MAX_FAULTS];
    int nfaults, next_fault;
    bool log;
    unsigned long n_rdwr, n_smbus, n_failed; /* transfers served (for the log line at close) */
} S = {-1, "", NULL, NULL, 0, 0, 0.0, {1, 0, 0, 0}, 0.0, {{0, 0, 0}}, 0, 0, false, 0, 0, 0};

static int (*real_open)(const char *, int, ...);
static int (*real_openat)(int, const char *, int, ...);
static int (*real_ioctl)(int, unsigned long, ...);
static int (*real_close)(int);

static void *next_sym(const char *name)
{
    void *p = dlsym(RTLD_NEXT, name);
    if (!p) {
        fprintf(stderr, "i2c_shim: dlsym(RTLD_NEXT, %s): %s\n", name, dlerror());
        abort(); /* nothing sensible can run without libc's own call */
    }
    return p;
}

static void resolve(void)
{
    if (real_open) return;
    *(void **)&real_open = next_sym("open");
    *(void **)&real_openat = next_sym("openat");
    *(void **)&real_ioctl = next_sym("ioctl");
    *(void **)&real_close = next_sym("close");
}

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* ------------------------------------------------------------------------------------------ motion */
/* Attitude q(t) = Rz(yaw_rate t) q0: body rate q0^-1 (0,0,w) (constant), specific force q(t)^-1 (0,0,g) =
 * q0^-1 (0,0,g) (constant), field q(t)^-1 b. */
static int motion_source(void *ctx, double t, orient_sim_input *out)
{
    const orient_vec3 up_rate = {0, 0, (orient_real)S.yaw_rate};
    const orient_vec3 g = {0, 0, (orient_real)9.80665};
    const orient_vec3 b = {0, 20, -45};
    const orient_vec3 z = {0, 0, 1};
    orient_quat qi = orient_quat_conj(S.q0);
    orient_quat qz = orient_quat_from_axis_angle(z, (orient_real)(S.yaw_rate * t));
    orient_quat qt = orient_quat_mul(qz, S.q0);
    (void)ctx;
    memset(out, 0, sizeof *out);
    out->gyr = orient_quat_rotate(qi, up_rate);
    out->acc = orient_quat_rotate(qi, g);
    out->mag = orient_quat_rotate(orient_quat_conj(qt), b);
    out->has_mag = true;
    out->temp_c = 25.0;
    return 1;
}

/* ------------------------------------------------------------------------------------------ configuration */
static int bad_env(const char *var, const char *val, const char *why)
{
    fprintf(stderr, "i2c_shim: %s='%s': %s\n", var, val, why);
    errno = EINVAL;
    return -1;
}

static int parse_faults(const char *spec)
{
    const char *p = spec;
    S.nfaults = 0;
    S.next_fault = 0;
    while (*p) {
        char kind[16];
        size_t k = 0;
        char *end;
        shim_fault fl;
        while (*p && *p != '@' && k + 1 < sizeof kind) kind[k++] = *p++;
        kind[k] = 0;
        if (*p != '@') return bad_env("ORIENT_SHIM_FAULT", spec, "expected KIND@SECONDS[,KIND@SECONDS...]");
        p++;
        errno = 0;
        fl.t = strtod(p, &end);
        if (end == p || errno || !isfinite(fl.t) || fl.t < 0)
            return bad_env("ORIENT_SHIM_FAULT", spec, "the time after '@' must be seconds >= 0");
        p = end;
        fl.arg = 0;
        if (strcmp(kind, "nack") == 0) {
            fl.kind = SIMIMU_FAULT_NACK;
        } else if (strncmp(kind, "nack", 4) == 0 && kind[4] >= '1' && kind[4] <= '9') {
            fl.kind = SIMIMU_FAULT_NACK;
            fl.arg = (uint32_t)strtoul(kind + 4, &end, 10);
            if (*end) return bad_env("ORIENT_SHIM_FAULT", spec, "nackN: N must be a count");
        } else if (strcmp(kind, "short") == 0) {
            fl.kind = SIMIMU_FAULT_SHORT_READ;
        } else if (strcmp(kind, "reset") == 0) {
            fl.kind = SIMIMU_FAULT_RESET;
        } else if (strcmp(kind, "overflow") == 0) {
            fl.kind = SIMIMU_FAULT_FIFO_OVERFLOW;
        } else if (strcmp(kind, "clear") == 0) {
            fl.kind = 0;
        } else {
            return bad_env("ORIENT_SHIM_FAULT", spec, "unknown kind (nack, nackN, short, reset, overflow, clear)");
        }
        if (S.nfaults == SHIM_MAX_FAULTS) return bad_env("ORIENT_SHIM_FAULT", spec, "more than 16 faults");
        if (S.nfaults > 0 && fl.t < S.faults[S.nfaults - 1].t)
            return bad_env("ORIENT_SHIM_FAULT", spec, "faults must be in time order");
        S.faults[S.nfaults++] = fl;
        if (*p == ',') {
            p++;
        } else if (*p) {
            return bad_env("ORIENT_SHIM_FAULT", spec, "expected ',' between faults");
        }
    }
    return 0;
}

static int parse_vec3(const char *var, const char *val, double v[3])
{
    char *end;
    const char *p = val;
    for (int i = 0; i < 3; i++) {
        errno = 0;
        v[i] = strtod(p, &end);
        if (end == p || errno || !isfinite(v[i])) return bad_env(var, val, "expected three numbers a,b,c");
        p = end;
        if (i < 2) {
            if (*p != ',') return bad_env(var, val, "expected three numbers a,b,c");
            p++;
        }
    }
    if (*p) return bad_env(var, val, "expected three numbers a,b,c");
    return 0;
}

/* Create the simulated board for a new open; -1 with errno on a bad environment. */
static int configure(void)
{
    const char *board = getenv("ORIENT_SHIM_BOARD");
    const char *funcs = getenv("ORIENT_SHIM_FUNCS");
    const char *rpy = getenv("ORIENT_SHIM_RPY");
    const char *rate = getenv("ORIENT_SHIM_YAW_RATE");
    const char *fault = getenv("ORIENT_SHIM_FAULT");
    const char *log = getenv("ORIENT_SHIM_LOG");
    const char *ppm = getenv("ORIENT_SHIM_PPM");
    double a[3] = {0, 0, 0};
    if (!board || !*board) board = "mpu9250";
    S.log = log && *log;
    if (!funcs || !*funcs || strcmp(funcs, "i2c") == 0) {
        S.funcs = I2C_FUNC_I2C | I2C_FUNC_SMBUS_EMUL;
    } else if (strcmp(funcs, "smbus") == 0) {
        S.funcs = I2C_FUNC_SMBUS_BYTE_DATA | I2C_FUNC_SMBUS_I2C_BLOCK;
    } else if (strcmp(funcs, "byte") == 0) {
        S.funcs = I2C_FUNC_SMBUS_BYTE_DATA;
    } else {
        return bad_env("ORIENT_SHIM_FUNCS", funcs, "expected i2c, smbus or byte");
    }
    if (rpy && *rpy && parse_vec3("ORIENT_SHIM_RPY", rpy, a) != 0) return -1;
    {
        orient_vec3 e = {(orient_real)(a[0] * DEG), (orient_real)(a[1] * DEG), (orient_real)(a[2] * DEG)};
        S.q0 = orient_quat_from_rpy(e);
    }
    S.yaw_rate = 0;
    if (rate && *rate) {
        char *end;
        errno = 0;
        S.yaw_rate = strtod(rate, &end) * DEG;
        if (end == rate || *end || errno || !isfinite(S.yaw_rate))
            return bad_env("ORIENT_SHIM_YAW_RATE", rate, "expected deg/s");
    }
    if (parse_faults(fault ? fault : "") != 0) return -1;
    S.sim = simimu_create(board, motion_source, NULL);
    if (!S.sim) {
        fprintf(stderr, "i2c_shim: ORIENT_SHIM_BOARD='%s': not a simulated board (%s)\n", board, simimu_names());
        errno = EINVAL;
        return -1;
    }
    if (ppm && *ppm) {
        char *end;
        double v;
        errno = 0;
        v = strtod(ppm, &end);
        if (end == ppm || *end || errno || simimu_set_clock_error(S.sim, v) != ORIENT_OK) {
            simimu_destroy(S.sim);
            S.sim = NULL;
            return bad_env("ORIENT_SHIM_PPM", ppm, "expected ppm within +-100000");
        }
    }
    S.bus = simimu_bus(S.sim);
    S.slave = -1;
    S.n_rdwr = S.n_smbus = S.n_failed = 0;
    S.t0 = mono_s();
    if (S.log)
        fprintf(stderr, "i2c_shim: %s is a simulated %s (funcs 0x%lx, %d faults), t0=%.6f s CLOCK_MONOTONIC\n",
                S.dev, board, S.funcs, S.nfaults, S.t0);
    return 0;
}

static bool is_dev(const char *path)
{
    const char *dev = getenv("ORIENT_SHIM_DEV");
    if (!dev || !*dev) dev = "/dev/i2c-7";
    if (!path || strcmp(path, dev) != 0) return false;
    snprintf(S.dev, sizeof S.dev, "%s", dev);
    return true;
}

static int open_dev(int flags)
{
    int fd;
    if (S.fd >= 0) {
        /* One emulated open at a time (orientd opens the adapter once); a second open is refused, not shared. */
        errno = EBUSY;
        return -1;
    }
    if (configure() != 0) return -1;
    fd = real_open("/dev/null", (flags & O_CLOEXEC) | O_RDWR);
    if (fd < 0) {
        simimu_destroy(S.sim);
        S.sim = NULL;
        return -1;
    }
    S.fd = fd;
    return fd;
}

/* ------------------------------------------------------------------------------------------ i2c-dev */
static int fail(int e)
{
    errno = e;
    return -1;
}

/* Bring the simulated part to now (real time since the open), injecting the faults due on the way. */
static void sync_clock(void)
{
    double now = mono_s() - S.t0;
    while (S.next_fault < S.nfaults && S.faults[S.next_fault].t <= now) {
        const shim_fault *fl = &S.faults[S.next_fault++];
        simimu_advance(S.sim, fl->t);
        if (fl->kind == 0)
            simimu_clear_faults(S.sim);
        else
            (void)simimu_inject(S.sim, (simimu_fault)fl->kind, fl->arg);
        if (S.log) fprintf(stderr, "i2c_shim: fault %d (arg %u) at %.3f s\n", fl->kind, fl->arg, fl->t);
    }
    simimu_advance(S.sim, now);
}

static int xfer_read(uint8_t addr, uint8_t reg, uint8_t *buf, size_t n)
{
    /* A refused or cut-short transfer is what a NACK is to i2c-dev: EREMOTEIO (i2c-dev returns the adapter's error). */
    return S.bus->read_reg(S.bus->handle, addr, reg, buf, n) == ORIENT_OK ? 0 : fail(EREMOTEIO);
}

static int xfer_write(uint8_t addr, uint8_t reg, const uint8_t *buf, size_t n)
{
    return S.bus->write_reg(S.bus->handle, addr, reg, buf, n) == ORIENT_OK ? 0 : fail(EREMOTEIO);
}

static int serve_rdwr(struct i2c_rdwr_ioctl_data *d)
{
    if (!(S.funcs & I2C_FUNC_I2C)) return fail(EOPNOTSUPP); /* i2c-dev: adapter without master_xfer */
    if (!d || !d->msgs || d->nmsgs == 0 || d->nmsgs > I2C_RDWR_IOCTL_MAX_MSGS) return fail(EINVAL);
    for (unsigned i = 0; i < d->nmsgs; i++) {
        if (d->msgs[i].addr > 0x7F || (d->msgs[i].flags & I2C_M_TEN)) return fail(EINVAL);
    }
    /* The register devices understand a register-address write, alone (a write of data) or followed by a
     * repeated-start read (a register read): the two shapes every Orient driver uses. */
    if (d->nmsgs == 2 && !(d->msgs[0].flags & I2C_M_RD) && d->msgs[0].len == 1 && (d->msgs[1].flags & I2C_M_RD) &&
        d->msgs[0].addr == d->msgs[1].addr && d->msgs[1].len > 0) {
        if (xfer_read((uint8_t)d->msgs[0].addr, d->msgs[0].buf[0], d->msgs[1].buf, d->msgs[1].len) != 0) return -1;
        return 2;
    }
    if (d->nmsgs == 1 && !(d->msgs[0].flags & I2C_M_RD) && d->msgs[0].len >= 2) {
        if (xfer_write((uint8_t)d->msgs[0].addr, d->msgs[0].buf[0], d->msgs[0].buf + 1, (size_t)d->msgs[0].len - 1))
            return -1;
        return 1;
    }
    return fail(EOPNOTSUPP);
}

static int serve_smbus(struct i2c_smbus_ioctl_data *a)
{
    uint8_t addr;
    if (!a) return fail(EINVAL);
    if (S.slave < 0) return fail(EINVAL); /* no I2C_SLAVE yet: the kernel has no address to use */
    addr = (uint8_t)S.slave;
    if (a->size == I2C_SMBUS_BYTE_DATA) {
        if (!(S.funcs & (a->read_write == I2C_SMBUS_READ ? I2C_FUNC_SMBUS_READ_BYTE_DATA
                                                         : I2C_FUNC_SMBUS_WRITE_BYTE_DATA)))
            return fail(EOPNOTSUPP);
        if (!a->data) return fail(EINVAL);
        return a->read_write == I2C_SMBUS_READ ? xfer_read(addr, a->command, &a->data->byte, 1)
                                               : xfer_write(addr, a->command, &a->data->byte, 1);
    }
    if (a->size == I2C_SMBUS_I2C_BLOCK_DATA) {
        uint8_t n;
        if (!(S.funcs & (a->read_write == I2C_SMBUS_READ ? I2C_FUNC_SMBUS_READ_I2C_BLOCK
                                                         : I2C_FUNC_SMBUS_WRITE_I2C_BLOCK)))
            return fail(EOPNOTSUPP);
        if (!a->data) return fail(EINVAL);
        n = a->data->block[0];
        if (n == 0 || n > I2C_SMBUS_BLOCK_MAX) return fail(EINVAL);
        return a->read_write == I2C_SMBUS_READ ? xfer_read(addr, a->command, a->data->block + 1, n)
                                               : xfer_write(addr, a->command, a->data->block + 1, n);
    }
    return fail(EOPNOTSUPP); /* quick, byte, word, block, process-call: no Orient driver uses them */
}

static int serve(unsigned long req, void *arg)
{
    switch (req) {
    case I2C_FUNCS:
        if (!arg) return fail(EFAULT);
        *(unsigned long *)arg = S.funcs;
        return 0;
    case I2C_SLAVE:
    case I2C_SLAVE_FORCE:
        if ((uintptr_t)arg > 0x7F) return fail(EINVAL);
        S.slave = (long)(uintptr_t)arg;
        return 0;
    case I2C_RETRIES:
    case I2C_TIMEOUT:
    case I2C_PEC:
        return 0;
    case I2C_TENBIT:
        return arg ? fail(EINVAL) : 0; /* 10-bit addressing: not on this adapter */
    case I2C_RDWR: {
        int rc;
        sync_clock();
        S.n_rdwr++;
        rc = serve_rdwr(arg);
        if (rc < 0) S.n_failed++;
        return rc;
    }
    case I2C_SMBUS: {
        int rc;
        sync_clock();
        S.n_smbus++;
        rc = serve_smbus(arg);
        if (rc < 0) S.n_failed++;
        return rc;
    }
    default:
        return fail(ENOTTY);
    }
}

/* ------------------------------------------------------------------------------------------ interposed calls */
int open(const char *path, int flags, ...)
{
    mode_t mode = 0;
    resolve();
    if (NEEDS_MODE(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = (mode_t)va_arg(ap, unsigned);
        va_end(ap);
    }
    if (is_dev(path)) return open_dev(flags);
    return real_open(path, flags, mode);
}

int open64(const char *path, int flags, ...)
{
    mode_t mode = 0;
    resolve();
    if (NEEDS_MODE(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = (mode_t)va_arg(ap, unsigned);
        va_end(ap);
    }
    if (is_dev(path)) return open_dev(flags);
    return real_open(path, flags | O_LARGEFILE, mode);
}

int __open_2(const char *path, int flags)
{
    resolve();
    if (is_dev(path)) return open_dev(flags);
    return real_open(path, flags);
}

int __open64_2(const char *path, int flags)
{
    resolve();
    if (is_dev(path)) return open_dev(flags);
    return real_open(path, flags | O_LARGEFILE);
}

int openat(int dirfd, const char *path, int flags, ...)
{
    mode_t mode = 0;
    resolve();
    if (NEEDS_MODE(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = (mode_t)va_arg(ap, unsigned);
        va_end(ap);
    }
    if ((path[0] == '/' || dirfd == AT_FDCWD) && is_dev(path)) return open_dev(flags);
    return real_openat(dirfd, path, flags, mode);
}

int openat64(int dirfd, const char *path, int flags, ...)
{
    mode_t mode = 0;
    resolve();
    if (NEEDS_MODE(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = (mode_t)va_arg(ap, unsigned);
        va_end(ap);
    }
    if ((path[0] == '/' || dirfd == AT_FDCWD) && is_dev(path)) return open_dev(flags);
    return real_openat(dirfd, path, flags | O_LARGEFILE, mode);
}

int ioctl(int fd, unsigned long req, ...)
{
    va_list ap;
    void *arg;
    resolve();
    va_start(ap, req);
    arg = va_arg(ap, void *);
    va_end(ap);
    if (fd >= 0 && fd == S.fd) return serve(req, arg);
    return real_ioctl(fd, req, arg);
}

int close(int fd)
{
    resolve();
    if (fd >= 0 && fd == S.fd) {
        if (S.log) {
            simimu_counters c = simimu_get_counters(S.sim);
            fprintf(stderr, "i2c_shim: %s closed: rdwr=%lu smbus=%lu failed=%lu samples=%llu\n", S.dev, S.n_rdwr,
                    S.n_smbus, S.n_failed, (unsigned long long)c.samples);
        }
        simimu_destroy(S.sim);
        S.sim = NULL;
        S.bus = NULL;
        S.fd = -1;
    }
    return real_close(fd);
}
