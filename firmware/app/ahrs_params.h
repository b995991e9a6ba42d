/* SPDX-License-Identifier: MIT */
/*
 * ahrs_params.h - estimator settings by name, for `orientd --replay ... --set NAME=VALUE` (tuning an estimator to a
 * sensor without rebuilding; the names are the fields of orient_ahrs_settings in orient/ahrs_state.h).
 */
#ifndef ORIENTD_AHRS_PARAMS_H
#define ORIENTD_AHRS_PARAMS_H

#include <stddef.h>

#include "orient/ahrs.h"

/* Apply one "NAME=VALUE" assignment. Returns 0, or -1 with a one-line reason in err (unknown name, not a number,
 * out of range); the settings are unchanged on error. */
int orientd_ahrs_param_set(orient_ahrs_settings *s, const char *assignment, char *err, size_t errlen);

/* The names, separated by spaces (for usage messages). */
const char *orientd_ahrs_param_names(void);

#endif
