/* SPDX-License-Identifier: MIT */
/*
 * options.c - orientd flags and config file (see options.h). One table of keys serves both, so every flag can be
 * written in the file under the same name.
 */
#include "options.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "orient/command.h"
#include "orient/frame.h"

void orientd_options_default(orientd_options *o)
{
    memset(o, 0, sizeof *o);
    snprintf(o->sim_part, sizeof o->sim_part, "mpu9250");
    snprintf(o->bus, sizeof o->bus, "/dev/i2c-1");
    o->addr = -1;
    o->gpio_line = -1;
    snprintf(o->port, sizeof o->port, "-");
    o->baud = 921600;
    o->format = ORIENTD_FORMAT_BINARY;
    o->mode = 1;
    o->status_period_ms = 1000;
}

const char *orientd_usage(void)
{
    return "usage: orientd --imu mpu6050|mpu6500|mpu9250|lsm6dso|icm42688|sim [options]\n"
           "       orientd --replay TRACE|- [--mode gyro|6d|9d] ...     (estimator over a trace, CSV to stdout)\n"
           "       orientd --demo                                       (the rotation core at work)\n"
           "sensor:   --bus /dev/i2c-1  --addr 0x68  --smbus (force SMBus transfers)  --no-fifo\n"
           "          --gpio-chip gpiochip0 --gpio-line 17 [--gpio-edge rising|falling]  (else a timer)\n"
           "          --rate HZ (sensor rate)  --lpf HZ (sensor low-pass; default: the part's for the rate)\n"
           "simulated: --imu sim --trace FILE [--sim-part NAME] [--realtime|--fast]\n"
           "          --sim-fault KIND@T[:N] (repeatable; KIND nack|short-read|drdy-high|drdy-low|overflow|reset|clear,\n"
           "          T in trace time, N transfers for nack/short-read, 0 = until clear)\n"
           "          The trace is held at its first row while the driver starts the simulated part (simulated\n"
           "          time), so the first sample streamed is the trace's first row, stamped with its t; with\n"
           "          --realtime a TEXT line gives CLOCK_MONOTONIC_us = timestamp_us + OFFSET.\n"
           "output:   --port /dev/ttyS0|pty|-  --baud 921600  --pty-link PATH  --format binary|text\n"
           "          --out-rate HZ  --content euler,bias,std|all|none  --samples  --status-period MS  --stopped\n"
           "estimate: --mode gyro|6d|9d  --mount +x+y+z|qw,qx,qy,qz\n"
           "          --gyro-offset x,y,z --acc-offset x,y,z --mag-offset x,y,z (rad/s, m/s^2, uT)\n"
           "          --gyro-matrix m00,..,m22 --acc-matrix .. --mag-matrix .. (row-major; v = M (raw - offset))\n"
           "run:      --duration S (of sample time)  --count N (orientation outputs)  --config FILE\n"
           "          --help  --version\n"
           "Config file: one `key = value` per line, keys as the long flags without --; # starts a comment (a whole\n"
           "          line, or after a space at the end of a line); UTF-8, a byte order mark is allowed.\n";
}

typedef enum { K_STR, K_INT, K_ADDR, K_DOUBLE, K_ULONG, K_LONG, K_BOOL, K_MODE, K_FORMAT, K_CONTENT, K_EDGE,
               K_VEC3, K_MAT9, K_FAST, K_REALTIME, K_FAULT } kind;

typedef struct {
    const char *name;
    kind k;
    size_t off;
    size_t size;
} key;

#define F(field) offsetof(orientd_options, field), sizeof(((orientd_options *)0)->field)
static const key keys[] = {
    {"imu", K_STR, F(imu)},
    {"sim-part", K_STR, F(sim_part)},
    {"bus", K_STR, F(bus)},
    {"addr", K_ADDR, F(addr)},
    {"smbus", K_BOOL, F(smbus)},
    {"no-fifo", K_BOOL, F(no_fifo)},
    {"gpio-chip", K_STR, F(gpio_chip)},
    {"gpio-line", K_INT, F(gpio_line)},
    {"gpio-edge", K_EDGE, F(gpio_falling)},
    {"rate", K_DOUBLE, F(rate)},
    {"out-rate", K_DOUBLE, F(out_rate)},
    {"lpf", K_DOUBLE, F(lpf)},
    {"port", K_STR, F(port)},
    {"baud", K_ULONG, F(baud)},
    {"pty-link", K_STR, F(pty_link)},
    {"format", K_FORMAT, F(format)},
    {"mode", K_MODE, F(mode)},
    {"content", K_CONTENT, F(content)},
    {"samples", K_BOOL, F(samples)},
    {"status-period", K_INT, F(status_period_ms)},
    {"stopped", K_BOOL, F(stopped)},
    {"mount", K_STR, F(mount)},
    {"gyro-offset", K_VEC3, F(gyro_offset)},
    {"acc-offset", K_VEC3, F(acc_offset)},
    {"mag-offset", K_VEC3, F(mag_offset)},
    {"gyro-matrix", K_MAT9, F(gyro_matrix)},
    {"acc-matrix", K_MAT9, F(acc_matrix)},
    {"mag-matrix", K_MAT9, F(mag_matrix)},
    {"trace", K_STR, F(trace)},
    {"sim-fault", K_FAULT, F(faults)},
    {"fast", K_FAST, F(fast)},
    {"realtime", K_REALTIME, F(fast)},
    {"duration", K_DOUBLE, F(duration)},
    {"count", K_LONG, F(count)},
    {"config", K_STR, F(config)},
    {"help", K_BOOL, F(help)},
    {"version", K_BOOL, F(version)},
};
#undef F

static const key *find_key(const char *name)
{
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
        if (strcmp(keys[i].name, name) == 0) return &keys[i];
    }
    return NULL;
}

/* Keys that take no value on the command line (a value may follow in the config file). */
static bool is_switch(const key *k)
{
    return k->k == K_BOOL || k->k == K_FAST || k->k == K_REALTIME;
}

static int parse_bool(const char *v, bool *out)
{
    if (!strcmp(v, "1") || !strcmp(v, "true") || !strcmp(v, "yes") || !strcmp(v, "on")) {
        *out = true;
        return 0;
    }
    if (!strcmp(v, "0") || !strcmp(v, "false") || !strcmp(v, "no") || !strcmp(v, "off")) {
        *out = false;
        return 0;
    }
    return -1;
}

static int parse_floats(const char *v, float *out, int n)
{
    const char *p = v;
    for (int i = 0; i < n; i++) {
        char *end;
        double d;
        errno = 0;
        d = strtod(p, &end);
        if (end == p || errno == ERANGE || !isfinite(d)) return -1;
        out[i] = (float)d;
        p = end;
        while (*p == ' ') p++;
        if (i + 1 < n) {
            if (*p != ',') return -1;
            p++;
        }
    }
    return *p == '\0' ? 0 : -1;
}

/* Apply one key with its value text; where says "--flag" or "FILE:LINE: key". */
static int apply(orientd_options *o, const key *k, const char *v, const char *where, char *err, unsigned errlen)
{
    char *dst = (char *)o + k->off;
    char *end;
    switch (k->k) {
    case K_STR:
        if (strlen(v) >= k->size) {
            snprintf(err, errlen, "%s: value too long (at most %zu characters)", where, k->size - 1);
            return -1;
        }
        memcpy(dst, v, strlen(v) + 1);
        return 0;
    case K_INT:
    case K_ADDR:
    case K_LONG: {
        long x;
        errno = 0;
        x = strtol(v, &end, k->k == K_ADDR ? 0 : 10);
        if (end == v || *end || errno == ERANGE || x < (k->k == K_INT ? -1 : 0) || (k->k != K_LONG && x > 1000000) ||
            (k->k == K_ADDR && x > 0x7F)) {
            snprintf(err, errlen, "%s: '%s' is not a valid %s", where, v,
                     k->k == K_ADDR ? "7-bit I2C address (0x00..0x7f)" : "non-negative integer");
            return -1;
        }
        if (k->k == K_LONG)
            *(long *)(void *)dst = x;
        else
            *(int *)(void *)dst = (int)x;
        return 0;
    }
    case K_ULONG: {
        unsigned long x;
        errno = 0;
        x = strtoul(v, &end, 10);
        if (end == v || *end || errno == ERANGE || v[0] == '-' || x == 0) {
            snprintf(err, errlen, "%s: '%s' is not a positive integer", where, v);
            return -1;
        }
        *(unsigned long *)(void *)dst = x;
        return 0;
    }
    case K_DOUBLE: {
        double x;
        errno = 0;
        x = strtod(v, &end);
        if (end == v || *end || errno == ERANGE || !isfinite(x) || x < 0) {
            snprintf(err, errlen, "%s: '%s' is not a non-negative number", where, v);
            return -1;
        }
        *(double *)(void *)dst = x;
        return 0;
    }
    case K_BOOL:
    case K_FAST:
    case K_REALTIME: {
        bool b;
        if (parse_bool(v, &b) != 0) {
            snprintf(err, errlen, "%s: '%s' is not a boolean (1/0, true/false, yes/no, on/off)", where, v);
            return -1;
        }
        if (k->k == K_REALTIME) b = !b;
        *(bool *)(void *)dst = b;
        return 0;
    }
    case K_MODE:
        if (!strcmp(v, "gyro")) o->mode = 0;
        else if (!strcmp(v, "6d")) o->mode = 1;
        else if (!strcmp(v, "9d")) o->mode = 2;
        else {
            snprintf(err, errlen, "%s: '%s' is not a mode (gyro, 6d, 9d)", where, v);
            return -1;
        }
        return 0;
    case K_FORMAT:
        if (!strcmp(v, "binary")) o->format = ORIENTD_FORMAT_BINARY;
        else if (!strcmp(v, "text")) o->format = ORIENTD_FORMAT_TEXT;
        else {
            snprintf(err, errlen, "%s: '%s' is not a format (binary, text)", where, v);
            return -1;
        }
        return 0;
    case K_EDGE:
        if (!strcmp(v, "rising")) o->gpio_falling = false;
        else if (!strcmp(v, "falling")) o->gpio_falling = true;
        else {
            snprintf(err, errlen, "%s: '%s' is not an edge (rising, falling)", where, v);
            return -1;
        }
        return 0;
    case K_CONTENT: {
        /* The protocol's one parser of content names (command.h), as `orient send content` takes them. */
        uint8_t c = 0;
        if (orient_cmd_content_parse(v, &c) != 0) {
            snprintf(err, errlen, "%s: '%s' is not a content list (euler, bias, std, all, comma-separated; or none)",
                     where, v);
            return -1;
        }
        o->content = c;
        return 0;
    }
    case K_FAULT: {
        static const char *const names[] = {"", "nack", "short-read", "drdy-high", "drdy-low", "overflow", "reset",
                                            "clear"};
        const char *at = strchr(v, '@');
        orientd_fault fl = {ORIENTD_FAULT_NACK, 0.0, 0};
        size_t nlen = at ? (size_t)(at - v) : 0;
        int fk = 0;
        for (int i = 1; i < (int)(sizeof names / sizeof names[0]); i++) {
            if (at && strlen(names[i]) == nlen && strncmp(v, names[i], nlen) == 0) fk = i;
        }
        if (!fk) {
            snprintf(err, errlen, "%s: '%s' is not KIND@T[:N] with KIND nack, short-read, drdy-high, drdy-low, "
                     "overflow, reset or clear", where, v);
            return -1;
        }
        fl.kind = (orientd_fault_kind)fk;
        errno = 0;
        fl.t = strtod(at + 1, &end);
        if (end == at + 1 || errno == ERANGE || !isfinite(fl.t) || (*end && *end != ':')) {
            snprintf(err, errlen, "%s: '%s': the time after @ is not a number of seconds", where, v);
            return -1;
        }
        if (*end == ':') {
            const char *a = end + 1;
            unsigned long x;
            errno = 0;
            x = strtoul(a, &end, 10);
            if (end == a || *end || errno == ERANGE || a[0] == '-' || x > 1000000ul ||
                (fl.kind != ORIENTD_FAULT_NACK && fl.kind != ORIENTD_FAULT_SHORT_READ)) {
                snprintf(err, errlen, "%s: '%s': only nack and short-read take :N (0..1000000)", where, v);
                return -1;
            }
            fl.arg = (unsigned)x;
        }
        if (o->nfaults >= ORIENTD_MAX_FAULTS) {
            snprintf(err, errlen, "%s: at most %d faults", where, ORIENTD_MAX_FAULTS);
            return -1;
        }
        o->faults[o->nfaults++] = fl;
        return 0;
    }
    case K_VEC3:
    case K_MAT9: {
        orientd_floats *f = (orientd_floats *)(void *)dst;
        int n = k->k == K_VEC3 ? 3 : 9;
        if (parse_floats(v, f->v, n) != 0) {
            snprintf(err, errlen, "%s: '%s' is not %d comma-separated finite numbers", where, v, n);
            return -1;
        }
        f->set = true;
        return 0;
    }
    }
    snprintf(err, errlen, "%s: internal error (key kind)", where);
    return -1;
}

static char *trim(char *s)
{
    char *e;
    while (*s == ' ' || *s == '\t') s++;
    e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\n' || e[-1] == '\r')) *--e = '\0';
    return s;
}

/* Cut a trailing comment: a '#' at the start of the value or after a space or tab (a '#' inside a word, as in a
 * path "run#3.csv", stays). */
static void cut_comment(char *s)
{
    for (char *p = s; *p; p++) {
        if (*p == '#' && (p == s || p[-1] == ' ' || p[-1] == '\t')) {
            *p = '\0';
            return;
        }
    }
}

static int load_config(orientd_options *o, const char *path, char *err, unsigned errlen)
{
    char line[1024], where[ORIENTD_PATH_MAX + 96];
    long lineno = 0;
    FILE *fp = fopen(path, "r");
    if (!fp) {
        snprintf(err, errlen, "--config %s: %s", path, strerror(errno));
        return -1;
    }
    while (fgets(line, sizeof line, fp)) {
        char *s, *eq, *name, *value;
        const key *k;
        lineno++;
        if (!strchr(line, '\n') && !feof(fp)) {
            snprintf(err, errlen, "%s:%ld: line too long (at most %zu characters)", path, lineno, sizeof line - 2);
            fclose(fp);
            return -1;
        }
        s = line;
        /* A UTF-8 byte order mark (Windows editors write one) before the first line is not part of the key. */
        if (lineno == 1 && (unsigned char)s[0] == 0xEF && (unsigned char)s[1] == 0xBB && (unsigned char)s[2] == 0xBF)
            s += 3;
        s = trim(s);
        if (*s == '\0' || *s == '#') continue;
        eq = strchr(s, '=');
        if (!eq) {
            snprintf(err, errlen, "%s:%ld: expected 'key = value', got '%s'", path, lineno, s);
            fclose(fp);
            return -1;
        }
        *eq = '\0';
        name = trim(s);
        cut_comment(eq + 1); /* `key = value # comment` */
        value = trim(eq + 1);
        k = find_key(name);
        if (!k || !strcmp(name, "config")) {
            snprintf(err, errlen, "%s:%ld: unknown key '%s'", path, lineno, name);
            fclose(fp);
            return -1;
        }
        snprintf(where, sizeof where, "%s:%ld: %s", path, lineno, name);
        if (apply(o, k, value, where, err, errlen) != 0) {
            fclose(fp);
            return -1;
        }
    }
    if (ferror(fp)) {
        snprintf(err, errlen, "%s: read error: %s", path, strerror(errno));
        fclose(fp);
        return -1;
    }
    fclose(fp);
    return 0;
}

int orientd_options_parse(orientd_options *o, int argc, char **argv, char *err, unsigned errlen)
{
    char where[96];
    /* First the config file, so that flags override it. */
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--config")) {
            if (i + 1 >= argc) {
                snprintf(err, errlen, "--config: missing value");
                return -1;
            }
            if (load_config(o, argv[i + 1], err, errlen) != 0) return -1;
        }
    }
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = NULL;
        const key *k;
        char name[64];
        const char *eq;
        if (strncmp(a, "--", 2) != 0) {
            snprintf(err, errlen, "unexpected argument '%s' (see --help)", a);
            return -1;
        }
        eq = strchr(a, '=');
        if (eq) {
            size_t n = (size_t)(eq - a - 2);
            if (n >= sizeof name) n = sizeof name - 1;
            memcpy(name, a + 2, n);
            name[n] = '\0';
            val = eq + 1;
        } else {
            snprintf(name, sizeof name, "%s", a + 2);
        }
        k = find_key(name);
        if (!k) {
            snprintf(err, errlen, "unknown option '--%s' (see --help)", name);
            return -1;
        }
        snprintf(where, sizeof where, "--%s", name);
        if (!val) {
            if (is_switch(k)) {
                val = "1";
            } else {
                if (i + 1 >= argc) {
                    snprintf(err, errlen, "--%s: missing value", name);
                    return -1;
                }
                val = argv[++i];
            }
        }
        if (!strcmp(name, "config")) continue; /* loaded above */
        if (apply(o, k, val, where, err, errlen) != 0) return -1;
    }
    if (o->content & ~(unsigned)ORIENT_OUT_ALL) {
        snprintf(err, errlen, "--content: invalid bits");
        return -1;
    }
    if (o->status_period_ms < 0 || o->status_period_ms > 65535) {
        snprintf(err, errlen, "--status-period: 0 (off) to 65535 ms");
        return -1;
    }
    return 0;
}
