/* SPDX-License-Identifier: MIT */
/*
 * orient/error.h - error codes shared by every part of the firmware (core, drivers, board port, app).
 * Functions that can fail return int: ORIENT_OK (0) on success, a negative ORIENT_E* code otherwise.
 */
#ifndef ORIENT_ERROR_H
#define ORIENT_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

enum {
    ORIENT_OK = 0,
    ORIENT_EINVAL = -1,    /* an argument is out of range or malformed */
    ORIENT_EBUS = -2,      /* a bus transfer failed (NACK, short read, I/O error) */
    ORIENT_ENODEV = -3,    /* the device did not identify as the expected part (WHO_AM_I) */
    ORIENT_ETIMEOUT = -4,  /* something did not happen in the time allowed (reset, data-ready, reply) */
    ORIENT_EOVERFLOW = -5, /* a FIFO or buffer overflowed; data was lost */
    ORIENT_ERANGE = -6,    /* a value does not fit (buffer too small, rate unsupported) */
    ORIENT_ECRC = -7,      /* a checksum did not match */
    ORIENT_EIO = -8,       /* an operating-system I/O call failed (board port only) */
    ORIENT_ENOTSUP = -9,   /* the operation is not supported by this part or build */
    ORIENT_ESTATE = -10    /* the call is not valid in the current state (e.g. device reset itself) */
};

/* A short, static, human-readable name for an error code ("bus transfer failed", ...). Never NULL. */
const char *orient_strerror(int err);

#ifdef __cplusplus
}
#endif

#endif /* ORIENT_ERROR_H */
