/* SPDX-License-Identifier: MIT */
/*
 * options.h - orientd's settings from command-line flags and/or a config file (`key = value` lines whose keys are
 * the long flag names without "--"; flags given on the command line override the file). See orientd --help.
 */
#ifndef ORIENT_OPTIONS_H
#define ORIENT_OPTIONS_H

#include <stdbool.h>

#define ORIENTD_PATH_MAX 256

typedef enum { ORIENTD_FORMAT_BINARY = 0, ORIENTD_FORMAT_TEXT = 1 } orientd_format;

typedef struct {
    bool set;
    float v[9];
} orientd_floats;

/* One fault injected into the simulated IMU (--sim-fault KIND@T[:ARG], T in trace time, s). */
#define ORIENTD_MAX_FAULTS 8
typedef enum {
    ORIENTD_FAULT_NACK = 1,  /* ARG transfers refused (0: until cleared) */
    ORIENTD_FAULT_SHORT_READ, /* ARG reads cut short (0: until cleared) */
    ORIENTD_FAULT_DRDY_HIGH,  /* data-ready line stuck high until cleared */
    ORIENTD_FAULT_DRDY_LOW,   /* data-ready line stuck low until cleared */
    ORIENTD_FAULT_OVERFLOW,   /* the FIFO overflows now */
    ORIENTD_FAULT_RESET,      /* the IMU resets itself to power-on defaults now */
    ORIENTD_FAULT_CLEAR       /* every fault cleared */
} orientd_fault_kind;

typedef struct {
    orientd_fault_kind kind;
    double t;
    unsigned arg;
} orientd_fault;

typedef struct {
    char imu[32];          /* part name or "sim" */
    char sim_part[32];     /* simulated board for --imu sim (simimu names) */
    char bus[ORIENTD_PATH_MAX];
    int addr;              /* 7-bit I2C address, -1: the part's default */
    bool smbus;            /* force SMBus transfers */
    bool no_fifo;          /* read the data registers instead of the FIFO */
    char gpio_chip[64];    /* empty: no GPIO, timer fallback */
    int gpio_line;         /* -1: none */
    bool gpio_falling;
    double rate;           /* sensor output data rate, Hz (0: default) */
    double out_rate;       /* orientation output rate, Hz (0: the sensor rate) */
    double lpf;            /* sensor low-pass bandwidth, Hz (0: the part's default for the rate) */
    char port[ORIENTD_PATH_MAX];
    unsigned long baud;
    char pty_link[ORIENTD_PATH_MAX];
    orientd_format format;
    int mode;              /* 0 gyro, 1 6d, 2 9d */
    unsigned content;      /* ORIENT_OUT_* bits */
    bool samples;
    int status_period_ms;
    char mount[64];        /* name or qw,qx,qy,qz; empty = identity */
    orientd_floats gyro_offset, acc_offset, mag_offset, gyro_matrix, acc_matrix, mag_matrix;
    char trace[ORIENTD_PATH_MAX];
    orientd_fault faults[ORIENTD_MAX_FAULTS]; /* --sim-fault, in the order given (times need not be sorted) */
    int nfaults;
    bool fast;             /* --fast (default --realtime) */
    double duration;       /* s of sample time, 0: unlimited */
    long count;            /* orientation outputs, 0: unlimited */
    bool stopped;          /* start with streaming off (wait for START) */
    char config[ORIENTD_PATH_MAX];
    bool help, version;
} orientd_options;

void orientd_options_default(orientd_options *o);

/* Parse argv (and the --config file it names, applied first). Returns 0, or -1 with a one-line message in err
 * naming the flag (or FILE:LINE) and the problem. */
int orientd_options_parse(orientd_options *o, int argc, char **argv, char *err, unsigned errlen);

/* The usage text. */
const char *orientd_usage(void);

#endif
