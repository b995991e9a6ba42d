/* SPDX-License-Identifier: MIT */
/*
 * orient/config.h - compile-time switches of the Orient core.
 *
 * ORIENT_DOUBLE: define to 1 to build the core in double precision (default: single precision, float).
 * Every threshold used by the core is derived from ORIENT_EPSILON, the machine epsilon of orient_real,
 * never a magic number in the code.
 *
 * The precision is part of the ABI: every struct holding an orient_real changes size with it. The CMake targets
 * (orient::core, PUBLIC definition) and orient.pc pass the library's ORIENT_DOUBLE on to everything compiled
 * against it; a build that compiles the sources itself must define the same value for the library and its users.
 * orient_real_size() reports the library's sizeof(orient_real), so a program can check it (ORIENT_PRECISION_OK).
 */
#ifndef ORIENT_CONFIG_H
#define ORIENT_CONFIG_H

#ifndef ORIENT_DOUBLE
#define ORIENT_DOUBLE 0
#endif

#if ORIENT_DOUBLE
typedef double orient_real;
#define ORIENT_EPSILON 2.220446049250313e-16
#define ORIENT_SQRT_EPSILON 1.4901161193847656e-08 /* sqrt(ORIENT_EPSILON) */
#define ORIENT_R(x) (x)
#define orient_sqrt sqrt
#define orient_sin sin
#define orient_cos cos
#define orient_atan2 atan2
#define orient_asin asin
#define orient_acos acos
#define orient_fabs fabs
#define orient_exp exp
#define orient_fmod fmod
#else
typedef float orient_real;
#define ORIENT_EPSILON 1.1920929e-07f
#define ORIENT_SQRT_EPSILON 3.4526698e-04f /* sqrt(ORIENT_EPSILON) */
#define ORIENT_R(x) (x##f)
#define orient_sqrt sqrtf
#define orient_sin sinf
#define orient_cos cosf
#define orient_atan2 atan2f
#define orient_asin asinf
#define orient_acos acosf
#define orient_fabs fabsf
#define orient_exp expf
#define orient_fmod fmodf
#endif

#define ORIENT_PI ORIENT_R(3.14159265358979323846)

#ifdef __cplusplus
extern "C" {
#endif

/* sizeof(orient_real) in the compiled library: 4 (float) or 8 (ORIENT_DOUBLE). */
unsigned orient_real_size(void);

#ifdef __cplusplus
}
#endif

/* True when this translation unit and the library agree on the precision (a mismatch is a silent ABI break). */
#define ORIENT_PRECISION_OK() (orient_real_size() == (unsigned)sizeof(orient_real))

#endif /* ORIENT_CONFIG_H */
