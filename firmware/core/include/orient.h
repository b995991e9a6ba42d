/* SPDX-License-Identifier: MIT */
/* orient.h - umbrella header of the portable Orient core. */
#ifndef ORIENT_H
#define ORIENT_H
#include "orient/config.h"
#include "orient/error.h"
#include "orient/types.h"
#include "orient/vec3.h"
#include "orient/quat.h"
#include "orient/mat3.h"
#include "orient/euler.h"
#include "orient/interp.h"
#include "orient/ahrs.h"
#endif
