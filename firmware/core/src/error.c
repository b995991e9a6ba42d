/* SPDX-License-Identifier: MIT */
/* error.c - names of the shared error codes (see orient/error.h). */
#include "orient/error.h"

const char *orient_strerror(int err)
{
    switch (err) {
    case ORIENT_OK: return "success";
    case ORIENT_EINVAL: return "invalid argument";
    case ORIENT_EBUS: return "bus transfer failed";
    case ORIENT_ENODEV: return "device did not identify as the expected part";
    case ORIENT_ETIMEOUT: return "timed out";
    case ORIENT_EOVERFLOW: return "buffer or FIFO overflow, data lost";
    case ORIENT_ERANGE: return "value out of range";
    case ORIENT_ECRC: return "checksum mismatch";
    case ORIENT_EIO: return "I/O error";
    case ORIENT_ENOTSUP: return "not supported";
    case ORIENT_ESTATE: return "invalid in the current state";
    default: return "unknown error";
    }
}
